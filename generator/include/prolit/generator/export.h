#pragma once
// Exporters from a native dataset (docs/dataset-format.md) to the formats users already read
// (docs/export-formats.md): "bop", "coco", "ndds", "hci", "webdataset". Each writes into a hidden
// sibling of `out` and renames it into place at the end, so a failed export leaves nothing behind.
// Unit conversions happen here, at the boundary: BOP in millimetres, NDDS in centimetres.
#include <string>
#include <vector>

namespace prolit {

struct ExportOptions {
  bool overwrite = false;
  int framesPerShard = 100;  ///< webdataset: frames per tar shard
  int framesPerScene = 40;   ///< bop: frames per BOP scene folder (40 x 25 views = 1000 images)
};

/// The supported format names.
const std::vector<std::string>& exportFormats();

/// Exports the dataset in `dir` to `out` in `format`. Throws prolit::Error naming the file or frame.
void exportDataset(const std::string& dir, const std::string& format, const std::string& out, const ExportOptions& options = {});

}  // namespace prolit
