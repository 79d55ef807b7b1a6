#include <prolit/core/error.h>
#include <prolit/estimator/object_model.h>
#include <prolit/scenes/mesh_measure.h>
#include <prolit/io/files.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/shapes.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

namespace prolit::lit {
namespace {

// Silhouettes only need the outline: 24 segments around the axis keep the projected outline within
// 1 - cos(pi / 24) = 0.9 % of the radius, i.e. under 0.5 px for a 10 cm glass at 0.3 m.
constexpr int kRasterSegments = 24;

ObjectModel fromMeshes(const std::string& name, int classId, const MeshData& full, const MeshData& coarse, const MeshData& raster, bool symmetric) {
  ObjectModel m;
  m.name = name;
  m.classId = classId;
  m.rasterVertices = raster.positions;
  m.rasterIndices = raster.indices;
  m.surfaceVertices = coarse.positions;
  m.surfaceIndices = coarse.indices;
  m.bboxMin = Vec3d::Constant(1e300);
  m.bboxMax = Vec3d::Constant(-1e300);
  for (const Vec3f& p : full.positions) {
    m.points.push_back(p.cast<double>());
    m.bboxMin = m.bboxMin.cwiseMin(p.cast<double>());
    m.bboxMax = m.bboxMax.cwiseMax(p.cast<double>());
  }
  if (m.points.empty()) fail(name, "model has no vertices");
  m.pointTriangles = full.indices;
  // The exact largest vertex distance; built-in models replace it by the exact profileDiameter below.
  m.diameter = pointSetDiameter(full.positions);
  m.symmetricAboutY = symmetric;
  // The box range from the coarse surface (its outline is within 1 % of the full mesh's).
  std::tie(m.minProjectedDiagonal, m.maxProjectedDiagonal) = projectedDiagonalRange(coarse.positions);
  return m;
}

}  // namespace

std::pair<double, double> projectedDiagonalRange(const std::vector<Vec3f>& points) {
  if (points.empty()) return {0.0, 0.0};
  const size_t stride = std::max<size_t>(1, (points.size() + 4095) / 4096);
  std::vector<Vec3d> p;
  for (size_t i = 0; i < points.size(); i += stride) p.push_back(points[i].cast<double>());
  // The diagonal seen along direction (polar theta, azimuth phi) with the image axes rolled by roll.
  auto diagonal = [&](double theta, double phi, double roll) {
    const Vec3d d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    const Vec3d a = (std::abs(d.x()) < 0.9 ? Vec3d::UnitX() : Vec3d::UnitY()).cross(d).normalized(), b = d.cross(a);
    const Vec3d u = std::cos(roll) * a + std::sin(roll) * b, v = d.cross(u);
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
    for (const Vec3d& q : p) {
      const double x = q.dot(u), y = q.dot(v);
      u0 = std::min(u0, x), u1 = std::max(u1, x), v0 = std::min(v0, y), v1 = std::max(v1, y);
    }
    return std::hypot(u1 - u0, v1 - v0);
  };
  constexpr int kDirections = 512, kRolls = 24;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  struct Best {
    double value, theta, phi, roll;
  };
  Best lo{std::numeric_limits<double>::infinity(), 0, 0, 0}, hi{0.0, 0, 0, 0};
  for (int k = 0; k < kDirections; ++k) {
    const double theta = std::acos(1.0 - (k + 0.5) / kDirections), phi = golden * k;  // the upper hemisphere: -d is alike
    for (int j = 0; j < kRolls; ++j) {
      const double roll = 0.5 * std::numbers::pi * j / kRolls, v = diagonal(theta, phi, roll);
      if (v < lo.value) lo = {v, theta, phi, roll};
      if (v > hi.value) hi = {v, theta, phi, roll};
    }
  }
  // Refine both ends by a pattern search over (theta, phi, roll) with halving steps: the sphere
  // sampling alone is about 6 degrees apart, which for a tall glass seen along its axis is 5 % on
  // the smallest diagonal.
  auto refine = [&](Best b, bool minimise) {
    for (double step = 0.1; step > 1e-4; step *= 0.5)
      for (bool moved = true; moved;) {
        moved = false;
        for (int axis = 0; axis < 3; ++axis)
          for (double sign : {-1.0, 1.0}) {
            Best c = b;
            (axis == 0 ? c.theta : axis == 1 ? c.phi : c.roll) += sign * step;
            c.value = diagonal(c.theta, c.phi, c.roll);
            if (minimise ? c.value < b.value - 1e-12 : c.value > b.value + 1e-12) b = c, moved = true;
          }
      }
    return b.value;
  };
  return {refine(lo, true), refine(hi, false)};
}

ModelSet ModelSet::builtin() {
  // Built once (the projected-diagonal search and the meshes cost tens of ms; thread-safe static
  // initialisation), then copied: callers own their set.
  static const ModelSet models = [] {
    ModelSet s;
    int id = 1;
    for (const GlasswareInfo& g : glasswareCatalogue()) {
      // The silhouette solids (glassware.h): the same outline as the labelled mesh, half the triangles.
      const MeshData raster = makeSilhouetteSolid(g.name, kRasterSegments);
      s.models_[g.name] = fromMeshes(g.name, id++, makeLabelledGlassware(g.name), makeLabelledGlassware(g.name, kRasterSegments), raster, true);
      s.models_[g.name].closedRasterMesh = true;  // glassware.h: every mesh is closed (the cap too)
      s.models_[g.name].rasterEdges = compileMeshEdges(s.models_[g.name].rasterVertices, s.models_[g.name].rasterIndices);
      s.models_[g.name].closedSurfaceMesh = true;
      s.models_[g.name].diameter = std::max(s.models_[g.name].diameter, profileDiameter(g.profile));
    }
    return s;
  }();
  return models;
}

ModelSet ModelSet::fromDataset(const std::filesystem::path& dir) {
  const std::filesystem::path idFile = dir / "dataset.json";
  nlohmann::json identity;
  try {
    identity = nlohmann::json::parse(io::readFile(idFile, uint64_t(64) << 20));
  } catch (const nlohmann::json::exception& e) {
    fail(idFile.string(), "malformed JSON: {}", e.what());
  }
  if (!identity.contains("classes") || !identity["classes"].is_array()) fail(idFile.string(), "missing 'classes'");
  ModelSet s;
  const ModelSet builtins = builtin();
  for (const nlohmann::json& c : identity["classes"]) {
    if (!c.is_object() || !c.contains("name") || !c["name"].is_string() || !c.contains("mesh") || !c["mesh"].is_string() ||
        !c.contains("class_id") || !c["class_id"].is_number_integer())
      fail(idFile.string() + " at /classes", "each class needs name, mesh and class_id");
    const std::string name = c["name"];
    const std::string mesh = c["mesh"];
    if (mesh == "built-in") {
      ObjectModel m = builtins.get(name);
      m.classId = c["class_id"];
      s.models_[name] = m;
      continue;
    }
    if (!io::isSafeFileName(name) || mesh.rfind("models/", 0) != 0 || !io::isSafeFileName(mesh.substr(7)))
      fail(idFile.string() + " at /classes", "class '{}' has an unsafe name or mesh path '{}'", name, mesh);
    const double scale = c.contains("scale") && c["scale"].is_number() ? c["scale"].get<double>() : 1.0;
    if (!(scale > 0.0 && scale < 1e3)) fail(idFile.string() + " at /classes", "class '{}' has a bad scale", name);
    MeshData full = loadMeshFile((dir / mesh).string());
    for (Vec3f& p : full.positions) p *= float(scale);
    s.models_[name] = fromMeshes(name, c["class_id"], full, full, full, false);
  }
  return s;
}

const ObjectModel& ModelSet::get(const std::string& className) const {
  const auto it = models_.find(className);
  if (it == models_.end()) fail("models", "no model for class '{}'", className);
  return it->second;
}

}  // namespace prolit::lit
