#include <prolit/core/error.h>
#include <prolit/core/rig.h>
#include <prolit/core/sha256.h>
#include <prolit/generator/dataset.h>
#include <prolit/generator/export.h>
#include <prolit/io/files.h>
#include <prolit/io/image_io.h>
#include <prolit/io/output_folder.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/mesh_export.h>
#include <prolit/version.h>


#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <sstream>

namespace prolit {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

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

// A label image through prolit::io's reader (bounded, checked), which must be w x h x channels.
template <class T>
std::vector<T> readImage(const fs::path& p, int w, int h, int channels) {
  io::Image<T> img = io::readImage<T>(p, channels);
  if (img.width != w || img.height != h) fail(p.string(), "is {}x{}x{}, expected {}x{}x{}", img.width, img.height, img.channels, w, h, channels);
  return std::move(img.pixels);
}

// One-channel PNG (8- or 16-bit by T), without a DateTime stamp so exports are byte-reproducible.
template <class T>
void writeGreyPng(const fs::path& p, int w, int h, const std::vector<T>& px) {
  static_assert(sizeof(T) == 1 || sizeof(T) == 2);
  const OIIO::TypeDesc type = sizeof(T) == 1 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16;
  fs::create_directories(p.parent_path());
  auto out = OIIO::ImageOutput::create(p.string());
  OIIO::ImageSpec spec(w, h, 1, type);
  spec.attribute("DateTime", "");
  if (!out || !out->open(p.string(), spec) || !out->write_image(type, px.data()) || !out->close()) fail(p.string(), "cannot write PNG");
}

Mat4d mat4(const json& j) {
  Mat4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = j[r][c];
  return m;
}
Mat3d mat3(const json& j) {
  Mat3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c];
  return m;
}
json flat9(const Mat3d& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
  return a;
}

// One frame of the native dataset and the geometry the exporters need.
struct Frame {
  int64_t index = 0;
  fs::path dir;
  json j;
  int width = 0, height = 0;
  bool hasLabels(int view) const { return fs::exists(labelPath(view, "instance.png")); }
  /// "view_r{row}_c{col}" from the rig's column count, never frame.json's name string: paths are
  /// built from it, and a crafted name ("../x") must not reach them (export --no-validate).
  std::string viewName(int view) const {
    const int cols = j.at("rig").at("cols").get<int>();
    if (cols < 1) fail((dir / "frame.json").string(), "rig.cols must be >= 1");
    return fmt::format("view_r{}_c{}", view / cols, view % cols);
  }
  fs::path viewPng(int view) const { return dir / (viewName(view) + ".png"); }
  fs::path labelPath(int view, const std::string& what) const { return dir / "labels" / (viewName(view) + "_" + what); }
  Mat3d K(int view) const { return mat3(j["views"][size_t(view)]["K"]); }
  Mat4d worldFromView(int view) const { return mat4(j["views"][size_t(view)]["world_from_camera"]); }
  /// Rigid camera_from_object of object `o` in view `view` (frame.json gives it in the rig frame,
  /// rig.world_from_camera, which is the centre view's for odd row and column counts).
  Mat4d viewFromObject(const json& o, int view) const {
    Mat4d rigFromObject = Mat4d::Identity();
    rigFromObject.topLeftCorner<3, 3>() = mat3(o.at("pose_camera_from_object").at("R"));
    for (int i = 0; i < 3; ++i) rigFromObject(i, 3) = o.at("pose_camera_from_object").at("t_m").at(size_t(i));
    return worldFromView(view).inverse() * mat4(j.at("rig").at("world_from_camera")) * rigFromObject;
  }
};

class Dataset {
 public:
  explicit Dataset(const std::string& dir) : root_(dir) {
    identity_ = json::parse(io::readFile(root_ / "dataset.json"));
    if (identity_.value("format", "") != "prolit-dataset") fail((root_ / "dataset.json").string(), "not a prolit dataset");
    if (!fs::exists(root_ / "manifest.json"))
      fail(dir, "dataset is incomplete (no manifest.json): finish the missing shards or run prolit validate");
    frames_ = identity_["frames"];
  }
  int64_t frames() const { return frames_; }
  const json& identity() const { return identity_; }
  Frame frame(int64_t k) const {
    Frame f;
    f.index = k;
    f.dir = root_ / "frames" / frameFolderName(k);
    f.j = json::parse(io::readFile(f.dir / "frame.json"));
    f.width = f.j["rig"]["width"];
    f.height = f.j["rig"]["height"];
    return f;
  }
  int views() const { return identity_["rig"]["rows"].get<int>() * identity_["rig"]["cols"].get<int>(); }
  /// The mesh of a class in its object frame (metres) as it is labelled: a built-in model (the
  /// bottle with its cap, which carries the bottle's ids) or the user's mesh copied into the
  /// dataset, with the scenario's scale.
  MeshData classMesh(const std::string& name) const {
    for (const json& c : identity_.at("classes"))
      if (c.at("name") == name) {
        if (c.at("mesh") == "built-in") {
          return makeLabelledGlassware(name);
        }
        MeshData m = loadMeshFile((root_ / c.at("mesh").get<std::string>()).string());
        for (Vec3f& p : m.positions) p *= float(c.at("scale").get<double>());
        return m;
      }
    fail("export", "class '{}' is not in dataset.json", name);
  }

 private:
  fs::path root_;
  json identity_;
  int64_t frames_ = 0;
};

// The silhouette of one object alone (ignoring occluders) in a view: pixel-centre rays against a
// scene holding just that object. BOP's "mask" and px_count_all need it.
std::vector<uint8_t> fullMask(const MeshData& mesh, const Mat4d& viewFromObject, const Mat3d& K, int w, int h) {
  SceneDesc s;
  s.source = "export";
  s.meshes.push_back(mesh);
  MaterialDesc m;
  s.materials.push_back(m);
  ObjectDesc o;
  o.mesh = 0;
  o.material = 0;
  o.worldFromObject = viewFromObject.cast<float>();  // "world" = the view's camera frame
  s.objects.push_back(o);
  finalizeScene(s);
  const CompiledScene scene(s, 1);
  std::vector<uint8_t> mask(size_t(w) * h, 0);
  const Mat3d Kinv = K.inverse();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Vec3f d = (Kinv * Vec3d(x, y, 1.0)).normalized().cast<float>();
      mask[size_t(y) * w + x] = scene.occluded(Vec3f::Zero(), d, 1e30f, kMaskAll) ? 255 : 0;
    }
  return mask;
}

// The silhouette of one object alone on bop_toolkit's enlarged canvas (scripts/calc_gt_info.py:
// 3W x 3H with the image at offset (W, H)), so that what the image border cuts off still counts.
struct FullSilhouette {
  std::vector<uint8_t> inImage;  // W x H, 255 inside
  int64_t countAll = 0;           // pixels on the whole canvas (bop: px_count_all)
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -(1 << 30), y1 = -(1 << 30);  // bounds in image pixels (may lie outside it)
};
FullSilhouette fullSilhouette(const MeshData& mesh, const Mat4d& viewFromObject, const Mat3d& K, int w, int h) {
  Mat3d Klarge = K;
  Klarge(0, 2) += w;
  Klarge(1, 2) += h;
  const std::vector<uint8_t> large = fullMask(mesh, viewFromObject, Klarge, 3 * w, 3 * h);
  FullSilhouette s;
  s.inImage.assign(size_t(w) * h, 0);
  for (int y = 0; y < 3 * h; ++y)
    for (int x = 0; x < 3 * w; ++x) {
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

// bop_toolkit's misc.calc_2d_bbox: [x_min, y_min, x_max - x_min, y_max - y_min] (no +1).
json bopBbox(int x0, int y0, int x1, int y1) { return json{x0, y0, x1 - x0, y1 - y0}; }

struct Box {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1, count = 0;
  void add(int x, int y) {
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
    ++count;
  }
  /// COCO's box (pycocotools' toBbox: the pixel extent, width = x1 - x0 + 1).
  json xywh() const { return count ? json{x0, y0, x1 - x0 + 1, y1 - y0 + 1} : json{-1, -1, -1, -1}; }
};

// ---------------------------------------------------------------------------------------------
// BOP (scenewise; the 25 views flattened into the images of a scene, image_map.json maps back).
void exportBop(const Dataset& ds, const fs::path& out, const ExportOptions& opt) {
  const double depthScale = 0.1;  // uint16 depth * 0.1 = mm (max 6.55 m)
  std::map<std::string, int> classIds;
  json modelsInfo = json::object();
  for (const json& c : ds.identity()["classes"]) {
    const std::string name = c["name"];
    const int id = c["class_id"];
    classIds[name] = id;
    MeshData mesh = ds.classMesh(name);
    Vec3f lo = Vec3f::Constant(1e30f), hi = -lo;
    for (Vec3f& p : mesh.positions) {
      p *= 1000.0f;  // mm
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    writePly((out / "models" / fmt::format("obj_{:06d}.ply", id)).string(), mesh, "millimetres");  // BOP models are in mm
    double diameter = 0.0;
    if (c["mesh"] == "built-in") {
      diameter = profileDiameter(labelledProfiles(name)) * 1000.0;  // exact for the revolved glass (and cap)
    } else {  // user meshes: brute force over the vertices
      for (size_t a = 0; a < mesh.positions.size(); ++a)
        for (size_t b = a + 1; b < mesh.positions.size(); ++b) diameter = std::max(diameter, double((mesh.positions[a] - mesh.positions[b]).norm()));
    }
    json info = {{"diameter", diameter}, {"min_x", lo.x()}, {"min_y", lo.y()}, {"min_z", lo.z()},
                 {"size_x", hi.x() - lo.x()}, {"size_y", hi.y() - lo.y()}, {"size_z", hi.z() - lo.z()}};
    if (c["mesh"] == "built-in") info["symmetries_continuous"] = json::array({{{"axis", {0, 1, 0}}, {"offset", {0, 0, 0}}}});
    modelsInfo[std::to_string(id)] = info;
  }
  writeText(out / "models" / "models_info.json", modelsInfo.dump(2) + "\n");
  // bop_toolkit's evaluation reads models_eval/ (the same models here: they are already the exact
  // labelled meshes, in mm).
  for (const auto& [name, id] : classIds) linkOrCopy(out / "models" / fmt::format("obj_{:06d}.ply", id), out / "models_eval" / fmt::format("obj_{:06d}.ply", id));
  writeText(out / "models_eval" / "models_info.json", modelsInfo.dump(2) + "\n");
  json imageMap = json::object();
  json targets = json::array();  // test_targets_bop19.json: per image and object, the instances with visib_fract >= 0.1
  bool cameraWritten = false;
  std::map<std::string, MeshData> meshes;
  for (int64_t scene0 = 0; scene0 < ds.frames(); scene0 += opt.framesPerScene) {
    const int sceneId = int(scene0 / opt.framesPerScene);
    const fs::path sd = out / "train_pbr" / fmt::format("{:06d}", sceneId);
    json sceneCamera = json::object(), sceneGt = json::object(), sceneGtInfo = json::object();
    for (int64_t k = scene0; k < std::min<int64_t>(ds.frames(), scene0 + opt.framesPerScene); ++k) {
      const Frame f = ds.frame(k);
      const int w = f.width, h = f.height;
      for (int v = 0; v < ds.views(); ++v) {
        if (!f.hasLabels(v)) continue;
        const int im = int((k - scene0) * ds.views() + v);
        const std::string imName = fmt::format("{:06d}", im);
        imageMap[std::to_string(sceneId)][std::to_string(im)] = {{"frame", k}, {"view", v}, {"view_name", f.viewName(v)}};
        const Mat3d K = f.K(v);
        if (!cameraWritten) {
          writeText(out / "camera.json", json({{"cx", K(0, 2)}, {"cy", K(1, 2)}, {"fx", K(0, 0)}, {"fy", K(1, 1)}, {"width", w}, {"height", h},
                                               {"depth_scale", depthScale}}).dump(2) + "\n");
          cameraWritten = true;
        }
        linkOrCopy(f.viewPng(v), sd / "rgb" / (imName + ".png"));
        const auto depth = readImage<float>(f.labelPath(v, "depth.exr"), w, h, 1);
        std::vector<uint16_t> d16(depth.size());
        for (size_t i = 0; i < depth.size(); ++i) {
          const double units = depth[i] * 1000.0 / depthScale;
          d16[i] = std::isfinite(units) && units < 65535.0 ? uint16_t(std::lround(units)) : 0;
        }
        writeGreyPng(sd / "depth" / (imName + ".png"), w, h, d16);
        const Mat4d viewFromWorld = f.worldFromView(v).inverse();
        sceneCamera[std::to_string(im)] = {{"cam_K", flat9(K)}, {"cam_R_w2c", flat9(viewFromWorld.topLeftCorner<3, 3>())},
                                           {"cam_t_w2c", {viewFromWorld(0, 3) * 1000, viewFromWorld(1, 3) * 1000, viewFromWorld(2, 3) * 1000}},
                                           {"depth_scale", depthScale}};
        const auto inst = readImage<uint16_t>(f.labelPath(v, "instance.png"), w, h, 1);
        json gts = json::array(), infos = json::array();
        int gtId = 0;
        for (const json& o : f.j["objects"]) {
          const std::string cls = o["class"];
          const Mat4d pose = f.viewFromObject(o, v);
          gts.push_back({{"obj_id", classIds.at(cls)}, {"cam_R_m2c", flat9(pose.topLeftCorner<3, 3>())},
                         {"cam_t_m2c", {pose(0, 3) * 1000, pose(1, 3) * 1000, pose(2, 3) * 1000}}});
          if (!meshes.count(cls)) meshes[cls] = ds.classMesh(cls);
          // As bop_toolkit's calc_gt_info.py: px_count_all and bbox_obj over the whole silhouette
          // (enlarged canvas), the visible mask inside the silhouette (its bop19 visibility test
          // only keeps silhouette pixels), boxes [-1, -1, -1, -1] when nothing is visible.
          const FullSilhouette all = fullSilhouette(meshes[cls], pose, K, w, h);
          std::vector<uint8_t> visib(all.inImage.size());
          Box bvis;
          int valid = 0;
          for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
              const size_t i = size_t(y) * w + x;
              visib[i] = inst[i] == o["instance_id"].get<int>() && all.inImage[i] ? 255 : 0;
              if (all.inImage[i]) valid += d16[i] > 0;
              if (visib[i]) bvis.add(x, y);
            }
          const std::string maskName = fmt::format("{}_{:06d}.png", imName, gtId++);
          writeGreyPng(sd / "mask" / maskName, w, h, all.inImage);
          writeGreyPng(sd / "mask_visib" / maskName, w, h, visib);
          const json none = {-1, -1, -1, -1};
          infos.push_back({{"bbox_obj", bvis.count ? bopBbox(all.x0, all.y0, all.x1, all.y1) : none},
                           {"bbox_visib", bvis.count ? bopBbox(bvis.x0, bvis.y0, bvis.x1, bvis.y1) : none},
                           {"px_count_all", all.countAll},
                           {"px_count_valid", valid},
                           {"px_count_visib", bvis.count},
                           {"visib_fract", all.countAll ? double(bvis.count) / double(all.countAll) : 0.0}});
        }
        sceneGt[std::to_string(im)] = gts;
        sceneGtInfo[std::to_string(im)] = infos;
        std::map<int, int> instancesOf;
        for (size_t g = 0; g < gts.size(); ++g)
          if (infos[g]["visib_fract"].get<double>() >= 0.1) ++instancesOf[gts[g]["obj_id"].get<int>()];
        for (const auto& [obj, count] : instancesOf) targets.push_back({{"im_id", im}, {"inst_count", count}, {"obj_id", obj}, {"scene_id", sceneId}});
      }
    }
    writeText(sd / "scene_camera.json", sceneCamera.dump(1) + "\n");
    writeText(sd / "scene_gt.json", sceneGt.dump(1) + "\n");
    writeText(sd / "scene_gt_info.json", sceneGtInfo.dump(1) + "\n");
  }
  writeText(out / "image_map.json", imageMap.dump(1) + "\n");
  writeText(out / "test_targets_bop19.json", targets.dump(1) + "\n");
  // The lines that register this export in bop_toolkit_lib/dataset_params.py; the toolkit finds a
  // dataset by its folder name under its datasets path, so 'prolit' stands for OUT's folder name.
  std::string ids, symmetric;
  for (const auto& [name, id] : classIds) {
    ids += fmt::format("{}{}", ids.empty() ? "" : ", ", id);
    if (modelsInfo[std::to_string(id)].contains("symmetries_continuous")) symmetric += fmt::format("{}{}", symmetric.empty() ? "" : ", ", id);
  }
  writeText(out / "dataset_params_prolit.py",
            fmt::format("# Lines to add to bop_toolkit_lib/dataset_params.py for this export (written by prolit export);\n"
                        "# 'prolit' stands for the export folder's name under your BOP datasets path.\n"
                        "# get_model_params: obj_ids and symmetric_obj_ids\n"
                        "#     'prolit': [{}],\n"
                        "#     'prolit': [{}],\n"
                        "# get_split_params, before the final else:\n"
                        "#   elif dataset_name == 'prolit':\n"
                        "#     p['scene_ids'] = list(range({}))\n"
                        "#     p['im_size'] = ({}, {})\n"
                        "#     rgb_ext = '.png'  # prolit writes PNG also for train_pbr (newer toolkits default pbr to .jpg)\n"
                        "# and use split 'train', split_type 'pbr' (the folder train_pbr/).\n",
                        ids, symmetric, (ds.frames() + opt.framesPerScene - 1) / opt.framesPerScene, ds.identity()["rig"]["width"].get<int>(),
                        ds.identity()["rig"]["height"].get<int>()));

}

// ---------------------------------------------------------------------------------------------
// COCO instance segmentation: uncompressed RLE, column-major, counts start with a zero run.
json rleColumnMajor(const std::vector<uint16_t>& inst, int w, int h, int id, Box& box) {
  json counts = json::array();
  bool current = false;
  long run = 0;
  for (int x = 0; x < w; ++x)
    for (int y = 0; y < h; ++y) {
      const bool on = inst[size_t(y) * w + x] == id;
      if (on) box.add(x, y);
      if (on != current) {
        counts.push_back(run);
        run = 0;
        current = on;
      }
      ++run;
    }
  counts.push_back(run);
  return {{"size", {h, w}}, {"counts", counts}};
}

void exportCoco(const Dataset& ds, const fs::path& out) {
  json images = json::array(), annotations = json::array(), categories = json::array();
  for (const json& c : ds.identity()["classes"]) categories.push_back({{"id", c["class_id"]}, {"name", c["name"]}, {"supercategory", "glass"}});
  int imageId = 0, annId = 0;
  for (int64_t k = 0; k < ds.frames(); ++k) {
    const Frame f = ds.frame(k);
    for (int v = 0; v < ds.views(); ++v) {
      if (!f.hasLabels(v)) continue;
      ++imageId;
      const std::string file = fmt::format("images/{:06d}_{}.png", k, f.viewName(v));
      linkOrCopy(f.viewPng(v), out / file);
      images.push_back({{"id", imageId}, {"width", f.width}, {"height", f.height}, {"file_name", file}, {"frame", k}, {"view", v}});
      const auto inst = readImage<uint16_t>(f.labelPath(v, "instance.png"), f.width, f.height, 1);
      for (const json& o : f.j["objects"]) {
        Box box;
        json seg = rleColumnMajor(inst, f.width, f.height, o["instance_id"], box);
        if (box.count == 0) continue;
        annotations.push_back({{"id", ++annId}, {"image_id", imageId}, {"category_id", o["class_id"]}, {"segmentation", seg}, {"area", box.count},
                               {"bbox", box.xywh()}, {"iscrowd", 0}, {"instance_id", o["instance_id"]}});
      }
    }
  }
  writeText(out / "annotations.json",
            json({{"info", {{"description", "prolit dataset export"}, {"version", "1"}}}, {"licenses", json::array()}, {"images", images},
                  {"annotations", annotations}, {"categories", categories}})
                    .dump(1) + "\n");
}

// ---------------------------------------------------------------------------------------------
// NDDS / DOPE: rigNNN/<view>/ capturer folders (one set of intrinsics each); lengths in cm, camera frame OpenCV.
void exportNdds(const Dataset& ds, const fs::path& out) {
  std::map<std::string, MeshData> meshes;
  std::map<std::string, std::pair<Vec3d, Vec3d>> bounds;  // class -> bbox (m, object frame)
  json classes = json::array(), objects = json::array();
  for (const json& c : ds.identity()["classes"]) {
    const std::string name = c["name"];
    meshes[name] = ds.classMesh(name);
    Vec3d lo = Vec3d::Constant(1e30), hi = -lo;
    for (const Vec3f& p : meshes[name].positions) {
      lo = lo.cwiseMin(p.cast<double>());
      hi = hi.cwiseMax(p.cast<double>());
    }
    bounds[name] = {lo, hi};
    classes.push_back(name);
    const Vec3d size = (hi - lo) * 100.0;
    objects.push_back({{"class", name}, {"segmentation_class_id", c["class_id"]},
                       {"fixed_model_transform", {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}},
                       {"cuboid_dimensions", {size.x(), size.y(), size.z()}}});
  }
  const json objectSettings = {{"exported_object_classes", classes}, {"exported_objects", objects}};
  // NDDS readers take one _camera_settings.json per capturer folder, so a folder must hold one
  // set of intrinsics. Off-centre views' principal points follow each sequence's focus distance:
  // frames are grouped by the intrinsics of the whole rig (in order of first appearance), one
  // rigNNN/ folder per group with a capturer folder per view; rigs.json says which frames went where.
  std::map<std::string, int> groupOf;  // all views' K, printed exactly -> group
  json rigs = json::array();
  std::map<std::pair<int, int>, bool> folderMade;  // (group, view)
  for (int64_t k = 0; k < ds.frames(); ++k) {
    const Frame f = ds.frame(k);
    std::string key;
    for (int v = 0; v < ds.views(); ++v) key += f.j["views"][size_t(v)]["K"].dump() + ";";
    const auto [it, isNew] = groupOf.emplace(key, int(groupOf.size()));
    const int group = it->second;
    if (isNew) rigs.push_back({{"folder", fmt::format("rig{:03d}", group)}, {"focus_distance_m", f.j["rig"]["focus_distance_m"]}, {"frames", json::array()}});
    rigs[size_t(group)]["frames"].push_back(k);
    for (int v = 0; v < ds.views(); ++v) {
      if (!f.hasLabels(v)) continue;
      const fs::path vd = out / fmt::format("rig{:03d}", group) / f.viewName(v);
      const Mat3d K = f.K(v);
      if (!folderMade[{group, v}]) {
        folderMade[{group, v}] = true;
        writeText(vd / "_object_settings.json", objectSettings.dump(2) + "\n");
        const double hfov = 2.0 * std::atan(0.5 * f.width / K(0, 0)) * 180.0 / std::numbers::pi;
        writeText(vd / "_camera_settings.json",
                  json({{"camera_settings",
                         {{{"name", f.viewName(v)},
                           {"horizontal_fov", hfov},
                           {"intrinsic_settings", {{"resX", f.width}, {"resY", f.height}, {"fx", K(0, 0)}, {"fy", K(1, 1)}, {"cx", K(0, 2)}, {"cy", K(1, 2)}, {"s", 0}}},
                           {"captured_image_size", {{"width", f.width}, {"height", f.height}}}}}}})
                          .dump(2) + "\n");
      }
      linkOrCopy(f.viewPng(v), vd / fmt::format("{:06d}.png", k));
      const auto inst = readImage<uint16_t>(f.labelPath(v, "instance.png"), f.width, f.height, 1);
      const Mat4d world = f.worldFromView(v);
      const Quatd qc(Mat3d(world.topLeftCorner<3, 3>()));
      json frameObjects = json::array();
      auto project = [&](const Vec3d& p) { const Vec3d q = K * (p / p.z()); return json{q.x(), q.y()}; };
      for (const json& o : f.j["objects"]) {
        const std::string cls = o["class"];
        const Mat4d pose = f.viewFromObject(o, v);
        const Mat3d R = pose.topLeftCorner<3, 3>();
        const Vec3d t = pose.topRightCorner<3, 1>();
        const auto [lo, hi] = bounds[cls];
        // DOPE's corner order exactly (Deep_Object_Pose, cuboid.py, Cuboid3d.generate_vertexes):
        // object x right, y DOWN, z front, so "top" is -y; FrontTopRight (+x, -y, +z),
        // FrontTopLeft, FrontBottomLeft, FrontBottomRight, then the same at the rear (-z); the
        // centroid last. (prolit's models are y-up: DOPE's "top" face is the glass's base side.)
        const double right = hi.x(), left = lo.x(), top = lo.y(), bottom = hi.y(), front = hi.z(), rear = lo.z();
        const Vec3d corners[8] = {{right, top, front}, {left, top, front}, {left, bottom, front}, {right, bottom, front},
                                  {right, top, rear},  {left, top, rear},  {left, bottom, rear},  {right, bottom, rear}};
        json cuboid = json::array(), projected = json::array();
        for (const Vec3d& c : corners) {
          const Vec3d pc = R * c + t;
          cuboid.push_back({pc.x() * 100, pc.y() * 100, pc.z() * 100});
          projected.push_back(project(pc));
        }
        const Vec3d centroid = R * (0.5 * (lo + hi)) + t;
        projected.push_back(project(centroid));
        Box vis;
        for (int y = 0; y < f.height; ++y)
          for (int x = 0; x < f.width; ++x)
            if (inst[size_t(y) * f.width + x] == o["instance_id"].get<int>()) vis.add(x, y);
        // Visibility: visible silhouette pixels over the whole silhouette, including what the
        // image border cuts off (as BOP's visib_fract).
        const FullSilhouette sil = fullSilhouette(meshes[cls], pose, K, f.width, f.height);
        const int64_t allCount = sil.countAll;
        int64_t visibleInSilhouette = 0;
        for (size_t i = 0; i < sil.inImage.size(); ++i) visibleInSilhouette += sil.inImage[i] && inst[i] == o["instance_id"].get<int>();
        const Quatd q(R);
        json poseT = json::array();  // NDDS pose_transform: row-vector convention (transposed), cm
        for (int c = 0; c < 4; ++c)
          poseT.push_back({pose(0, c) * (c == 3 ? 100 : 1), pose(1, c) * (c == 3 ? 100 : 1), pose(2, c) * (c == 3 ? 100 : 1), c == 3 ? 1 : 0});
        frameObjects.push_back({{"class", cls},
                                {"instance_id", o["instance_id"]},
                                {"visibility", allCount ? double(visibleInSilhouette) / double(allCount) : 0.0},
                                // DOPE's PnP returns the cuboid centroid's position: "location" is that point
                                // (with the model's rotation), pose_transform the model origin's (the glass base).
                                {"location", {centroid.x() * 100, centroid.y() * 100, centroid.z() * 100}},
                                {"model_origin_location", {t.x() * 100, t.y() * 100, t.z() * 100}},
                                {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}},
                                {"pose_transform", poseT},
                                {"cuboid_centroid", {centroid.x() * 100, centroid.y() * 100, centroid.z() * 100}},
                                {"projected_cuboid_centroid", project(centroid)},
                                {"bounding_box", {{"top_left", {vis.count ? vis.y0 : -1, vis.count ? vis.x0 : -1}},
                                                  {"bottom_right", {vis.count ? vis.y1 : -1, vis.count ? vis.x1 : -1}}}},
                                {"cuboid", cuboid},
                                {"projected_cuboid", projected}});
      }
      const json frameJson = {{"camera_data", {{"location_worldframe", {world(0, 3) * 100, world(1, 3) * 100, world(2, 3) * 100}},
                                               {"quaternion_xyzw_worldframe", {qc.x(), qc.y(), qc.z(), qc.w()}},
                                               {"intrinsics", {{"fx", K(0, 0)}, {"fy", K(1, 1)}, {"cx", K(0, 2)}, {"cy", K(1, 2)}}},
                                               {"width", f.width}, {"height", f.height}}},
                              {"objects", frameObjects}};
      writeText(vd / fmt::format("{:06d}.json", k), frameJson.dump(1) + "\n");
    }
  }
  writeText(out / "rigs.json", rigs.dump(1) + "\n");
}

// ---------------------------------------------------------------------------------------------
// HCI 4D light-field benchmark layout, one folder per frame.
void writePfm(const fs::path& p, int w, int h, const std::vector<float>& px) {
  std::ofstream f(p, std::ios::binary);
  f << "Pf\n" << w << " " << h << "\n-1\n";
  for (int y = h - 1; y >= 0; --y) f.write(reinterpret_cast<const char*>(&px[size_t(y) * w]), std::streamsize(sizeof(float) * size_t(w)));
  f.close();
  if (!f) fail(p.string(), "write failed (disk full?)");
}

void exportHci(const Dataset& ds, const fs::path& out) {
  const json& rig = ds.identity()["rig"];
  const int rows = rig["rows"], cols = rig["cols"];
  for (int64_t k = 0; k < ds.frames(); ++k) {
    const Frame f = ds.frame(k);
    const fs::path fd = out / fmt::format("{:06d}", k);
    for (int v = 0; v < rows * cols; ++v) linkOrCopy(f.viewPng(v), fd / fmt::format("input_Cam{:03d}.png", v));
    const int centre = f.j["rig"]["centre_view"];
    const double fx = f.j["rig"]["fx"], baseline = f.j["rig"]["baseline_m"], focus = f.j["rig"]["focus_distance_m"];
    const double invFocus = focus > 0.0 ? 1.0 / focus : 0.0;
    // HCI: disp = b * f_px * (1/Z - 1/Z_focus), pixels between adjacent views, positive = nearer.
    auto disparity = [&](const std::vector<float>& depth) {
      std::vector<float> disp(depth.size());
      for (size_t i = 0; i < depth.size(); ++i) disp[i] = float(baseline * fx * ((std::isfinite(depth[i]) ? 1.0 / depth[i] : 0.0) - invFocus));
      return disp;
    };
    // The benchmark's maps are of the first surface, glass included (what the views show of the
    // glass's own shape); the _opaque maps see through glass to the first opaque surface.
    const auto depth = readImage<float>(f.labelPath(centre, "depth.exr"), f.width, f.height, 1);
    const std::vector<float> disp = disparity(depth);
    double dmin = 1e30, dmax = -1e30;
    for (size_t i = 0; i < depth.size(); ++i)
      if (std::isfinite(depth[i])) {
        dmin = std::min(dmin, double(disp[i]));
        dmax = std::max(dmax, double(disp[i]));
      }
    writePfm(fd / "gt_depth_lowres.pfm", f.width, f.height, depth);
    writePfm(fd / "gt_disp_lowres.pfm", f.width, f.height, disp);
    const auto opaque = readImage<float>(f.labelPath(centre, "depth_opaque.exr"), f.width, f.height, 1);
    writePfm(fd / "gt_depth_opaque_lowres.pfm", f.width, f.height, opaque);
    writePfm(fd / "gt_disp_opaque_lowres.pfm", f.width, f.height, disparity(opaque));
    linkOrCopy(f.labelPath(centre, "instance.png"), fd / "objectids_highres.png");
    const double sensorMm = 35.0, maxRes = std::max(f.width, f.height);
    const Mat4d world = f.worldFromView(centre);
    // Blender-convention camera (looks down -z, y up) rotation as XYZ Euler angles, in prolit's world.
    const Mat3d blender = world.topLeftCorner<3, 3>() * Vec3d(1, -1, -1).asDiagonal();
    const Vec3d euler = blender.eulerAngles(2, 1, 0);  // z, y, x
    std::ostringstream cfg;
    cfg << "[intrinsics]\n"
        << fmt::format("focal_length_mm = {:.9g}\n", fx * sensorMm / maxRes) << fmt::format("image_resolution_x_px = {}\n", f.width)
        << fmt::format("image_resolution_y_px = {}\n", f.height) << fmt::format("sensor_size_mm = {:.9g}\n", sensorMm) << "fstop = 100\n\n"
        << "[extrinsics]\n"
        << fmt::format("num_cams_x = {}\nnum_cams_y = {}\n", cols, rows) << fmt::format("baseline_mm = {:.9g}\n", baseline * 1000.0)
        << fmt::format("focus_distance_m = {:.9g}\n", focus > 0.0 ? focus : 1e12)
        << fmt::format("center_cam_x_m = {:.9g}\ncenter_cam_y_m = {:.9g}\ncenter_cam_z_m = {:.9g}\n", world(0, 3), world(1, 3), world(2, 3))
        << fmt::format("center_cam_rx_rad = {:.9g}\ncenter_cam_ry_rad = {:.9g}\ncenter_cam_rz_rad = {:.9g}\n", euler[2], euler[1], euler[0])
        << fmt::format("offset = {:.9g}\n\n", baseline * fx * invFocus) << "[meta]\n"
        << fmt::format("scene = {:06d}\n", k) << "category = prolit\ndate = \nversion = v1\nauthors = prolit\ncontact = \n"
        << fmt::format("cycles_seed = {}\n", f.j.at("seed").get<uint64_t>())  // the frame's render seed (the HCI add-on reads this key)
        << fmt::format("disp_min = {:.9g}\ndisp_max = {:.9g}\nfrustum_disp_min = {:.9g}\nfrustum_disp_max = {:.9g}\n", dmin, dmax, dmin, dmax)
        << "depth_map_scale = 1\n";
    writeText(fd / "parameters.cfg", cfg.str());
  }
}

// ---------------------------------------------------------------------------------------------
// WebDataset: POSIX ustar shards, one sample (all files of one frame) per key; deterministic bytes.
class TarWriter {
 public:
  explicit TarWriter(const fs::path& p) : path_(p), out_(p, std::ios::binary) {
    if (!out_) fail(p.string(), "cannot create tar file");
  }
  void add(const std::string& name, const std::string& data) {
    if (name.size() > 99) fail(path_.string(), "member name '{}' longer than 99 characters", name);
    char h[512] = {};
    std::memcpy(h, name.data(), name.size());
    std::snprintf(h + 100, 8, "%07o", 0644);
    std::snprintf(h + 108, 8, "%07o", 0);
    std::snprintf(h + 116, 8, "%07o", 0);
    std::snprintf(h + 124, 12, "%011llo", static_cast<unsigned long long>(data.size()));
    std::snprintf(h + 136, 12, "%011o", 0);
    std::memset(h + 148, ' ', 8);
    h[156] = '0';
    std::memcpy(h + 257, "ustar", 6);
    std::memcpy(h + 263, "00", 2);
    unsigned sum = 0;
    for (unsigned char c : h) sum += c;
    std::snprintf(h + 148, 8, "%06o", sum);
    h[155] = ' ';
    out_.write(h, 512);
    out_.write(data.data(), std::streamsize(data.size()));
    static const char zeros[512] = {};
    if (data.size() % 512) out_.write(zeros, std::streamsize(512 - data.size() % 512));
  }
  void close() {
    static const char zeros[1024] = {};
    out_.write(zeros, 1024);
    out_.close();
    if (!out_) fail(path_.string(), "write failed (disk full?)");
  }

 private:
  fs::path path_;
  std::ofstream out_;
};

// A 2D little-endian uint16 array as NumPy's .npy format version 1.0 (numpy/lib/format.py): magic,
// version, header length, the header dict padded with spaces to a multiple of 64 bytes, the data.
std::string npyUint16(const std::vector<uint16_t>& px, int w, int h) {
  std::string header = fmt::format("{{'descr': '<u2', 'fortran_order': False, 'shape': ({}, {}), }}", h, w);
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += char(header.size() & 0xff);
  out += char(header.size() >> 8);
  out += header;
  for (uint16_t v : px) {
    out += char(v & 0xff);
    out += char(v >> 8);
  }
  return out;
}

void exportWebDataset(const Dataset& ds, const fs::path& out, const ExportOptions& opt) {
  fs::create_directories(out);
  for (int64_t s0 = 0; s0 < ds.frames(); s0 += opt.framesPerShard) {
    TarWriter tar(out / fmt::format("prolit-{:06d}.tar", s0 / opt.framesPerShard));
    for (int64_t k = s0; k < std::min<int64_t>(ds.frames(), s0 + opt.framesPerShard); ++k) {
      const fs::path fd = ds.frame(k).dir;
      std::vector<std::string> files;
      for (const auto& e : fs::recursive_directory_iterator(fd))
        if (e.is_regular_file()) files.push_back(fs::relative(e.path(), fd).generic_string());
      std::sort(files.begin(), files.end());
      for (const std::string& rel : files) {
        // key "NNNNNN", extension = the file's path with '/' -> '.' (labels/view_r2_c2_depth.exr -> labels.view_r2_c2_depth.exr)
        std::string ext = rel;
        std::replace(ext.begin(), ext.end(), '/', '.');
        tar.add(frameFolderName(k) + "." + ext, io::readFile(fd / rel));
        // webdataset's image decoders turn 16-bit PNGs into 8 bits: instance ids also go as .npy,
        // which its decoders load exactly (right after the PNG: a sample's members stay together).
        if (rel.size() > 13 && rel.ends_with("_instance.png")) {
          const io::Image<uint16_t> inst = io::readImage<uint16_t>(fd / rel, 1);
          tar.add(frameFolderName(k) + "." + ext.substr(0, ext.size() - 4) + ".npy", npyUint16(inst.pixels, inst.width, inst.height));
        }
      }
    }
    tar.close();
  }
}

}  // namespace

const std::vector<std::string>& exportFormats() {
  static const std::vector<std::string> f = {"bop", "coco", "ndds", "hci", "webdataset"};
  return f;
}

void exportDataset(const std::string& dir, const std::string& format, const std::string& out, const ExportOptions& options) {
  if (std::find(exportFormats().begin(), exportFormats().end(), format) == exportFormats().end())
    fail("export", "unknown format '{}' (bop, coco, ndds, hci, webdataset)", format);
  io::OutputFolder folder(out, options.overwrite, {fs::path(dir)}, kExportMarker);
  if (options.validate) {
    const std::vector<ValidationProblem> problems = validateDataset(dir);
    if (!problems.empty()) {
      std::string list;
      for (size_t i = 0; i < std::min<size_t>(problems.size(), 5); ++i)
        list += fmt::format("\n  {}{}", problems[i].frame >= 0 ? fmt::format("frame {}: ", problems[i].frame) : "", problems[i].what);
      fail(dir, "is not a valid dataset ({} problems; prolit validate lists them all), nothing exported:{}", problems.size(), list);
    }
  }
  const Dataset ds(dir);
  const fs::path tmp = folder.staging();
  if (format == "bop") exportBop(ds, tmp, options);
  if (format == "coco") exportCoco(ds, tmp);
  if (format == "ndds") exportNdds(ds, tmp);
  if (format == "hci") exportHci(ds, tmp);
  if (format == "webdataset") exportWebDataset(ds, tmp, options);
  // The marker says "prolit wrote this folder": only such a folder is ever replaced by --overwrite.
  const json marker = {{"format", "prolit-export"}, {"export_format", format}, {"generator_version", PROLIT_VERSION},
                       {"dataset_sha256", sha256File((fs::path(dir) / "dataset.json").string())}};
  io::writeFileAtomic(tmp / kExportMarker, marker.dump(2) + "\n");
  folder.commit();
}

}  // namespace prolit
