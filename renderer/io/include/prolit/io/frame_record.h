#pragma once
// The typed reader of what prolit writes per light-field frame (docs/output-format.md) and per
// dataset (docs/dataset-format.md): frame.json as a FrameRecord, its label images, and a dataset's
// identity and frame list. The writer of frame.json is prolit::renderer's frameJson; this reader is
// its pair, used by the estimator (and by anything that must not link the renderer).
//
// Every number read is checked (finite, in range, indices bounded by the data they index), so a
// tampered or truncated file gives prolit::Error naming the file and the JSON key, never garbage
// or a huge allocation. Units: metres; poses camera-from-object of the centre view (OpenCV).
// Thread safety: plain data; the functions share no state.
#include <prolit/core/rig.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace prolit::io {

namespace fs = std::filesystem;

/// One labelled object of a frame.
struct FrameObject {
  std::string name;       ///< object name in the scene
  std::string className;  ///< class ("wine_cup", ...)
  int classId = 0;        ///< >= 1
  int instanceId = 0;     ///< value of its pixels in the instance label images, >= 1
  Mat3d cameraRotationFromObject = Mat3d::Identity();  ///< rotation part of camera-from-object
  Vec3d cameraFromObjectT = Vec3d::Zero();             ///< translation (metres)
  Vec3d bboxMin = Vec3d::Zero(), bboxMax = Vec3d::Zero();  ///< object-frame box of the labelled parts
  Vec3d centreObject = Vec3d::Zero();                  ///< box centre, object frame: the 2D-centre point
  std::vector<std::optional<Vec2d>> centrePerView;     ///< projected centre per view (none: behind the view)
  std::vector<std::pair<int, int64_t>> visiblePixels;  ///< (view, instance pixels) for each labelled view
  int64_t visiblePixelsIn(int view) const;             ///< 0 when the view has no labels
  /// The pose as one 4x4 camera-from-object transform (rigid).
  Mat4d cameraFromObject() const;
};

struct FrameRecord {
  fs::path dir;               ///< the frame folder
  LightFieldRig rig;          ///< rebuilt from frame.json (intrinsics checked against every view's K)
  std::vector<int> labelledViews;  ///< views with label images (the centre view at least)
  std::vector<FrameObject> objects;  ///< labelled objects (class id >= 1); background geometry is skipped
  /// Every instance id of the scene (labelled or not) with its object's name, from "instances";
  /// empty for frames written before it existed. Id 0 is nothing (no surface).
  std::map<int, std::string> instanceNames;
  /// render.boundary_width_px: the boundary class is the transparent pixels within this many px
  /// inside their silhouette (renderer/labels.h); 2 (the renderer's default) when absent, as in a
  /// capture. 0: the frame has no boundary class.
  int boundaryWidthPx = 2;
  /// sample.sequence of a scenario frame: the frames of one sequence share their objects, lights,
  /// environment and camera path, so they are not independent draws (the evaluation resamples whole
  /// sequences for its confidence intervals). -1 when absent (a scene render, a capture).
  int64_t sequence = -1;
  nlohmann::json json;        ///< the whole document, for fields without a typed reader yet
  /// A capture's view images, k = row * cols + col (readCaptureFolder); empty for prolit frames.
  std::vector<fs::path> viewPaths;
  /// A capture's optional ground-truth centre-view instance mask (value k = objects[k - 1], 0 =
  /// none) and first-surface depth (metres) (readCaptureTruth), which labelImage(centre, "instance"
  /// / "depth") then names.
  fs::path truthInstanceMask, truthDepth;

  bool isCapture() const { return !viewPaths.empty(); }
  /// A centre-view instance image exists: every prolit frame, and a capture whose truth has a mask.
  bool hasInstanceLabels() const { return !isCapture() || !truthInstanceMask.empty(); }
  fs::path viewImage(int view) const;        ///< DIR/view_rR_cC.png, or a capture's own file
  fs::path labelImage(int view, const std::string& kind) const;  ///< DIR/labels/view_rR_cC_<kind>.<png|exr>
  bool hasLabels(int view) const;
};

/// Reads and checks DIR/frame.json.
FrameRecord readFrameRecord(const fs::path& frameDir);

/// The sub-aperture images of a plain folder: view_r{row}_c{col}.png (0-based, prolit's names) or
/// Sub{i}_{j}.png (1-based, i the row, as decoded Lytro light fields), one scheme per folder.
/// Other files are ignored; the images must fill a full rows x cols grid of at most 1,024 views
/// (indices of any number of digits), all of one size (checked from the headers, nothing decoded).
struct SubApertureFolder {
  int rows = 0, cols = 0;
  std::vector<fs::path> views;  ///< k = row * cols + col
};
SubApertureFolder findSubApertureViews(const fs::path& dir);

/// A capture (docs/estimator.md "Captures"): a plain folder of sub-aperture images and a camera
/// file (JSON: "prolit_camera": 1, "baseline_m", "fx" and "fy" or "hfov_deg", optional "cx", "cy"
/// (the rig's principal point, pixels), "focus_distance_m" (0 = parallel), "rows" and "cols"
/// (checked against the folder)). The record holds the rig (centre view at the identity pose) and
/// the view paths; it has no labels and no objects. Every view must be an RGB image of one size.
FrameRecord readCaptureFolder(const fs::path& dir, const fs::path& cameraFile);

/// Adds a capture's ground truth (docs/estimator.md "Captures with ground truth") from `truthFile`:
/// JSON {"prolit_capture_truth": 1, "objects": [{"class", "class_id", "camera_from_object": 4x4,
/// metres, OpenCV frame of the centre view}], optional "instance_mask" and "depth" (file names in
/// the truth file's folder, the centre view's size), optional "sequence" (evaluation cluster)}.
/// Strict: unknown keys, non-rigid poses, objects behind the camera, unsafe names, masks of another
/// size or with values beyond the objects are refused naming the file and the key. Objects get
/// instance ids 1..n in order and, with a mask, their centre-view pixel counts.
void readCaptureTruth(FrameRecord& capture, const fs::path& truthFile);

/// A native dataset's identity and the frames its manifest lists.
struct DatasetRecord {
  fs::path dir;
  nlohmann::json identity;     ///< dataset.json
  std::vector<int64_t> frames;  ///< from manifest.json, ascending
  fs::path frameDir(int64_t frame) const;  ///< DIR/frames/NNNNNN
};

/// Reads DIR/dataset.json and DIR/manifest.json (both required; manifest entries bounded by the
/// identity's frame count).
DatasetRecord readDatasetRecord(const fs::path& datasetDir);

/// "000123".
std::string frameFolderName(int64_t frame);

}  // namespace prolit::io
