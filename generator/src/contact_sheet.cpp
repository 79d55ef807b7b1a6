#include <prolit/core/error.h>
#include <prolit/generator/contact_sheet.h>
#include <prolit/io/image_io.h>
#include <prolit/scenes/mesh_measure.h>
#include <prolit/renderer/frame_writer.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace prolit {
namespace {

void drawLine(SheetTile& t, Vec2d a, Vec2d b, const std::array<uint8_t, 3>& c) {
  const int steps = int(std::ceil((b - a).norm())) + 1;
  if (steps > 20000) return;
  for (int i = 0; i <= steps; ++i) {
    const Vec2d p = a + (b - a) * (double(i) / steps);
    for (int dy = 0; dy <= 1; ++dy)
      for (int dx = 0; dx <= 1; ++dx) {
        const int x = int(std::lround(p.x())) + dx, y = int(std::lround(p.y())) + dy;
        if (x < 0 || y < 0 || x >= t.width || y >= t.height) continue;
        uint8_t* px = &t.rgb[(size_t(y) * t.width + x) * 3];
        px[0] = c[0];
        px[1] = c[1];
        px[2] = c[2];
      }
  }
}

}  // namespace

SheetTile overlayLabels(SheetTile t, const std::vector<uint8_t>& segmentation, const Mat3d& K, const std::vector<PoseAxes>& objects,
                        double axisLength) {
  for (size_t p = 0; p < size_t(t.width) * t.height; ++p) {
    float c[3] = {float(t.rgb[3 * p]), float(t.rgb[3 * p + 1]), float(t.rgb[3 * p + 2])};
    if (segmentation[p] == 1) {  // transparent: 35% cyan
      c[0] = 0.65f * c[0];
      c[1] = 0.65f * c[1] + 0.35f * 255.0f;
      c[2] = 0.65f * c[2] + 0.35f * 255.0f;
    } else if (segmentation[p] == 2) {
      c[0] = 255.0f;
      c[1] = c[2] = 40.0f;
    }
    for (int k = 0; k < 3; ++k) t.rgb[3 * p + k] = uint8_t(std::clamp(c[k], 0.0f, 255.0f));
  }
  auto project = [&](const Vec3d& p) { const Vec3d q = K * p; return Vec2d(q.x() / q.z(), q.y() / q.z()); };
  const std::array<std::array<uint8_t, 3>, 3> colours = {{{255, 40, 40}, {40, 255, 40}, {60, 120, 255}}};
  for (const PoseAxes& o : objects) {
    // Axes from the bounding-box centre so they sit inside the object.
    const Vec3d origin = (o.cameraFromObject * o.centre.homogeneous()).head<3>();
    if (origin.z() <= 0.01) continue;
    for (int a = 0; a < 3; ++a) {
      const Vec3d end = (o.cameraFromObject * (o.centre + axisLength * Vec3d::Unit(a)).homogeneous()).head<3>();
      if (end.z() > 0.01) drawLine(t, project(origin), project(end), colours[size_t(a)]);
    }
  }
  return t;
}

SheetTile annotatedCentreView(const LightFieldImage& image, const LightFieldRig& rig, const SceneDesc& scene, double axisLength) {
  const int centre = rig.centreView();
  const ViewLabels* labels = nullptr;
  for (const ViewLabels& l : image.labels)
    if (l.view == centre) labels = &l;
  if (!labels) fail("contact sheet", "the centre view has no labels");
  SheetTile t;
  t.width = image.width;
  t.height = image.height;
  t.rgb.resize(size_t(t.width) * t.height * 3);
  const std::vector<float>& px = image.views[size_t(centre)];
  for (size_t i = 0; i < px.size(); ++i) t.rgb[i] = encodeSrgb8(px[i]);
  const Mat4d cameraFromWorld = rig.worldFromCamera().inverse();
  std::vector<PoseAxes> axes;
  for (const ObjectDesc& o : scene.objects) {
    if (o.classId == 0) continue;
    const MeshData& m = scene.meshes[o.mesh];
    const Eigen::AlignedBox3f box = pointBounds(m.positions);
    axes.push_back({cameraFromWorld * o.worldFromObject.cast<double>(), (0.5f * (box.min() + box.max())).cast<double>()});
  }
  return overlayLabels(std::move(t), labels->segmentation, rig.intrinsics(centre), axes, axisLength);
}

void writeContactSheet(const std::string& path, const std::vector<SheetTile>& tiles, int columns) {
  if (tiles.empty()) fail(path, "no tiles for the contact sheet");
  const int w = tiles.front().width, h = tiles.front().height;
  for (const SheetTile& t : tiles)
    if (t.width != w || t.height != h) fail(path, "contact sheet tiles differ in size");
  columns = std::max(1, std::min(columns, int(tiles.size())));
  const int rows = (int(tiles.size()) + columns - 1) / columns;
  const int W = columns * w + (columns - 1), H = rows * h + (rows - 1);
  std::vector<uint8_t> sheet(size_t(W) * H * 3, 24);
  for (size_t i = 0; i < tiles.size(); ++i) {
    const int x0 = int(i % size_t(columns)) * (w + 1), y0 = int(i / size_t(columns)) * (h + 1);
    for (int y = 0; y < h; ++y) std::copy_n(&tiles[i].rgb[size_t(y) * w * 3], size_t(w) * 3, &sheet[(size_t(y0 + y) * W + x0) * 3]);
  }
  io::writeImageAtomic(path, W, H, 3, sheet.data());
}

}  // namespace prolit
