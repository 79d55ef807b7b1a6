// Captures: plain folders of sub-aperture images with a camera file, read into the same
// FrameRecord the estimator takes from prolit frames.
#include <prolit/core/error.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>

#include "checked_json.h"

#include <map>
#include <regex>

namespace prolit::io {

SubApertureFolder findSubApertureViews(const fs::path& dir) {
  if (!fs::is_directory(dir)) fail(dir.string(), "is not a folder");
  const std::regex prolitName(R"(view_r(\d{1,2})_c(\d{1,2})\.png)"), lytroName(R"(Sub(\d{1,2})_(\d{1,2})\.png)");
  std::map<std::pair<int, int>, fs::path> views;
  SubApertureFolder f;
  bool prolitNames = false, lytroNames = false;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    std::smatch m;
    int r = -1, c = -1;
    if (std::regex_match(n, m, prolitName)) {
      r = std::stoi(m[1]);
      c = std::stoi(m[2]);
      prolitNames = true;
    } else if (std::regex_match(n, m, lytroName)) {
      lytroNames = true;
      r = std::stoi(m[1]) - 1;
      c = std::stoi(m[2]) - 1;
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

}  // namespace prolit::io
