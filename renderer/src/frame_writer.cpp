#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/io/files.h>
#include <prolit/io/image_io.h>
#include <prolit/io/output_folder.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/renderer/shading.h>
#include <prolit/version.h>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

namespace prolit {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

json matRows(const Mat4d& m) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}
json mat3Rows(const Mat3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}
json rgbJson(const Rgb& c) { return {c.x(), c.y(), c.z()}; }
json vecJson(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

const char* materialTypeName(MaterialType t) {
  switch (t) {
    case MaterialType::Diffuse: return "diffuse";
    case MaterialType::Dielectric: return "dielectric";
    case MaterialType::Conductor: return "conductor";
    case MaterialType::Emitter: return "emitter";
  }
  return "?";
}

const char* lightTypeName(LightType t) {
  switch (t) {
    case LightType::Point: return "point";
    case LightType::Spot: return "spot";
    case LightType::Directional: return "directional";
    case LightType::Rect: return "rect";
  }
  return "?";
}

}  // namespace

uint8_t encodeSrgb8(float linear) { return uint8_t(std::lround(srgbFromLinear(linear) * 255.0f)); }

json frameJson(const SceneDesc& scene, const LightFieldRig& rig, const LightFieldImage& image, const RenderSettings& settings,
               const FrameWriteOptions& options) {
  json j;
  j["format"] = "prolit-frame";
  j["format_version"] = 1;
  j["renderer_version"] = PROLIT_VERSION;
  j["scene_source"] = scene.source;
  j["scene_hash"] = fmt::format("{:016x}", sceneHash(scene));
  j["seed"] = settings.seed;
  j["units"] = "metres; camera frames OpenCV (x right, y down, z forward); pixel (u,v) integer = pixel centre";
  const RigSpec& r = rig.spec();
  j["rig"] = {{"world_from_camera", matRows(rig.worldFromCamera())},  // the rig frame: object poses are relative to it
              {"rows", r.rows}, {"cols", r.cols}, {"baseline_m", r.baseline}, {"width", r.width}, {"height", r.height},
              {"fx", r.fx}, {"fy", r.fy}, {"focus_distance_m", r.focusDistance}, {"centre_view", rig.centreView()},
              {"view_index", "k = row * cols + col, row 0 top, col 0 left"}};
  j["render"] = {{"integrator", settings.integrator == IntegratorType::Path ? "path" : "specular"},
                 {"spp", settings.spp},
                 {"glass_spp", std::max(settings.spp, settings.glassSpp)},
                 {"max_depth", settings.maxDepth},
                 {"max_diffuse_bounces", settings.maxDiffuseBounces},
                 {"split_depth", settings.splitDepth},
                 {"transparent_shadows", settings.transparentShadows},
                 {"indirect", settings.indirect == IndirectLight::Cache ? "cache" : "none"},
                 {"cache_spacing_px", settings.cacheSpacing},
                 {"cache_samples", settings.cacheSamples},
                 {"texture_filter", settings.textureFilter == TextureFilter::Cone ? "cone" : "point"},
                 {"boundary_width_px", settings.boundaryWidth},
                 {"stats", {{"camera_samples", image.stats.cameraSamples}, {"rays", image.stats.rays},
                            {"truncated_paths", image.stats.truncatedPaths}, {"invalid_samples", image.stats.invalidSamples},
                            {"medium_overflow_paths", image.stats.mediumOverflows}, {"cache_records", image.stats.cacheRecords}}}};
  if (settings.glassMaxSpp > std::max(settings.spp, settings.glassSpp)) {  // adaptive glass sampling: recorded where on only
    j["render"]["glass_max_spp"] = settings.glassMaxSpp;
    j["render"]["glass_noise"] = settings.glassNoise;
    j["render"]["stats"]["glass_pixels"] = image.stats.glassPixels;
    j["render"]["stats"]["glass_samples"] = image.stats.glassSamples;
  }
  if (settings.viewSharing) {  // recorded where on only, so frames rendered without it keep their bytes
    j["render"]["view_sharing"] = true;
    j["render"]["stats"]["shared_pixels"] = image.stats.sharedPixels;
  }
  json views = json::array();
  for (int v = 0; v < rig.viewCount(); ++v)
    views.push_back({{"index", v}, {"name", rig.viewName(v)}, {"row", rig.rowOf(v)}, {"col", rig.colOf(v)},
                     {"K", mat3Rows(rig.intrinsics(v))}, {"world_from_camera", matRows(rig.worldFromView(v))}});
  j["views"] = views;

  const Mat4d cameraFromWorld = rig.worldFromCamera().inverse();
  json objects = json::array();
  int background = 0;
  for (const ObjectDesc& o : scene.objects) {
    if (options.labelledObjectsOnly && o.classId == 0) {
      ++background;
      continue;
    }
    const MeshData& mesh = scene.meshes[o.mesh];
    Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
    for (const Vec3f& p : mesh.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    // Parts labelled as this object (a cap, a liquid) belong to its box: their pixels carry its id.
    const int self = int(&o - scene.objects.data());
    for (const ObjectDesc& part : scene.objects)
      if (part.labelParent == self) {
        const Mat4f objectFromPart = o.worldFromObject.inverse() * part.worldFromObject;
        for (const Vec3f& p : scene.meshes[part.mesh].positions) {
          const Vec3f q = (objectFromPart * p.homogeneous()).head<3>();
          lo = lo.cwiseMin(q);
          hi = hi.cwiseMax(q);
        }
      }
    const Vec3d centreObj = (0.5f * (lo + hi)).cast<double>();
    const Mat4d cameraFromObject = cameraFromWorld * o.worldFromObject.cast<double>();
    const Mat3d linear = cameraFromObject.topLeftCorner<3, 3>();
    const Vec3d scale(linear.col(0).norm(), linear.col(1).norm(), linear.col(2).norm());
    Mat3d rot = linear * scale.cwiseInverse().asDiagonal();
    const Eigen::JacobiSVD<Mat3d> svd(rot, Eigen::ComputeFullU | Eigen::ComputeFullV);
    rot = svd.matrixU() * svd.matrixV().transpose();  // nearest rotation (removes shear)
    const Quatd q(rot);
    const Vec3d t = cameraFromObject.topRightCorner<3, 1>();
    const Vec3d centreCam = (cameraFromObject * centreObj.homogeneous()).head<3>();
    json centres = json::array();
    for (int v = 0; v < rig.viewCount(); ++v) {
      if (centreCam.z() - rig.viewOffset(v).z() <= 0.0) {
        centres.push_back(nullptr);
        continue;
      }
      const Vec2d uv = rig.project(v, centreCam);
      centres.push_back({uv.x(), uv.y()});
    }
    json obj = {{"name", o.name},
                {"class", o.className},
                {"class_id", o.classId},
                {"instance_id", o.instanceId},
                {"material", materialTypeName(scene.materials[o.material].type)},
                {"pose_camera_from_object", {{"R", mat3Rows(rot)}, {"t_m", {t.x(), t.y(), t.z()}},
                                             {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}}, {"scale", {scale.x(), scale.y(), scale.z()}}}},
                {"bbox_object_m", {{"min", vecJson(lo)}, {"max", vecJson(hi)}}},
                {"centre_object_m", {centreObj.x(), centreObj.y(), centreObj.z()}},
                {"centre_2d_per_view", centres}};
    for (const ViewLabels& lab : image.labels) {
      int count = 0, x0 = image.width, y0 = image.height, x1 = -1, y1 = -1;
      for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
          if (lab.instanceId[size_t(y) * image.width + x] == o.instanceId) {
            ++count;
            x0 = std::min(x0, x);
            y0 = std::min(y0, y);
            x1 = std::max(x1, x);
            y1 = std::max(y1, y);
          }
      json vis = {{"view", lab.view}, {"visible_pixels", count}};
      vis["bbox_visible_xyxy"] = count > 0 ? json{x0, y0, x1, y1} : json(nullptr);
      obj["visibility"].push_back(vis);
    }
    objects.push_back(obj);
  }
  j["objects"] = objects;
  if (options.labelledObjectsOnly) j["background_objects"] = background;
  // Every instance id the label images can hold (parts labelled as another object carry its id and
  // are not listed): what a pixel value is, for labelled objects and background geometry alike.
  json instances = json::array();
  for (const ObjectDesc& o : scene.objects)
    if (o.labelParent < 0) instances.push_back({{"instance_id", o.instanceId}, {"name", o.name}, {"labelled", o.classId != 0}});
  j["instances"] = instances;
  json lights = json::array();
  for (const LightDesc& l : scene.lights)
    lights.push_back({{"name", l.name}, {"type", lightTypeName(l.type)}, {"intensity", rgbJson(l.intensity)},
                      {"position_m", vecJson(l.position)}, {"direction", vecJson(l.direction)}});
  j["lights"] = lights;
  j["environment"] = {{"color", rgbJson(scene.environment.color)},
                      {"map", scene.environment.texture >= 0 ? json(scene.textures[scene.environment.texture].source) : json(nullptr)},
                      {"intensity", scene.environment.intensity},
                      {"rotation_deg", scene.environment.rotationDeg}};
  if (!options.sample.is_null()) j["sample"] = options.sample;
  return j;
}

void writeFrame(const std::string& outDir, const SceneDesc& scene, const LightFieldRig& rig, const LightFieldImage& image,
                const RenderSettings& settings, const FrameWriteOptions& options) {
  // Replaced only if it is a frame folder of the same command (io::OutputFolder), never the scene's own folder.
  std::vector<fs::path> inputs;
  if (!scene.source.empty() && fs::exists(scene.source)) inputs.push_back(scene.source);
  io::OutputFolder folder(outDir, options.overwrite, inputs, options.command);
  const fs::path tmp = folder.staging();
  std::error_code ec;
  fs::create_directories(tmp / "labels", ec);
  if (ec) fail(tmp.string(), "cannot create folder: {}", ec.message());
  {
    const int w = image.width, h = image.height;
    std::vector<uint8_t> srgb(size_t(w) * h * 3);
    for (int v = 0; v < rig.viewCount(); ++v) {
      const std::vector<float>& px = image.views[v];
      for (size_t i = 0; i < px.size(); ++i) srgb[i] = encodeSrgb8(px[i]);
      io::writeImage(tmp / (rig.viewName(v) + ".png"), w, h, 3, srgb.data(), options.pngLevel);
      if (options.exr) io::writeImage(tmp / (rig.viewName(v) + ".exr"), w, h, 3, px.data());
    }
    for (const ViewLabels& l : image.labels) {
      const fs::path base = tmp / "labels" / rig.viewName(l.view);
      io::writeImage(base.string() + "_depth.exr", w, h, 1, l.depthFirst.data());
      io::writeImage(base.string() + "_depth_opaque.exr", w, h, 1, l.depthOpaque.data());
      io::writeImage(base.string() + "_instance.png", w, h, 1, l.instanceId.data(), options.pngLevel);
      io::writeImage(base.string() + "_class.png", w, h, 1, l.classId.data(), options.pngLevel);
      io::writeImage(base.string() + "_normal.exr", w, h, 3, l.normal.data());
      io::writeImage(base.string() + "_segmentation.png", w, h, 1, l.segmentation.data(), options.pngLevel);
    }
    io::writeFileAtomic(tmp / "frame.json", frameJson(scene, rig, image, settings, options).dump(2) + "\n");
    if (options.checksums) {
      std::vector<std::string> files;
      for (const auto& e : fs::recursive_directory_iterator(tmp))
        if (e.is_regular_file()) files.push_back(fs::relative(e.path(), tmp).generic_string());
      std::sort(files.begin(), files.end());
      std::string sums;
      for (const std::string& name : files) sums += sha256File((tmp / name).string()) + "  " + name + "\n";
      io::writeFileAtomic(tmp / kChecksumFile, sums);
    }
    folder.commit();
  }
}

}  // namespace prolit
