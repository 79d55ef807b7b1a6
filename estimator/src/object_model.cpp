#include <prolit/core/error.h>
#include <prolit/estimator/object_model.h>
#include <prolit/scenes/mesh_measure.h>
#include <prolit/io/files.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/shapes.h>

#include <nlohmann/json.hpp>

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
  // The exact largest vertex distance; built-in models replace it by the exact profileDiameter below.
  m.diameter = pointSetDiameter(full.positions);
  m.symmetricAboutY = symmetric;
  return m;
}

}  // namespace

ModelSet ModelSet::builtin() {
  ModelSet s;
  int id = 1;
  for (const GlasswareInfo& g : glasswareCatalogue()) {
    // The silhouette solids (glassware.h): the same outline as the labelled mesh, half the triangles.
    MeshData raster;
    for (const std::vector<Vec2f>& profile : silhouetteProfiles(g.name)) {
      const MeshData part = makeLathe(profile, kRasterSegments);
      const uint32_t base = uint32_t(raster.positions.size());
      raster.positions.insert(raster.positions.end(), part.positions.begin(), part.positions.end());
      for (uint32_t i : part.indices) raster.indices.push_back(base + i);
    }
    s.models_[g.name] = fromMeshes(g.name, id++, makeLabelledGlassware(g.name), makeLabelledGlassware(g.name, kRasterSegments), raster, true);
    s.models_[g.name].closedRasterMesh = true;  // glassware.h: every mesh is closed (the cap too)
    s.models_[g.name].closedSurfaceMesh = true;
    s.models_[g.name].diameter = std::max(s.models_[g.name].diameter, profileDiameter(g.profile));
  }
  return s;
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
