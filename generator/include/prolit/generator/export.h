#pragma once
// Exporters from a native dataset (docs/dataset-format.md) to the formats users already read
// (docs/export-formats.md): exportFormats() lists them, one file per format in
// generator/src/export/. Each writes into a hidden
// sibling of `out` and renames it into place at the end (io::OutputFolder), so a failed export leaves
// nothing behind and an old export is lost only once the new one is in place.
// Unit conversions happen here, at the boundary: BOP in millimetres, NDDS in centimetres.
#include <string>
#include <vector>

namespace prolit {

/// Written into every export folder (format, options, dataset digest); authorship itself is proved by
/// io::kOutputManifestFile, which --overwrite checks.
inline constexpr const char* kExportMarker = "prolit-export.json";

struct ExportOptions {
  bool overwrite = false;  ///< replace an existing export folder (only one `prolit export` wrote: io::OutputFolder; never an input)
  bool validate = true;    ///< validate the dataset first and refuse an invalid one
  int framesPerShard = 100;  ///< webdataset: frames per tar shard
  int framesPerScene = 40;   ///< bop: frames per BOP scene folder (40 x 25 views = 1000 images)
};

/// The supported format names (from the one table of formats in generator/src/export/export.cpp).
const std::vector<std::string>& exportFormats();
/// "name: what it is; ..." for every format, for --help.
std::string exportFormatHelp();

/// Exports the dataset in `dir` to `out` in `format`. Throws prolit::Error naming the file or frame.
void exportDataset(const std::string& dir, const std::string& format, const std::string& out, const ExportOptions& options = {});

}  // namespace prolit
