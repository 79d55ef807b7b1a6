#pragma once
// Internal to the exporters (generator/src/export/): the dataset as the exporters read it (through
// prolit::io's typed readers), the file helpers they share and the table of formats. Each format
// lives in its own file and is registered in export.cpp's table. Lengths in metres here; each
// exporter converts at its boundary (BOP mm, NDDS cm).
#include <prolit/core/error.h>
#include <prolit/generator/export.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>
#include <prolit/scenes/scene_desc.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace prolit::exporters {

namespace fs = std::filesystem;
using json = nlohmann::json;

/// A complete native dataset (manifest present), read through io::readDatasetRecord; frames through
/// io::readFrameRecord. Plain reads: safe to share between threads.
class ExportDataset {
 public:
  explicit ExportDataset(const fs::path& dir);
  const json& identity() const { return record_.identity; }
  int64_t frames() const { return int64_t(record_.frames.size()); }
  io::FrameRecord frame(int64_t k) const { return io::readFrameRecord(record_.frameDir(k)); }
  /// The mesh of a class in its object frame (metres) as it is labelled: a built-in model (the
  /// bottle with its cap, which carries the bottle's ids) or the user's mesh copied into the
  /// dataset, with the scenario's scale.
  MeshData classMesh(const std::string& name) const;
  /// The views of every frame (rig rows x cols, the same in all frames).
  int views() const;

 private:
  io::DatasetRecord record_;
};

/// Camera-from-object of `object` in view `view` (frame.json gives the pose in the rig frame, which
/// is the centre view's for odd row and column counts). Rigid.
Mat4d viewFromObject(const io::FrameRecord& frame, const io::FrameObject& object, int view);

/// Writes `text` to `p` (inside the export's staging folder, which is renamed into place as a whole).
void writeText(const fs::path& p, const std::string& text);
/// Hard link (same file system) or copy.
void linkOrCopy(const fs::path& from, const fs::path& to);
/// A one-channel label image, which must be the frame's view size.
template <class T>
std::vector<T> readLabel(const fs::path& p, int width, int height) {
  io::Image<T> img = io::readImage<T>(p, 1);
  if (img.width != width || img.height != height) fail(p.string(), "is {}x{}, expected {}x{}", img.width, img.height, width, height);
  return std::move(img.pixels);
}
/// A one-channel PNG (8- or 16-bit by T) through prolit::io (no time stamp: reproducible bytes).
template <class T>
void writeGreyPng(const fs::path& p, int width, int height, const std::vector<T>& pixels) {
  fs::create_directories(p.parent_path());
  io::writeImage(p, width, height, 1, pixels.data());
}
json flat9(const Mat3d& m);

/// Inclusive pixel bounds with a pixel count.
struct PixelBox {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  int64_t count = 0;
  void add(int x, int y);
};

/// The silhouette of one object alone (ignoring occluders) on bop_toolkit's enlarged canvas
/// (scripts/calc_gt_info.py: 3W x 3H with the image at offset (W, H)), so that what the image
/// border cuts off still counts. BOP's mask and px_count_all, NDDS's visibility.
struct FullSilhouette {
  std::vector<uint8_t> inImage;  ///< W x H, 255 inside
  int64_t countAll = 0;          ///< pixels on the whole canvas (bop: px_count_all)
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -(1 << 30), y1 = -(1 << 30);  ///< bounds in image pixels (may lie outside it)
};
FullSilhouette fullSilhouette(const MeshData& mesh, bool closedMesh, const Mat4d& viewFromObject, const Mat3d& K, int w, int h);

/// One export format: its name, what `prolit export --help` says of it, and its writer, which fills
/// the (empty) staging folder `out`.
struct ExportFormat {
  const char* name;
  const char* summary;
  void (*write)(const ExportDataset& dataset, const fs::path& out, const ExportOptions& options);
};

void writeBop(const ExportDataset& dataset, const fs::path& out, const ExportOptions& options);
void writeCoco(const ExportDataset& dataset, const fs::path& out, const ExportOptions& options);
void writeNdds(const ExportDataset& dataset, const fs::path& out, const ExportOptions& options);
void writeHci(const ExportDataset& dataset, const fs::path& out, const ExportOptions& options);
void writeWebDataset(const ExportDataset& dataset, const fs::path& out, const ExportOptions& options);

}  // namespace prolit::exporters
