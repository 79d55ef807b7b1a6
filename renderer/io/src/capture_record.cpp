// Captures: plain folders of sub-aperture images with a camera file, read into the same
// FrameRecord the estimator takes from prolit frames.
#include <prolit/core/error.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>

#include <prolit/io/checked_json.h>

#include <map>
#include <regex>

namespace prolit::io {

SubApertureFolder findSubApertureViews(const fs::path& dir) {
  if (!fs::is_directory(dir)) fail(dir.string(), "is not a folder");
  // Any number of digits: a name that looks like a view is read or refused, never skipped.
  const std::regex prolitName(R"(view_r(\d+)_c(\d+)\.png)"), lytroName(R"(Sub(\d+)_(\d+)\.png)");
  auto index = [](const std::ssub_match& digits) { return digits.length() > 6 ? 1 << 20 : std::stoi(digits.str()); };
  std::map<std::pair<int, int>, fs::path> views;
  SubApertureFolder f;
  bool prolitNames = false, lytroNames = false;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    std::smatch m;
    int r = -1, c = -1;
    if (std::regex_match(n, m, prolitName)) {
      r = index(m[1]);
      c = index(m[2]);
      prolitNames = true;
    } else if (std::regex_match(n, m, lytroName)) {
      lytroNames = true;
      r = index(m[1]) - 1;
      c = index(m[2]) - 1;
      if (r < 0 || c < 0) fail(e.path().string(), "Sub{{i}}_{{j}} names are 1-based");
    } else {
      continue;
    }
    if (r >= 1024 || c >= 1024) fail(e.path().string(), "view ({}, {}) is beyond the 1,024 rows and columns a rig may have", r, c);
    if (views.count({r, c})) fail(e.path().string(), "view ({}, {}) appears twice (both naming schemes?)", r, c);
    views[{r, c}] = e.path();
    f.rows = std::max(f.rows, r + 1);
    f.cols = std::max(f.cols, c + 1);
  }
  if (views.empty()) fail(dir.string(), "no sub-aperture images (view_r{{row}}_c{{col}}.png or Sub{{i}}_{{j}}.png)");
  if (prolitNames && lytroNames) fail(dir.string(), "mixes view_r{{row}}_c{{col}}.png and Sub{{i}}_{{j}}.png names: use one scheme");
  if (f.rows * f.cols > 1024) fail(dir.string(), "a {} x {} grid has more than the 1,024 views a rig may have", f.rows, f.cols);
  if (int(views.size()) != f.rows * f.cols) fail(dir.string(), "{} sub-aperture images do not fill a {}x{} grid", views.size(), f.rows, f.cols);
  for (const auto& [rc, path] : views) f.views.push_back(path);  // map order is row-major
  // Every view's size from its header before any is decoded: one that differs is refused at once,
  // naming it and the first view, instead of being decoded whole and then refused.
  const ImageShape first = readImageShape(f.views.front());
  for (const fs::path& v : f.views) {
    const ImageShape shape = readImageShape(v);
    if (shape.width != first.width || shape.height != first.height)
      fail(v.string(), "is {} x {} px, but the first view {} is {} x {}: every view must have one size", shape.width, shape.height,
           f.views.front().filename().string(), first.width, first.height);
  }
  return f;
}

FrameRecord readCaptureFolder(const fs::path& dir, const fs::path& cameraFile) {
  const SubApertureFolder views = findSubApertureViews(dir);
  json j;
  try {
    j = json::parse(readFile(cameraFile, uint64_t(1) << 20));
  } catch (const json::exception& e) {
    fail(cameraFile.string(), "malformed JSON: {}", e.what());
  }
  Reader rd{cameraFile.string()};
  if (!j.is_object() || !j.contains("prolit_camera") || j["prolit_camera"] != 1) fail(cameraFile.string(), "not a prolit camera file (\"prolit_camera\": 1)");
  for (const auto& [key, value] : j.items())
    if (key != "prolit_camera" && key != "rows" && key != "cols" && key != "baseline_m" && key != "fx" && key != "fy" && key != "hfov_deg" &&
        key != "cx" && key != "cy" && key != "focus_distance_m" && key != "description")
      fail(rd.where("/" + key), "unknown key '{}'", key);
  if (j.contains("description") && (!j["description"].is_string() || j["description"].get_ref<const std::string&>().size() > 4096))
    fail(rd.where("/description"), "expected a string of at most 4,096 characters");
  RigSpec s;
  s.rows = views.rows;
  s.cols = views.cols;
  for (const char* key : {"rows", "cols"})
    if (j.contains(key)) {
      const int64_t n = rd.integer(j[key], std::string("/") + key, 1, 1024);
      if (n != (key == std::string("rows") ? s.rows : s.cols))
        fail(rd.where(std::string("/") + key), "is {}, but {} holds a {} x {} grid of views", n, dir.string(), s.rows, s.cols);
    }
  // The size from the first view's header; RigSpec::resolve bounds it (and the whole light field)
  // before anything is decoded. Every view is checked against it when it is read.
  const ImageShape first = readImageShape(views.views.front());
  if (first.channels != 3) fail(views.views.front().string(), "has {} channels, expected 3 (RGB)", first.channels);
  s.width = first.width;
  s.height = first.height;
  s.baseline = rd.number(rd.at(j, "baseline_m", "/"), "/baseline_m");
  if (j.contains("fx") != j.contains("fy")) fail(cameraFile.string(), "give both fx and fy, or hfov_deg");
  if (j.contains("fx")) {
    if (j.contains("hfov_deg")) fail(cameraFile.string(), "give fx and fy or hfov_deg, not both");
    s.fx = rd.number(j["fx"], "/fx");
    s.fy = rd.number(j["fy"], "/fy");
    if (!(s.fx > 0.0 && s.fy > 0.0)) fail(rd.where("/fx"), "focal lengths must be positive (got fx {}, fy {})", s.fx, s.fy);
  } else {
    s.hfovDeg = rd.number(rd.at(j, "hfov_deg", "/"), "/hfov_deg");
  }
  for (const char* key : {"cx", "cy"})
    if (j.contains(key)) {
      const double v = rd.number(j[key], std::string("/") + key);
      if (v < 0.0) fail(rd.where(std::string("/") + key), "is {}: a principal point lies at x, y >= 0 (leave it out for the image centre)", v);
      (key == std::string("cx") ? s.cx : s.cy) = v;
    }
  if (j.contains("focus_distance_m")) s.focusDistance = rd.number(j["focus_distance_m"], "/focus_distance_m");
  s.resolve(cameraFile.string());
  FrameRecord f;
  f.dir = dir;
  f.rig = LightFieldRig(s, Mat4d::Identity());
  f.viewPaths = views.views;
  // Only checked values are kept: the camera document itself may be deeply nested.
  f.json = {{"format", "prolit-capture"},
            {"camera", {{"rows", s.rows}, {"cols", s.cols}, {"baseline_m", s.baseline}, {"fx", s.fx}, {"fy", s.fy}, {"cx", s.cx}, {"cy", s.cy},
                        {"focus_distance_m", s.focusDistance}}}};
  return f;
}

void readCaptureTruth(FrameRecord& f, const fs::path& truthFile) {
  const json j = readJsonFile(truthFile, uint64_t(16) << 20);
  const Reader rd{truthFile.string()};
  if (!j.is_object() || !j.contains("prolit_capture_truth") || j["prolit_capture_truth"] != 1)
    fail(truthFile.string(), "not a prolit capture truth file (\"prolit_capture_truth\": 1)");
  for (const auto& [key, value] : j.items())
    if (key != "prolit_capture_truth" && key != "objects" && key != "instance_mask" && key != "depth" && key != "sequence" && key != "description")
      fail(rd.where("/" + key), "unknown key '{}'", key);
  const json& objects = rd.at(j, "objects", "/");
  if (!objects.is_array() || objects.size() > 255) fail(rd.where("/objects"), "expected a list of at most 255 objects");
  const int c = f.rig.centreView(), w = f.rig.spec().width, h = f.rig.spec().height;
  f.objects.clear();
  for (size_t k = 0; k < objects.size(); ++k) {
    const std::string at = fmt::format("/objects/{}", k);
    const json& o = objects[k];
    for (const auto& [key, value] : o.items())
      if (key != "class" && key != "class_id" && key != "camera_from_object") fail(rd.where(at + "/" + key), "unknown key '{}'", key);
    FrameObject ob;
    ob.className = rd.string(rd.at(o, "class", at), at + "/class");
    if (ob.className.empty() || ob.className.size() > 64) fail(rd.where(at + "/class"), "expected a class name of 1-64 characters");
    ob.name = ob.className;
    ob.classId = int(rd.integer(rd.at(o, "class_id", at), at + "/class_id", 1, 65535));
    ob.instanceId = int(k + 1);
    const Mat4d m = rd.matrix<4, 4>(rd.at(o, "camera_from_object", at), at + "/camera_from_object");
    const Mat3d R = m.topLeftCorner<3, 3>();
    if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1) || (R * R.transpose() - Mat3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
      fail(rd.where(at + "/camera_from_object"), "is not a rigid transform (rotation orthonormal to 1e-6 with determinant +1, last row 0 0 0 1)");
    ob.cameraRotationFromObject = R;
    ob.cameraFromObjectT = m.topRightCorner<3, 1>();
    if (!(ob.cameraFromObjectT.z() > 0.0) || ob.cameraFromObjectT.norm() > 1e4)
      fail(rd.where(at + "/camera_from_object"), "puts the object at z = {} m: it must lie in front of the centre view, within 10 km", ob.cameraFromObjectT.z());
    f.objects.push_back(std::move(ob));
  }
  // Optional images, named relative to the truth file's folder: one safe name each, never a path.
  ImageShape maskShape;
  auto image = [&](const char* key, ImageShape* shapeOut = nullptr) -> fs::path {
    if (!j.contains(key)) return {};
    const std::string name = rd.string(j[key], std::string("/") + key);
    if (!isSafeFileName(name)) fail(rd.where(std::string("/") + key), "'{}' is not a plain file name (no folders, no leading dot)", name);
    const fs::path p = truthFile.parent_path() / name;
    if (!isRegularFileNotLink(p)) fail(p.string(), "is missing or not a regular file (named by {} at /{})", truthFile.string(), key);
    const ImageShape shape = readImageShape(p);
    if (shape.width != w || shape.height != h || shape.channels != 1)
      fail(p.string(), "is {} x {} px with {} channels; the centre view is {} x {}, one channel expected", shape.width, shape.height, shape.channels, w, h);
    if (shapeOut) *shapeOut = shape;
    return p;
  };
  f.truthInstanceMask = image("instance_mask", &maskShape);
  f.truthDepth = image("depth");
  if (!f.truthDepth.empty() && f.truthDepth.extension() != ".exr")
    fail(f.truthDepth.string(), "the depth is a float EXR (z-depth in metres, as prolit's labels/*_depth.exr)");
  if (!f.truthInstanceMask.empty()) {
    // 16-bit, as prolit's own instance labels (an 8-bit one would be scaled by 257 when read as 16).
    const int bits = maskShape.bitsPerChannel;
    if (bits != 16 || f.truthInstanceMask.extension() != ".png")
      fail(f.truthInstanceMask.string(), "an instance mask is a 16-bit grey PNG, as prolit's labels/*_instance.png (this one has {}-bit samples)", bits);
    const std::vector<uint16_t> values = readImage<uint16_t>(f.truthInstanceMask, 1).pixels;
    std::vector<int64_t> count(f.objects.size() + 1, 0);
    for (uint16_t v : values) {
      if (v > f.objects.size())
        fail(f.truthInstanceMask.string(), "has value {}, but {} lists {} objects (value k is objects[k - 1], 0 none)", v, truthFile.string(), f.objects.size());
      ++count[v];
    }
    for (size_t k = 0; k < f.objects.size(); ++k) f.objects[k].visiblePixels = {{c, count[k + 1]}};
  }
  if (j.contains("sequence")) f.sequence = rd.integer(j["sequence"], "/sequence", 0, int64_t(1) << 52);
  f.json["truth"] = truthFile.string();
}

}  // namespace prolit::io
