#include <prolit/core/error.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/json_read.h>
#include <prolit/scenes/scene_json.h>
#include <prolit/scenes/shapes.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace prolit {
namespace {

template <int N>
Eigen::Matrix<float, N, 1> positiveSize(const nlohmann::json& j, const json_read::Ctx& c) {
  const Eigen::Matrix<double, N, 1> v = json_read::vec<N>(j, c);
  for (int i = 0; i < N; ++i)
    if (!(v[i] > 0.0) || v[i] > 1e6) fail(c.where(), "sizes must be in (0, 1e6] metres (got {})", v[i]);
  return v.template cast<float>();
}

namespace fs = std::filesystem;
using namespace json_read;

class SceneReader {
 public:
  SceneReader(SceneDesc& scene, std::string file) : scene_(scene), file_(std::move(file)) {}

  void read(const json& root) {
    const Ctx c{file_, ""};
    checkKeys(root, c, {"prolit_scene", "seed", "rig", "textures", "materials", "objects", "gltf", "lights", "environment", "description"});
    if (!root.contains("prolit_scene")) fail(c.where(), "missing 'prolit_scene': 1 (format version)");
    if (root["prolit_scene"] != 1) fail(c.at("prolit_scene").where(), "unsupported format version (this build reads 1)");
    if (root.contains("seed")) scene_.seed = uint64_t(integerIn(root["seed"], c.at("seed"), 0, int64_t(1) << 53));
    if (root.contains("textures")) readTextures(root["textures"], c.at("textures"));
    if (root.contains("materials")) readMaterials(root["materials"], c.at("materials"));
    if (root.contains("gltf")) readGltf(root["gltf"], c.at("gltf"));
    if (root.contains("objects")) readObjects(root["objects"], c.at("objects"));
    if (root.contains("lights")) readLights(root["lights"], c.at("lights"));
    if (root.contains("environment")) readEnvironment(root["environment"], c.at("environment"));
    if (root.contains("rig")) readRig(root["rig"], c.at("rig"));
  }

 private:
  void readTextures(const json& j, const Ctx& c) {
    if (!j.is_object()) fail(c.where(), "expected an object of name -> texture");
    for (auto it = j.begin(); it != j.end(); ++it) {
      const Ctx ci = c.at(it.key());
      checkKeys(*it, ci, {"file", "srgb"});
      if (!it->contains("file")) fail(ci.where(), "missing 'file'");
      const bool srgb = it->value("srgb", true);
      textures_[it.key()] = int(scene_.textures.size());
      scene_.textures.push_back(loadTexture(resolvePath(string((*it)["file"], ci.at("file")), ci), srgb));
    }
  }

  int textureRef(const json& j, const Ctx& c) {
    const std::string name = string(j, c);
    auto it = textures_.find(name);
    if (it == textures_.end()) fail(c.where(), "unknown texture '{}'", name);
    return it->second;
  }

  void readMaterials(const json& j, const Ctx& c) {
    if (!j.is_object()) fail(c.where(), "expected an object of name -> material");
    for (auto it = j.begin(); it != j.end(); ++it) {
      const Ctx ci = c.at(it.key());
      const json& m = *it;
      checkKeys(m, ci, {"type", "color", "texture", "ior", "attenuation_color", "attenuation_distance", "thin_walled",
                        "priority", "specular_tint", "roughness", "radiance", "two_sided"});
      MaterialDesc d;
      d.name = it.key();
      const std::string type = m.contains("type") ? string(m["type"], ci.at("type")) : "";
      static const std::map<std::string, MaterialType> types = {{"diffuse", MaterialType::Diffuse},
                                                               {"dielectric", MaterialType::Dielectric},
                                                               {"conductor", MaterialType::Conductor},
                                                               {"emitter", MaterialType::Emitter}};
      if (!types.count(type)) fail(ci.at("type").where(), "type must be diffuse, dielectric, conductor or emitter");
      d.type = types.at(type);
      if (m.contains("color")) d.baseColor = color(m["color"], ci.at("color"));
      if (m.contains("texture")) d.baseColorTexture = textureRef(m["texture"], ci.at("texture"));
      if (m.contains("ior")) d.ior = real(m["ior"], ci.at("ior"));
      if (m.contains("attenuation_color")) d.attenuationColor = color(m["attenuation_color"], ci.at("attenuation_color"));
      if (m.contains("attenuation_distance")) d.attenuationDistance = real(m["attenuation_distance"], ci.at("attenuation_distance"));
      if (m.contains("thin_walled")) d.thinWalled = m["thin_walled"].get<bool>();
      if (m.contains("priority")) d.mediumPriority = int(integerIn(m["priority"], ci.at("priority"), -1000000, 1000000));
      if (m.contains("specular_tint")) d.specularTint = color(m["specular_tint"], ci.at("specular_tint"));
      if (m.contains("roughness")) d.roughness = real(m["roughness"], ci.at("roughness"));
      if (m.contains("radiance")) d.emission = color(m["radiance"], ci.at("radiance"));
      if (m.contains("two_sided")) d.twoSidedEmission = m["two_sided"].get<bool>();
      materials_[d.name] = int(scene_.materials.size());
      scene_.materials.push_back(d);
    }
  }

  void readGltf(const json& j, const Ctx& c) {
    if (!j.is_array()) fail(c.where(), "expected an array of glTF includes");
    for (size_t i = 0; i < j.size(); ++i) {
      const Ctx ci = c.at(i);
      checkKeys(j[i], ci, {"file", "transform", "light_units"});
      if (!j[i].contains("file")) fail(ci.where(), "missing 'file'");
      GltfImportOptions opt;
      if (j[i].contains("light_units")) {
        const std::string u = string(j[i]["light_units"], ci.at("light_units"));
        if (u != "radiometric" && u != "photometric") fail(ci.at("light_units").where(), "must be radiometric or photometric");
        opt.radiometricLightUnits = u == "radiometric";
      }
      const Mat4d t = j[i].contains("transform") ? transform(j[i]["transform"], ci.at("transform")) : Mat4d::Identity();
      importGltf(resolvePath(string(j[i]["file"], ci.at("file")), ci), scene_, t.cast<float>(), opt);
    }
  }

  MeshData shape(const json& j, const Ctx& c) {
    checkKeys(j, c, {"type", "size", "radius", "rings", "profile", "segments", "uv_repeat", "crease_deg"});
    const std::string type = string(j.value("type", json()), c.at("type"));
    const int segments = j.contains("segments") ? int(integerIn(j["segments"], c.at("segments"), 3, 4096)) : 128;
    if (type == "box") return makeBox(positiveSize<3>(j.at("size"), c.at("size")));
    if (type == "sphere")
      return makeSphere(positiveReal(j.at("radius"), c.at("radius")), j.contains("rings") ? int(integerIn(j["rings"], c.at("rings"), 3, 4096)) : 48);
    if (type == "quad")
      return makeQuad(positiveSize<2>(j.at("size"), c.at("size")),
                      j.contains("uv_repeat") ? real(j["uv_repeat"], c.at("uv_repeat")) : 1.0f);
    for (const GlasswareInfo& g : glasswareCatalogue())
      if (type == g.name) return makeGlassware(g.name, segments);
    if (type == "bottle_cap") return makeBottleCap(segments);
    if (type == "lathe") {
      const json& p = j.at("profile");
      if (!p.is_array()) fail(c.at("profile").where(), "expected an array of [radius, height] points");
      std::vector<Vec2f> prof;
      for (size_t i = 0; i < p.size(); ++i) prof.push_back(vec<2>(p[i], c.at("profile").at(i)).cast<float>());
      return makeLathe(prof, segments, j.contains("crease_deg") ? real(j["crease_deg"], c.at("crease_deg")) : 40.0f);
    }
    fail(c.at("type").where(), "unknown shape type '{}' (box, sphere, quad, lathe, wine_cup, tall_cup, glass_jar, champagne_flute, bottle, bottle_cap)", type);
  }

  void readObjects(const json& j, const Ctx& c) {
    if (!j.is_array()) fail(c.where(), "expected an array of objects");
    for (size_t i = 0; i < j.size(); ++i) {
      const Ctx ci = c.at(i);
      const json& o = j[i];
      checkKeys(o, ci, {"name", "shape", "mesh", "material", "class", "class_id", "instance_id", "transform", "part_of"});
      ObjectDesc d;
      d.name = o.contains("name") ? string(o["name"], ci.at("name")) : "object" + std::to_string(i);
      if (o.contains("shape") == o.contains("mesh")) fail(ci.where(), "give exactly one of 'shape' or 'mesh'");
      MeshData mesh;
      try {
        mesh = o.contains("shape") ? shape(o["shape"], ci.at("shape")) : loadMeshFile(resolvePath(string(o["mesh"], ci.at("mesh")), ci));
      } catch (const json::exception& e) {
        fail(ci.at("shape").where(), "{}", e.what());
      } catch (const Error& e) {
        if (o.contains("shape")) fail(ci.at("shape").where(), "{}", e.what());
        throw;
      }
      mesh.name = d.name;
      d.mesh = int(scene_.meshes.size());
      scene_.meshes.push_back(std::move(mesh));
      if (!o.contains("material")) fail(ci.where(), "missing 'material'");
      const std::string mat = string(o["material"], ci.at("material"));
      if (!materials_.count(mat)) fail(ci.at("material").where(), "unknown material '{}'", mat);
      d.material = materials_[mat];
      if (o.contains("class")) d.className = string(o["class"], ci.at("class"));
      if (o.contains("class_id")) d.classId = int(integerIn(o["class_id"], ci.at("class_id"), 0, 65535));
      if (o.contains("instance_id")) d.instanceId = int(integerIn(o["instance_id"], ci.at("instance_id"), 1, 65535));
      if (o.contains("transform")) d.worldFromObject = transform(o["transform"], ci.at("transform")).cast<float>();
      if (o.contains("part_of")) d.labelParent = partOf(o, ci);
      scene_.objects.push_back(d);
    }
  }

  /// "part_of": the one earlier top-level object of that name whose labels this object carries (a
  /// bottle's cap, the liquid in a glass); such a part has no class or instance of its own.
  int partOf(const json& o, const Ctx& ci) {
    const std::string parent = string(o["part_of"], ci.at("part_of"));
    for (const char* own : {"class", "class_id", "instance_id"})
      if (o.contains(own)) fail(ci.at(own).where(), "an object with 'part_of' carries the labels of '{}': it has no '{}' of its own", parent, own);
    int found = -1;
    for (int k = 0; k < int(scene_.objects.size()); ++k)
      if (scene_.objects[k].name == parent) {
        if (found >= 0) fail(ci.at("part_of").where(), "'{}' names more than one object", parent);
        found = k;
      }
    if (found < 0) fail(ci.at("part_of").where(), "'{}' names no earlier object", parent);
    if (scene_.objects[found].labelParent >= 0) fail(ci.at("part_of").where(), "'{}' is itself a part of another object", parent);
    return found;
  }

  void readLights(const json& j, const Ctx& c) {
    if (!j.is_array()) fail(c.where(), "expected an array of lights");
    for (size_t i = 0; i < j.size(); ++i) {
      const Ctx ci = c.at(i);
      const json& l = j[i];
      checkKeys(l, ci, {"name", "type", "position", "direction", "intensity", "irradiance", "radiance", "color",
                        "inner_cone_deg", "outer_cone_deg", "corner", "edge_u", "edge_v", "target"});
      LightDesc d;
      d.name = l.contains("name") ? string(l["name"], ci.at("name")) : "light" + std::to_string(i);
      const std::string type = string(l.value("type", json()), ci.at("type"));
      const Rgb tint = l.contains("color") ? color(l["color"], ci.at("color")) : Rgb(1, 1, 1);
      auto scalarOrRgb = [&](const char* key) {
        if (!l.contains(key)) fail(ci.where(), "{} light needs '{}'", type, key);
        return Rgb(color(l[key], ci.at(key)) * tint);
      };
      auto direction = [&]() -> Vec3f {
        if (l.contains("direction")) return vec<3>(l["direction"], ci.at("direction")).cast<float>().normalized();
        if (l.contains("target") && l.contains("position"))
          return (vec<3>(l["target"], ci.at("target")) - vec<3>(l["position"], ci.at("position"))).cast<float>().normalized();
        fail(ci.where(), "{} light needs 'direction' (or 'position' and 'target')", type);
      };
      if (type == "point" || type == "spot") {
        d.type = type == "point" ? LightType::Point : LightType::Spot;
        d.position = vec<3>(l.at("position"), ci.at("position")).cast<float>();
        d.intensity = scalarOrRgb("intensity");
        if (type == "spot") {
          d.direction = direction();
          d.innerConeRad = degToRad(float(l.contains("inner_cone_deg") ? number(l["inner_cone_deg"], ci.at("inner_cone_deg")) : 0.0));
          d.outerConeRad = degToRad(float(l.contains("outer_cone_deg") ? number(l["outer_cone_deg"], ci.at("outer_cone_deg")) : 45.0));
        }
      } else if (type == "directional") {
        d.type = LightType::Directional;
        d.direction = direction();
        d.intensity = scalarOrRgb("irradiance");
      } else if (type == "rect") {
        d.type = LightType::Rect;
        d.position = vec<3>(l.at("corner"), ci.at("corner")).cast<float>();
        d.edgeU = vec<3>(l.at("edge_u"), ci.at("edge_u")).cast<float>();
        d.edgeV = vec<3>(l.at("edge_v"), ci.at("edge_v")).cast<float>();
        d.intensity = scalarOrRgb("radiance");
      } else {
        fail(ci.at("type").where(), "unknown light type '{}' (point, spot, directional, rect)", type);
      }
      scene_.lights.push_back(d);
    }
  }

  void readEnvironment(const json& j, const Ctx& c) {
    checkKeys(j, c, {"color", "map", "intensity", "rotation_deg"});
    EnvironmentDesc& e = scene_.environment;
    if (j.contains("color")) e.color = color(j["color"], c.at("color"));
    if (j.contains("map")) {
      e.texture = int(scene_.textures.size());
      scene_.textures.push_back(loadTexture(resolvePath(string(j["map"], c.at("map")), c), /*srgb=*/false));
    }
    if (j.contains("intensity")) e.intensity = real(j["intensity"], c.at("intensity"));
    if (j.contains("rotation_deg")) e.rotationDeg = real(j["rotation_deg"], c.at("rotation_deg"));
  }

  void readRig(const json& j, const Ctx& c) {
    checkKeys(j, c, {"rows", "cols", "baseline", "width", "height", "hfov_deg", "fx", "fy", "cx", "cy", "focus_distance",
                     "look_at", "world_from_camera", "camera"});
    RigSpec& r = scene_.rig;
    // Integers must be integers in range (32.5 is refused, not truncated); reals are finite and
    // RigSpec::resolve bounds them (1e308 or 1e-308 never reach the tracer).
    auto num = [&](const char* key, auto& out) {
      if (!j.contains(key)) return;
      if constexpr (std::is_integral_v<std::decay_t<decltype(out)>>)
        out = int(integerIn(j[key], c.at(key), 1, 16384));
      else
        out = number(j[key], c.at(key));
    };
    num("rows", r.rows);
    num("cols", r.cols);
    num("baseline", r.baseline);
    num("width", r.width);
    num("height", r.height);
    num("hfov_deg", r.hfovDeg);
    num("fx", r.fx);
    num("fy", r.fy);
    num("cx", r.cx);
    num("cy", r.cy);
    num("focus_distance", r.focusDistance);
    const int poses = int(j.contains("look_at")) + int(j.contains("world_from_camera")) + int(j.contains("camera"));
    if (poses > 1) fail(c.where(), "give one of look_at, world_from_camera or camera");
    if (j.contains("look_at")) {
      const Ctx cl = c.at("look_at");
      checkKeys(j["look_at"], cl, {"eye", "target", "up"});
      const Vec3d up = j["look_at"].contains("up") ? vec<3>(j["look_at"]["up"], cl.at("up")) : Vec3d(0, 1, 0);
      try {
        scene_.rigWorldFromCamera =
            lookAtWorldFromCamera(vec<3>(j["look_at"].at("eye"), cl.at("eye")), vec<3>(j["look_at"].at("target"), cl.at("target")), up);
      } catch (const Error& e) {
        fail(cl.where(), "{}", e.what());
      }
    }
    if (j.contains("world_from_camera")) scene_.rigWorldFromCamera = matrixRowMajor(j["world_from_camera"], c.at("world_from_camera"));
    if (j.contains("camera")) {
      const std::string name = string(j["camera"], c.at("camera"));
      for (const NamedCamera& cam : scene_.cameras)
        if (cam.name == name) scene_.rigWorldFromCamera = cam.worldFromCamera;
      if (!scene_.rigWorldFromCamera) fail(c.at("camera").where(), "no camera named '{}' in the scene", name);
    }
    r.resolve(c.where());
  }

  SceneDesc& scene_;
  std::string file_;
  std::map<std::string, int> textures_, materials_;
};

}  // namespace

SceneDesc loadScene(const std::string& path) {
  SceneDesc scene;
  scene.source = path;
  if (!fs::exists(path)) fail(path, "scene file not found");
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".gltf" || ext == ".glb") {
    importGltf(path, scene, Mat4f::Identity());
    scene.rig.resolve(path);
  } else {
    const json root = parseFile(path);
    try {
      SceneReader(scene, path).read(root);
    } catch (const json::exception& e) {  // e.g. at() on a missing key or a bool of the wrong type
      fail(path, "{}", e.what());
    }
    scene.rig.resolve(path);
  }
  if (scene.objects.empty()) fail(path, "scene has no objects");
  finalizeScene(scene);
  std::set<int> checked;  // glTF meshes can be shared by several objects
  for (const ObjectDesc& o : scene.objects) {
    if (scene.materials[o.material].type != MaterialType::Dielectric || scene.materials[o.material].thinWalled) continue;
    if (!checked.insert(o.mesh).second) continue;
    const MeshReport report = validateMesh(scene.meshes[o.mesh]);
    if (report.openEdges > 0)
      fmt::print(stderr, "prolit: warning: {}: dielectric object '{}' is not closed ({} open edges); refraction through it is ill-defined\n",
                 path, o.name, report.openEdges);
  }
  return scene;
}

}  // namespace prolit
