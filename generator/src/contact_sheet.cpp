#include <prolit/core/error.h>
#include <prolit/generator/contact_sheet.h>
#include <prolit/renderer/frame_writer.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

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
  for (size_t p = 0; p < size_t(t.width) * t.height; ++p) {
    float c[3] = {float(encodeSrgb8(px[3 * p])), float(encodeSrgb8(px[3 * p + 1])), float(encodeSrgb8(px[3 * p + 2]))};
    if (labels->segmentation[p] == 1) {  // transparent: 35% cyan
      c[0] = 0.65f * c[0];
      c[1] = 0.65f * c[1] + 0.35f * 255.0f;
      c[2] = 0.65f * c[2] + 0.35f * 255.0f;
    } else if (labels->segmentation[p] == 2) {
      c[0] = 255.0f;
      c[1] = c[2] = 40.0f;
    }
    for (int k = 0; k < 3; ++k) t.rgb[3 * p + k] = uint8_t(std::clamp(c[k], 0.0f, 255.0f));
  }
  const Mat4d cameraFromWorld = rig.worldFromCamera().inverse();
  for (const ObjectDesc& o : scene.objects) {
    if (o.classId == 0) continue;
    const Mat4d cameraFromObject = cameraFromWorld * o.worldFromObject.cast<double>();
    // Axes from the bounding-box centre so they sit inside the object.
    const MeshData& m = scene.meshes[o.mesh];
    Vec3f lo = Vec3f::Constant(1e30f), hi = -lo;
    for (const Vec3f& p : m.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Vec3d c = (0.5f * (lo + hi)).cast<double>();
    const Vec3d origin = (cameraFromObject * c.homogeneous()).head<3>();
    if (origin.z() <= 0.01) continue;
    const std::array<std::array<uint8_t, 3>, 3> colours = {{{255, 40, 40}, {40, 255, 40}, {60, 120, 255}}};
    for (int a = 0; a < 3; ++a) {
      Vec3d end = (cameraFromObject * (c + axisLength * Vec3d::Unit(a)).homogeneous()).head<3>();
      if (end.z() <= 0.01) continue;
      drawLine(t, rig.project(centre, origin), rig.project(centre, end), colours[size_t(a)]);
    }
  }
  return t;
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
  const std::filesystem::path final(path);
  std::string tmpName = final.filename().string();
  tmpName.insert(0, 1, '.');
  tmpName.append(".partial.png");
  const std::filesystem::path tmp = final.parent_path() / tmpName;
  auto out = OIIO::ImageOutput::create(tmp.string());
  if (!out) fail(path, "cannot create PNG writer: {}", OIIO::geterror());
  OIIO::ImageSpec spec(W, H, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("DateTime", "");
  if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, sheet.data()) || !out->close()) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    fail(path, "cannot write contact sheet: {}", out->geterror());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, final, ec);
  if (ec) fail(path, "cannot rename contact sheet into place: {}", ec.message());
}

}  // namespace prolit
