#pragma once
// Contact sheets: a PNG grid of rendered centre views with the labels drawn over them, so a
// person can check at a glance that samples look right - segmentation (transparent pixels tinted
// cyan, boundary pixels red) and the pose axes of every labelled object (x red, y green - the
// symmetry axis of the glass models - z blue, projected with the view's K and the object pose).
#include <prolit/core/rig.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/scene_desc.h>

#include <cstdint>
#include <string>
#include <vector>

namespace prolit {

/// An 8-bit sRGB tile.
struct SheetTile {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  ///< width * height * 3
};

/// A labelled object's pose in the tile's camera and the point its axes start from (object frame).
struct PoseAxes {
  Mat4d cameraFromObject = Mat4d::Identity();
  Vec3d centre = Vec3d::Zero();
};

/// Draws the overlays on an sRGB tile: segmentation (0/1/2 per pixel) and the axes of each object,
/// projected with the pinhole K (OpenCV pixel convention). `axisLength` in metres.
SheetTile overlayLabels(SheetTile tile, const std::vector<uint8_t>& segmentation, const Mat3d& K, const std::vector<PoseAxes>& objects,
                        double axisLength = 0.05);

/// The centre view of `image` (labels required for the centre view) with the overlays.
/// `axisLength` in metres.
SheetTile annotatedCentreView(const LightFieldImage& image, const LightFieldRig& rig, const SceneDesc& scene, double axisLength = 0.05);

/// Writes the tiles in a grid of `columns` (1 px dark gaps) to a PNG; tiles must share one size.
/// Writes to a temporary name and renames, so a failed write leaves no partial file.
void writeContactSheet(const std::string& path, const std::vector<SheetTile>& tiles, int columns);

}  // namespace prolit
