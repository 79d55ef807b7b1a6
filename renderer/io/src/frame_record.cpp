#include <prolit/core/error.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>

#include <prolit/io/checked_json.h>

#include <fmt/format.h>

#include <cmath>

namespace prolit::io {
namespace {

using json = nlohmann::json;

LightFieldRig readRig(const Reader& rd, const json& j) {
  const json& r = rd.at(j, "rig", "/rig");
  RigSpec s;
  s.rows = int(rd.integer(rd.at(r, "rows", "/rig"), "/rig/rows", 1, 64));
  s.cols = int(rd.integer(rd.at(r, "cols", "/rig"), "/rig/cols", 1, 64));
  s.width = int(rd.integer(rd.at(r, "width", "/rig"), "/rig/width", 1, 16384));
  s.height = int(rd.integer(rd.at(r, "height", "/rig"), "/rig/height", 1, 16384));
  if (int64_t(s.width) * s.height * s.rows * s.cols > (int64_t(1) << 31))
    fail(rd.where("/rig"), "{}x{} views of {}x{} px exceed the size limit", s.rows, s.cols, s.width, s.height);
  s.baseline = rd.number(rd.at(r, "baseline_m", "/rig"), "/rig/baseline_m");
  s.fx = rd.number(rd.at(r, "fx", "/rig"), "/rig/fx");
  s.fy = rd.number(rd.at(r, "fy", "/rig"), "/rig/fy");
  s.focusDistance = rd.number(rd.at(r, "focus_distance_m", "/rig"), "/rig/focus_distance_m");
  const int centre = int(rd.integer(rd.at(r, "centre_view", "/rig"), "/rig/centre_view", 0, s.rows * s.cols - 1));
  const json& views = rd.at(j, "views", "/views");
  if (!views.is_array() || views.size() != size_t(s.rows) * s.cols)
    fail(rd.where("/views"), "expected {} views (rows x cols)", s.rows * s.cols);
  const Mat3d kCentre = rd.matrix<3, 3>(rd.at(views[centre], "K", "/views"), fmt::format("/views/{}/K", centre));
  // The spec's principal point is the rig frame's; a view's K adds its focus shift (rig.h), which is
  // not zero for the centre view of an even rig.
  s.cx = kCentre(0, 2);
  s.cy = kCentre(1, 2);
  if (s.focusDistance > 0.0) {
    s.cx -= s.fx * (centre % s.cols - 0.5 * (s.cols - 1)) * s.baseline / s.focusDistance;
    s.cy -= s.fy * (centre / s.cols - 0.5 * (s.rows - 1)) * s.baseline / s.focusDistance;
  }
  const Mat4d worldFromCamera = rd.matrix<4, 4>(rd.at(r, "world_from_camera", "/rig"), "/rig/world_from_camera");
  s.resolve(rd.where("/rig"));
  LightFieldRig rig(s, worldFromCamera);
  if (rig.centreView() != centre) fail(rd.where("/rig/centre_view"), "is {}, but the rig's centre view is {}", centre, rig.centreView());
  for (int v = 0; v < rig.viewCount(); ++v) {
    const std::string p = fmt::format("/views/{}", v);
    const Mat3d k = rd.matrix<3, 3>(rd.at(views[v], "K", p), p + "/K");
    if ((k - rig.intrinsics(v)).cwiseAbs().maxCoeff() > 1e-6 * std::max(1.0, s.fx))
      fail(rd.where(p + "/K"), "does not match the rig (rows, cols, baseline, focus distance)");
  }
  return rig;
}

FrameObject readObject(const Reader& rd, const json& o, const std::string& p, int views) {
  FrameObject ob;
  ob.name = rd.string(rd.at(o, "name", p), p + "/name");
  ob.className = rd.string(rd.at(o, "class", p), p + "/class");
  ob.classId = int(rd.integer(rd.at(o, "class_id", p), p + "/class_id", 0, 65535));
  ob.instanceId = int(rd.integer(rd.at(o, "instance_id", p), p + "/instance_id", 0, 65535));
  if (ob.classId == 0) return ob;  // background geometry: not a labelled object
  const json& pose = rd.at(o, "pose_camera_from_object", p);
  ob.cameraRotationFromObject = rd.matrix<3, 3>(rd.at(pose, "R", p + "/pose_camera_from_object"), p + "/pose_camera_from_object/R");
  if ((ob.cameraRotationFromObject.transpose() * ob.cameraRotationFromObject - Mat3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
      ob.cameraRotationFromObject.determinant() < 0.0)
    fail(rd.where(p + "/pose_camera_from_object/R"), "is not a rotation");
  ob.cameraFromObjectT = rd.vec3(rd.at(pose, "t_m", p + "/pose_camera_from_object"), p + "/pose_camera_from_object/t_m");
  const json& box = rd.at(o, "bbox_object_m", p);
  ob.bboxMin = rd.vec3(rd.at(box, "min", p + "/bbox_object_m"), p + "/bbox_object_m/min");
  ob.bboxMax = rd.vec3(rd.at(box, "max", p + "/bbox_object_m"), p + "/bbox_object_m/max");
  ob.centreObject = rd.vec3(rd.at(o, "centre_object_m", p), p + "/centre_object_m");
  const json& c = rd.at(o, "centre_2d_per_view", p);
  if (!c.is_array() || c.size() != size_t(views)) fail(rd.where(p + "/centre_2d_per_view"), "expected {} entries", views);
  for (size_t v = 0; v < c.size(); ++v) {
    const std::string pv = fmt::format("{}/centre_2d_per_view/{}", p, v);
    if (c[v].is_null()) {
      ob.centrePerView.emplace_back();
      continue;
    }
    if (!c[v].is_array() || c[v].size() != 2) fail(rd.where(pv), "expected [u, v] or null");
    ob.centrePerView.emplace_back(Vec2d(rd.number(c[v][0], pv + "/0"), rd.number(c[v][1], pv + "/1")));
  }
  if (o.contains("visibility")) {
    const json& vis = o["visibility"];
    if (!vis.is_array() || vis.size() > size_t(views)) fail(rd.where(p + "/visibility"), "expected at most {} entries", views);
    for (size_t i = 0; i < vis.size(); ++i) {
      const std::string pv = fmt::format("{}/visibility/{}", p, i);
      ob.visiblePixels.emplace_back(int(rd.integer(rd.at(vis[i], "view", pv), pv + "/view", 0, views - 1)),
                                    rd.integer(rd.at(vis[i], "visible_pixels", pv), pv + "/visible_pixels", 0, int64_t(1) << 40));
    }
  }
  return ob;
}

}  // namespace

Mat4d FrameObject::cameraFromObject() const {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = cameraRotationFromObject;
  m.topRightCorner<3, 1>() = cameraFromObjectT;
  return m;
}

int64_t FrameObject::visiblePixelsIn(int view) const {
  for (const auto& [v, n] : visiblePixels)
    if (v == view) return n;
  return 0;
}

fs::path FrameRecord::viewImage(int view) const {
  if (!viewPaths.empty()) return viewPaths.at(size_t(view));
  return dir / (rig.viewName(view) + ".png");
}

fs::path FrameRecord::labelImage(int view, const std::string& kind) const {
  if (isCapture() && view == rig.centreView()) {
    if (kind == "instance" && !truthInstanceMask.empty()) return truthInstanceMask;
    if (kind == "depth" && !truthDepth.empty()) return truthDepth;
  }
  const bool exr = kind == "depth" || kind == "depth_opaque" || kind == "normal";
  return dir / "labels" / (rig.viewName(view) + "_" + kind + (exr ? ".exr" : ".png"));
}

bool FrameRecord::hasLabels(int view) const {
  for (int v : labelledViews)
    if (v == view) return true;
  return false;
}

FrameRecord readFrameRecord(const fs::path& frameDir) {
  FrameRecord f;
  f.dir = frameDir;
  const fs::path file = frameDir / "frame.json";
  const std::string text = readFile(file, uint64_t(256) << 20);
  Reader rd{file.string()};
  try {
    f.json = json::parse(text);
  } catch (const json::exception& e) {
    fail(file.string(), "malformed JSON: {}", e.what());
  }
  if (!f.json.is_object() || !f.json.contains("format") || f.json["format"] != "prolit-frame") fail(file.string(), "not a prolit frame (format != prolit-frame)");
  f.rig = readRig(rd, f.json);
  if (f.json.contains("render") && f.json["render"].is_object() && f.json["render"].contains("boundary_width_px"))
    f.boundaryWidthPx = int(rd.integer(f.json["render"]["boundary_width_px"], "/render/boundary_width_px", 0, 64));
  if (f.json.contains("sample") && f.json["sample"].is_object() && f.json["sample"].contains("sequence"))
    f.sequence = rd.integer(f.json["sample"]["sequence"], "/sample/sequence", 0, int64_t(1) << 50);
  const json& objects = rd.at(f.json, "objects", "/objects");
  if (!objects.is_array()) fail(rd.where("/objects"), "expected an array");
  for (size_t i = 0; i < objects.size(); ++i) {
    FrameObject o = readObject(rd, objects[i], fmt::format("/objects/{}", i), f.rig.viewCount());
    if (o.classId == 0) continue;
    if (o.instanceId == 0) fail(rd.where(fmt::format("/objects/{}/instance_id", i)), "a labelled object needs an instance id >= 1");
    f.objects.push_back(std::move(o));
  }
  if (f.json.contains("instances")) {
    const json& instances = f.json["instances"];
    if (!instances.is_array()) fail(rd.where("/instances"), "expected an array");
    for (size_t i = 0; i < instances.size(); ++i) {
      const std::string at = fmt::format("/instances/{}", i);
      const int id = int(rd.integer(rd.at(instances[i], "instance_id", at), at + "/instance_id", 1, 65535));
      const std::string name = rd.string(rd.at(instances[i], "name", at), at + "/name");
      if (!f.instanceNames.emplace(id, name).second) fail(rd.where(at + "/instance_id"), "{} is listed twice", id);
    }
    for (const FrameObject& o : f.objects)
      if (!f.instanceNames.count(o.instanceId)) fail(rd.where("/instances"), "labelled object '{}' (instance {}) is not listed", o.name, o.instanceId);
  }
  for (int v = 0; v < f.rig.viewCount(); ++v)
    if (fs::exists(f.labelImage(v, "segmentation"))) f.labelledViews.push_back(v);
  if (!f.hasLabels(f.rig.centreView())) fail(f.labelImage(f.rig.centreView(), "segmentation").string(), "missing: the centre view has no labels");
  return f;
}

std::string frameFolderName(int64_t frame) { return fmt::format("{:06d}", frame); }

fs::path DatasetRecord::frameDir(int64_t frame) const { return dir / "frames" / frameFolderName(frame); }

DatasetRecord readDatasetRecord(const fs::path& datasetDir) {
  DatasetRecord d;
  d.dir = datasetDir;
  const fs::path idFile = datasetDir / "dataset.json", manFile = datasetDir / "manifest.json";
  try {
    d.identity = json::parse(readFile(idFile, uint64_t(64) << 20));
  } catch (const json::exception& e) {
    fail(idFile.string(), "malformed JSON: {}", e.what());
  }
  if (!d.identity.is_object() || !d.identity.contains("format") || d.identity["format"] != "prolit-dataset") fail(idFile.string(), "not a prolit dataset");
  Reader ri{idFile.string()};
  const int64_t total = ri.integer(ri.at(d.identity, "frames", "/frames"), "/frames", 1, int64_t(1) << 40);
  if (!fs::exists(manFile)) fail(datasetDir.string(), "dataset is incomplete (no manifest.json): finish the missing shards or run prolit validate");
  json manifest;
  try {
    manifest = json::parse(readFile(manFile, uint64_t(1) << 30));
  } catch (const json::exception& e) {
    fail(manFile.string(), "malformed JSON: {}", e.what());
  }
  Reader rm{manFile.string()};
  const json& frames = rm.at(manifest, "frames", "/frames");
  if (!frames.is_array()) fail(rm.where("/frames"), "expected an array");
  for (size_t i = 0; i < frames.size(); ++i) {
    const std::string p = fmt::format("/frames/{}", i);
    const int64_t k = rm.integer(rm.at(frames[i], "frame", p), p + "/frame", 0, total - 1);
    if (!d.frames.empty() && k <= d.frames.back()) fail(rm.where(p + "/frame"), "frames are not listed in ascending order");
    d.frames.push_back(k);
  }
  if (int64_t(d.frames.size()) != total) fail(manFile.string(), "lists {} frames, dataset.json says {}", d.frames.size(), total);
  return d;
}

}  // namespace prolit::io
