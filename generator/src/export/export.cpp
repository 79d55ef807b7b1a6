// The table of export formats, exportDataset and the helpers the format writers share.
#include "export_dataset.h"

#include <prolit/core/sha256.h>
#include <prolit/generator/dataset.h>
#include <prolit/io/files.h>
#include <prolit/io/output_folder.h>
#include <prolit/scenes/silhouette_raster.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/version.h>

#include <fmt/format.h>

#include <algorithm>
#include <fstream>

namespace prolit {

namespace fs = std::filesystem;

namespace exporters {

// The one list of formats: the CLI's choices and help, exportFormats() and the dispatch come from it.
constexpr ExportFormat kFormats[] = {
    {"bop", "BOP scenewise (train_pbr), mm, bop_toolkit's masks and gt_info", writeBop},
    {"coco", "COCO instance segmentation (uncompressed RLE)", writeCoco},
    {"ndds", "NDDS / DOPE capturer folders, cm, DOPE's cuboid order", writeNdds},
    {"hci", "HCI 4D light-field benchmark folders (parameters.cfg, PFM disparity)", writeHci},
    {"webdataset", "WebDataset tar shards, one sample per frame", writeWebDataset},
};

ExportDataset::ExportDataset(const fs::path& dir) : record_(io::readDatasetRecord(dir)) {
  if (record_.identity.value("format", "") != "prolit-dataset") fail((dir / "dataset.json").string(), "not a prolit dataset");
  const int64_t declared = record_.identity.at("frames").get<int64_t>();
  if (frames() != declared)
    fail((dir / "manifest.json").string(), "lists {} frames, dataset.json {}: finish the missing shards or run prolit validate", frames(), declared);
  for (int64_t k = 0; k < frames(); ++k)
    if (record_.frames[size_t(k)] != k) fail((dir / "manifest.json").string(), "frame {} is missing", k);
}

int ExportDataset::views() const { return identity().at("rig").at("rows").get<int>() * identity().at("rig").at("cols").get<int>(); }

MeshData ExportDataset::classMesh(const std::string& name) const {
  for (const json& c : identity().at("classes"))
    if (c.at("name") == name) {
      if (c.at("mesh") == "built-in") return makeLabelledGlassware(name);
      MeshData m = loadMeshFile((record_.dir / c.at("mesh").get<std::string>()).string());
      for (Vec3f& p : m.positions) p *= float(c.at("scale").get<double>());
      return m;
    }
  fail("export", "class '{}' is not in dataset.json", name);
}

Mat4d viewFromObject(const io::FrameRecord& frame, const io::FrameObject& object, int view) {
  return frame.rig.worldFromView(view).inverse() * frame.rig.worldFromCamera() * object.cameraFromObject();
}

void writeText(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary);
  f << text;
  f.close();
  if (!f) fail(p.string(), "write failed (disk full?)");
}

void linkOrCopy(const fs::path& from, const fs::path& to) {
  fs::create_directories(to.parent_path());
  std::error_code ec;
  fs::create_hard_link(from, to, ec);
  if (ec) fs::copy_file(from, to, fs::copy_options::overwrite_existing);
}

json flat9(const Mat3d& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
  return a;
}

void PixelBox::add(int x, int y) {
  x0 = std::min(x0, x);
  y0 = std::min(y0, y);
  x1 = std::max(x1, x);
  y1 = std::max(y1, y);
  ++count;
}

FullSilhouette fullSilhouette(const MeshData& mesh, bool closedMesh, const Mat4d& viewFromObject, const Mat3d& K, int w, int h) {
  Mat3d Klarge = K;
  Klarge(0, 2) += w;
  Klarge(1, 2) += h;
  std::vector<uint8_t> large(size_t(9) * w * h, 0);
  const PixelBounds drawn = rasteriseSilhouette(RasterMesh{mesh.positions, mesh.indices, closedMesh}, viewFromObject, Klarge, 3 * w, 3 * h, large.data());
  FullSilhouette s;
  s.inImage.assign(size_t(w) * h, 0);
  for (int y = std::max(0, drawn.y0); y <= drawn.y1; ++y)
    for (int x = std::max(0, drawn.x0); x <= drawn.x1; ++x) {
      if (!large[size_t(y) * 3 * w + x]) continue;
      ++s.countAll;
      const int ix = x - w, iy = y - h;
      s.x0 = std::min(s.x0, ix);
      s.y0 = std::min(s.y0, iy);
      s.x1 = std::max(s.x1, ix);
      s.y1 = std::max(s.y1, iy);
      if (ix >= 0 && iy >= 0 && ix < w && iy < h) s.inImage[size_t(iy) * w + ix] = 255;
    }
  return s;
}

}  // namespace exporters

const std::vector<std::string>& exportFormats() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const exporters::ExportFormat& f : exporters::kFormats) n.push_back(f.name);
    return n;
  }();
  return names;
}

std::string exportFormatHelp() {
  std::string help;
  for (const exporters::ExportFormat& f : exporters::kFormats) help += fmt::format("{}{}: {}", help.empty() ? "" : "; ", f.name, f.summary);
  return help;
}

void exportDataset(const std::string& dir, const std::string& format, const std::string& out, const ExportOptions& options) {
  const exporters::ExportFormat* chosen = nullptr;
  for (const exporters::ExportFormat& f : exporters::kFormats)
    if (format == f.name) chosen = &f;
  if (!chosen) fail("export", "unknown format '{}' ({})", format, fmt::join(exportFormats(), ", "));
  io::OutputFolder folder(out, options.overwrite, {fs::path(dir)}, "export");
  if (options.validate) {
    const std::vector<ValidationProblem> problems = validateDataset(dir);
    if (!problems.empty()) {
      std::string list;
      for (size_t i = 0; i < std::min<size_t>(problems.size(), 5); ++i)
        list += fmt::format("\n  {}{}", problems[i].frame >= 0 ? fmt::format("frame {}: ", problems[i].frame) : "", problems[i].what);
      fail(dir, "is not a valid dataset ({} problems; prolit validate lists them all), nothing exported:{}", problems.size(), list);
    }
  }
  const exporters::ExportDataset dataset(dir);
  const fs::path staging = folder.staging();
  chosen->write(dataset, staging, options);
  // What was exported from what; the OutputFolder's manifest, written at commit, proves authorship.
  const nlohmann::json marker = {{"format", "prolit-export"}, {"export_format", format}, {"generator_version", PROLIT_VERSION},
                                 {"dataset_sha256", sha256File((fs::path(dir) / "dataset.json").string())}};
  io::writeFileAtomic(staging / kExportMarker, marker.dump(2) + "\n");
  folder.commit();
}

}  // namespace prolit
