// prolit validate: completeness, checksums, images and label consistency of a dataset.
#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/generator/dataset.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>
#include <prolit/renderer/frame_writer.h>

#include <fmt/format.h>

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

namespace prolit {

namespace fs = std::filesystem;
using json = nlohmann::json;

using io::readFile;

namespace {

// A path listed in a checksum file must stay inside the frame folder.
bool safeRelativePath(const std::string& rel) {
  const fs::path p(rel);
  if (rel.empty() || p.is_absolute()) return false;
  for (const fs::path& part : p)
    if (part == ".." || part == ".") return false;
  return true;
}

template <typename T>
bool readLabel(const fs::path& path, int w, int h, io::Image<T>& img, std::string& why) {
  try {
    img = io::readImage<T>(path, 1);
  } catch (const Error& e) {
    why = e.what();
    return false;
  }
  if (img.width != w || img.height != h) {
    why = fmt::format("{} is {}x{}, expected {}x{}", path.filename().string(), img.width, img.height, w, h);
    return false;
  }
  return true;
}

void validateFrame(const fs::path& dir, int64_t frame, const json& identity, std::vector<ValidationProblem>& problems) {
  auto problem = [&](std::string what) { problems.push_back({frame, std::move(what)}); };
  // Checksums: every listed file is a regular file inside the folder and matches, every file is listed.
  std::set<std::string> listed;
  {
    std::istringstream sums(readFile(dir / kChecksumFile, uint64_t(16) << 20));
    std::string line;
    while (std::getline(sums, line)) {
      if (line.size() < 67) {
        problem("malformed line in checksums.sha256");
        continue;
      }
      const std::string hash = line.substr(0, 64), name = line.substr(66);
      if (!safeRelativePath(name)) {
        problem("checksums.sha256 lists a path outside the frame: " + name);
        continue;
      }
      listed.insert(name);
      if (!fs::exists(fs::symlink_status(dir / name))) {
        problem(name + " is missing");
        continue;
      }
      if (!io::isRegularFileNotLink(dir / name)) {
        problem(name + " is not a regular file");
        continue;
      }
      if (sha256File((dir / name).string()) != hash) problem(name + " does not match its checksum");
    }
  }
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).generic_string();
    if (e.is_symlink() || (!e.is_regular_file() && !e.is_directory())) {
      problem(rel + " is not a regular file or folder");
      continue;
    }
    if (e.is_regular_file() && rel != kChecksumFile && !listed.count(rel)) problem(rel + " is not in checksums.sha256");
  }
  // frame.json through the typed reader: every number checked, every index bounded.
  io::FrameRecord rec;
  try {
    rec = io::readFrameRecord(dir);
  } catch (const Error& e) {
    return problem(e.what());
  }
  const RigSpec& r = rec.rig.spec();
  const json& idRig = identity.at("rig");
  if (r.width != idRig.at("width").get<int>() || r.height != idRig.at("height").get<int>() || r.rows != idRig.at("rows").get<int>() ||
      r.cols != idRig.at("cols").get<int>())
    return problem("frame.json's rig differs from dataset.json's");
  const int w = r.width, h = r.height;
  for (int v = 0; v < rec.rig.viewCount(); ++v) {
    try {
      const io::Image<uint8_t> img = io::readImage<uint8_t>(rec.viewImage(v), 3);
      if (img.width != w || img.height != h) problem(fmt::format("{} is {}x{}, expected {}x{}", rec.viewImage(v).filename().string(), img.width, img.height, w, h));
    } catch (const Error& e) {
      problem(e.what());
    }
  }
  // Centre-view labels agree with each other and with frame.json.
  const int centre = rec.rig.centreView();
  io::Image<uint16_t> inst, cls;
  io::Image<uint8_t> seg;
  std::string why;
  if (!readLabel(rec.labelImage(centre, "instance"), w, h, inst, why)) return problem("instance mask " + why);
  if (!readLabel(rec.labelImage(centre, "class"), w, h, cls, why)) return problem("class mask " + why);
  if (!readLabel(rec.labelImage(centre, "segmentation"), w, h, seg, why)) return problem("segmentation " + why);
  io::Image<float> depth;
  const bool depthRead = readLabel(rec.labelImage(centre, "depth"), w, h, depth, why);
  if (!depthRead) problem("depth " + why);
  if (!rec.instanceNames.empty())
    for (size_t p = 0; p < inst.pixels.size(); ++p)
      if (inst.pixels[p] != 0 && !rec.instanceNames.count(inst.pixels[p])) {
        problem(fmt::format("pixel {}: instance {} is not listed in frame.json's instances", p, inst.pixels[p]));
        break;
      }
  std::map<int, int> classOf;  // labelled instance -> class
  for (const io::FrameObject& o : rec.objects) classOf[o.instanceId] = o.classId;
  for (size_t p = 0; p < inst.pixels.size(); ++p) {
    const auto it = classOf.find(inst.pixels[p]);
    const bool labelled = it != classOf.end();
    if (labelled && cls.pixels[p] != it->second) {
      problem(fmt::format("pixel {}: class {} but instance {} has class {}", p, cls.pixels[p], inst.pixels[p], it->second));
      break;
    }
    if (seg.pixels[p] != 0 && !labelled) {  // transparent/boundary pixels belong to a labelled object (opaque parts, e.g. a cap, may not be transparent)
      problem(fmt::format("pixel {}: segmentation {} on instance {}, which is not a labelled object", p, seg.pixels[p], inst.pixels[p]));
      break;
    }
  }
  // Poses and K: the model's projected bounding box holds the object's mask, and the projected
  // centre (frame.json) lands on or next to it. Poses are relative to the rig frame; the centre
  // view sits there for odd row/column counts.
  const Mat4d viewFromRig = rec.rig.worldFromView(centre).inverse() * rec.rig.worldFromCamera();
  const Mat3d K = rec.rig.intrinsics(centre);
  for (const io::FrameObject& o : rec.objects) {
    int count = 0;
    for (uint16_t v : inst.pixels) count += v == o.instanceId;
    if (count == 0) continue;
    const Mat4d viewFromObject = viewFromRig * o.cameraFromObject();
    double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d corner3(corner & 1 ? o.bboxMax.x() : o.bboxMin.x(), corner & 2 ? o.bboxMax.y() : o.bboxMin.y(), corner & 4 ? o.bboxMax.z() : o.bboxMin.z());
      const Vec3d pc = (viewFromObject * corner3.homogeneous()).head<3>();
      const Vec3d uv = K * (pc / pc.z());
      u0 = std::min(u0, uv.x());
      v0 = std::min(v0, uv.y());
      u1 = std::max(u1, uv.x());
      v1 = std::max(v1, uv.y());
    }
    int outside = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (inst.at(x, y) == o.instanceId && (x < u0 - 1 || x > u1 + 1 || y < v0 - 1 || y > v1 + 1)) ++outside;
    if (outside > 0) problem(fmt::format("object {}: {} mask pixels outside the projection of its pose", o.name, outside));
    // (A centre off the image belongs to a truncated object, e.g. with a negative camera.margin_px.)
    if (const std::optional<Vec2d>& c2 = o.centrePerView[size_t(centre)];
        c2 && c2->x() >= -0.5 && c2->y() >= -0.5 && c2->x() < w - 0.5 && c2->y() < h - 0.5) {
      const int cx = int(std::lround(c2->x())), cy = int(std::lround(c2->y()));
      bool near = false;
      for (int dy = -3; dy <= 3 && !near; ++dy)
        for (int dx = -3; dx <= 3 && !near; ++dx) {
          const int x = cx + dx, y = cy + dy;
          near = x >= 0 && y >= 0 && x < w && y < h && inst.at(x, y) == o.instanceId;
        }
      // Off its own mask is right when something nearer covers the centre: another instance whose
      // first surface there (depth label) lies in front of the object's centre. A few pixels of a
      // mostly hidden object may also miss it.
      const Vec3d centreInView = (viewFromObject * o.centreObject.homogeneous()).head<3>();
      bool hidden = count < 50;
      if (!near && cx >= 0 && cy >= 0 && cx < w && cy < h && inst.at(cx, cy) != o.instanceId && depthRead)
        hidden = hidden || depth.at(cx, cy) < centreInView.z();
      if (!near && !hidden) problem(fmt::format("object {}: projected centre ({}, {}) is not on its mask", o.name, cx, cy));
    }
  }
}

// Dataset level: every file of the dataset is covered by the checksum chain
// (manifest -> dataset.json -> scenario.json and models; manifest -> each frame's checksums), and
// nothing unlisted lies in it.
void validateIdentityFiles(const fs::path& root, const json& identity, std::vector<ValidationProblem>& problems) {
  auto problem = [&](std::string what) { problems.push_back({-1, std::move(what)}); };
  static const std::set<std::string> topLevel = {"dataset.json", "scenario.json", "manifest.json", "manifests", "frames", "models", "preview"};
  for (const auto& e : fs::directory_iterator(root)) {
    const std::string name = e.path().filename().string();
    if (!topLevel.count(name)) problem(fmt::format("{} does not belong to a dataset (leftover of an interrupted run, or added)", name));
  }
  const fs::path scenario = root / "scenario.json";
  if (!io::isRegularFileNotLink(scenario)) {
    problem("scenario.json is missing or not a regular file");
  } else {
    try {
      if (fmt::format("{:016x}", scenarioDocumentHash(scenario.string())) != identity.value("scenario_hash", ""))
        problem("scenario.json differs from the scenario dataset.json was generated from (scenario_hash)");
    } catch (const Error& e) {
      problem(e.what());
    }
  }
  std::set<std::string> models;
  for (const json& c : identity.value("classes", json::array())) {
    if (!c.is_object() || c.value("mesh", "built-in") == "built-in") continue;
    const std::string mesh = c.value("mesh", "");
    if (mesh.rfind("models/", 0) != 0 || !io::isSafeFileName(mesh.substr(7))) {
      problem(fmt::format("dataset.json names an unsafe model path '{}'", mesh));
      continue;
    }
    models.insert(mesh.substr(7));
    if (!io::isRegularFileNotLink(root / mesh)) problem(mesh + " is missing or not a regular file");
    else if (sha256File((root / mesh).string()) != c.value("mesh_sha256", "")) problem(mesh + " differs from dataset.json's mesh_sha256");
  }
  if (fs::exists(root / "models"))
    for (const auto& e : fs::directory_iterator(root / "models"))
      if (!models.count(e.path().filename().string())) problem(fmt::format("models/{} is not a model of dataset.json", e.path().filename().string()));
}

}  // namespace

std::vector<ValidationProblem> validateDataset(const std::string& dir) {
  std::vector<ValidationProblem> problems;
  const fs::path root(dir);
  json identity;
  try {
    identity = json::parse(readFile(root / "dataset.json", uint64_t(64) << 20));
    (void)identity.at("rig").at("width");
    (void)identity.at("frames").get<int64_t>();
  } catch (const std::exception& e) {
    return {{-1, fmt::format("{}: {}", (root / "dataset.json").string(), e.what())}};
  }
  if (identity.value("format", "") != "prolit-dataset" || identity.value("format_version", 0) != 1)
    return {{-1, "dataset.json is not a prolit-dataset version 1"}};
  const int64_t total = identity["frames"];
  if (total < 1 || total > (int64_t(1) << 40)) return {{-1, "dataset.json: frames out of range"}};
  validateIdentityFiles(root, identity, problems);
  std::map<int64_t, std::string> expected;  // frame -> checksums digest from the manifest
  if (fs::exists(root / "manifest.json")) {
    try {
      const json manifest = json::parse(readFile(root / "manifest.json", uint64_t(1) << 30));
      if (manifest.at("dataset_sha256") != sha256File((root / "dataset.json").string()))
        problems.push_back({-1, "manifest.json belongs to another dataset.json"});
      for (const json& f : manifest.at("frames")) {
        const int64_t k = f.at("frame").get<int64_t>();
        if (k < 0 || k >= total || expected.count(k)) {
          problems.push_back({-1, fmt::format("manifest.json lists frame {} twice or out of range", k)});
          continue;
        }
        expected[k] = f.at("checksums_sha256").get<std::string>();
      }
      if (int64_t(expected.size()) != total)
        problems.push_back({-1, fmt::format("manifest.json lists {} frames, dataset.json has {}", expected.size(), total)});
    } catch (const std::exception& e) {
      problems.push_back({-1, fmt::format("{}: malformed: {}", (root / "manifest.json").string(), e.what())});
    }
  } else {
    problems.push_back({-1, "manifest.json is missing (a shard has not finished; run the missing shards or prolit merge)"});
  }
  if (fs::exists(root / "frames"))
    for (const auto& e : fs::directory_iterator(root / "frames")) {
      const std::string name = e.path().filename().string();
      int64_t k = -1;
      if (name.size() == 6 && name.find_first_not_of("0123456789") == std::string::npos) k = std::stoll(name);
      if (k < 0 || k >= total) problems.push_back({-1, fmt::format("frames/{} is not a frame of this dataset (leftover or added)", name)});
    }
  for (int64_t k = 0; k < total; ++k) {
    const fs::path frameDir = root / "frames" / io::frameFolderName(k);
    if (!io::isRegularFileNotLink(frameDir / kChecksumFile)) {
      problems.push_back({k, "frame is missing or incomplete"});
      continue;
    }
    if (!expected.count(k)) problems.push_back({k, "frame is not listed in manifest.json"});
    else if (sha256File((frameDir / kChecksumFile).string()) != expected[k]) problems.push_back({k, "checksums.sha256 differs from the manifest"});
    try {
      validateFrame(frameDir, k, identity, problems);
    } catch (const std::exception& e) {  // unreadable files
      problems.push_back({k, fmt::format("{}: malformed or unreadable: {}", (frameDir / "frame.json").string(), e.what())});
    }
  }
  return problems;
}

}  // namespace prolit
