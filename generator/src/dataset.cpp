#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/generator/dataset.h>
#include <prolit/generator/sampler.h>
#include <prolit/io/files.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/json_read.h>
#include <prolit/version.h>


#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

namespace prolit {

namespace fs = std::filesystem;
using json = nlohmann::json;

using io::readFile;
using io::writeFileAtomic;

namespace {

// The dataset's identity. Paths never enter it (shards may spell the scenario path differently);
// contents do: user meshes are copied into DIR/models/ and named with their sha256, user
// environments by the sha256 of their files, so changing any input file is a different dataset.
json datasetIdentity(const Scenario& s, uint64_t seed, int64_t frames, bool labelsAllViews, bool exr) {
  json classes = json::array();
  const json models = glasswareModelsInfo();
  for (const ObjectClassSpec& c : s.classes) {
    json e = {{"name", c.name}, {"class_id", c.classId}};
    if (c.meshFile.empty()) {
      e["mesh"] = "built-in";
      if (models.contains(c.name)) e["models_info"] = models[c.name];
    } else {
      e["mesh"] = "models/" + c.name + fs::path(c.meshFile).extension().string();
      e["mesh_sha256"] = sha256File(c.meshFile);
      e["scale"] = c.scale;
    }
    classes.push_back(e);
  }
  json environments = json::array();
  for (const EnvironmentChoice& e : s.environments.choices) {
    json j = {{"name", e.name}, {"weight", e.weight}};
    if (!e.gltf.empty()) j["gltf_sha256"] = sha256File(e.gltf);
    if (!e.map.empty()) j["map_sha256"] = sha256File(e.map);
    environments.push_back(j);
  }
  const RigSpec& r = s.rig;
  return {{"format", "prolit-dataset"},
          {"format_version", 1},
          {"generator_version", PROLIT_VERSION},
          {"scenario_file", "scenario.json"},
          {"scenario_hash", fmt::format("{:016x}", s.hash)},
          {"seed", seed},
          {"frames", frames},
          {"frames_per_sequence", s.framesPerSequence},
          {"labels", labelsAllViews ? "all-views" : "centre-view"},
          {"exr_views", exr},
          {"frame_folder", "frames/{frame:06d}"},
          {"rig", {{"rows", r.rows}, {"cols", r.cols}, {"baseline_m", r.baseline}, {"width", r.width}, {"height", r.height}, {"fx", r.fx}, {"fy", r.fy}}},
          {"classes", classes},
          {"environments", environments},
          {"units", "metres; camera frames OpenCV (x right, y down, z forward); poses object-to-rig-camera; view k = row * cols + col from the top left"}};
}

std::string shardManifestName(const ShardSpec& s) { return fmt::format("shard-{:05d}-of-{:05d}.json", s.index, s.count); }

// A bounded queue between the renderer (producer) and the writer thread (consumer).
template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity) {}
  void push(T v) {
    std::unique_lock lock(m_);
    notFull_.wait(lock, [&] { return q_.size() < capacity_ || closed_; });
    q_.push_back(std::move(v));
    notEmpty_.notify_one();
  }
  bool pop(T& v) {
    std::unique_lock lock(m_);
    notEmpty_.wait(lock, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return false;
    v = std::move(q_.front());
    q_.pop_front();
    notFull_.notify_one();
    return true;
  }
  void close() {
    std::lock_guard lock(m_);
    closed_ = true;
    notEmpty_.notify_all();
    notFull_.notify_all();
  }

 private:
  size_t capacity_;
  std::mutex m_;
  std::condition_variable notFull_, notEmpty_;
  std::deque<T> q_;
  bool closed_ = false;
};

struct PendingFrame {
  int64_t frame = 0;
  FrameSample sample;
  LightFieldImage image;
};

std::optional<int> envInt(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return std::nullopt;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (*end != '\0') fail(name, "environment variable is not an integer: '{}'", v);
  return int(x);
}

}  // namespace

FrameRange shardFrames(int64_t frames, const ShardSpec& s) {
  // 128-bit products: frames (up to 2^40) times a shard index must not overflow.
  return {int64_t(__int128(frames) * s.index / s.count), int64_t(__int128(frames) * (s.index + 1) / s.count)};
}

ShardSpec resolveShard(std::optional<int> index, std::optional<int> count) {
  if (!index) {
    if (auto id = envInt("SLURM_ARRAY_TASK_ID")) {
      index = *id - envInt("SLURM_ARRAY_TASK_MIN").value_or(0);
      if (!count) count = envInt("SLURM_ARRAY_TASK_COUNT");
    } else if (auto k8s = envInt("JOB_COMPLETION_INDEX")) {
      index = *k8s;
      if (!count) fail("JOB_COMPLETION_INDEX", "is set but --shard-count is not (Kubernetes does not export the count: pass spec.completions)");
    }
  }
  ShardSpec s{index.value_or(0), count.value_or(1)};
  if (s.count < 1) fail("shard", "shard count {} must be >= 1", s.count);
  if (s.index < 0 || s.index >= s.count) fail("shard", "shard index {} outside [0, {})", s.index, s.count);
  return s;
}

std::string frameFolderName(int64_t frame) { return fmt::format("{:06d}", frame); }

GenerateReport generateDataset(const GenerateOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.frames < 1) fail("generate", "--frames must be >= 1");
  const Scenario scenario = loadScenario(o.scenarioPath);
  // A user mesh is read as a mesh before anything is created or copied: a file that is not one
  // ("mesh": "/etc/shadow") stops here and never lands in DIR/models.
  for (const ObjectClassSpec& c : scenario.classes)
    if (!c.meshFile.empty()) checkMeshStructure(loadMeshFile(c.meshFile));
  const fs::path root(o.out);
  std::error_code ec;
  fs::create_directories(root / "frames", ec);
  if (ec) fail(root.string(), "cannot create the dataset folder: {}", ec.message());
  fs::create_directories(root / "manifests", ec);
  // Identity: the first process creates it (exclusively: a hard link fails if the name exists, so
  // two shards started together cannot both win); every later one must find the same bytes.
  const std::string identity = datasetIdentity(scenario, o.seed, o.frames, o.labelsAllViews, o.exr).dump(2) + "\n";
  const fs::path identityPath = root / "dataset.json";
  if (!fs::exists(identityPath)) {
    writeFileAtomic(root / "scenario.json", readFile(o.scenarioPath));
    fs::create_directories(root / "models", ec);
    for (const ObjectClassSpec& c : scenario.classes)
      if (!c.meshFile.empty()) writeFileAtomic(root / "models" / (c.name + fs::path(c.meshFile).extension().string()), readFile(c.meshFile));
    std::random_device rd;
    const fs::path tmp = root / fmt::format(".dataset.json.partial-{:08x}", rd());
    writeFileAtomic(tmp, identity);
    fs::create_hard_link(tmp, identityPath, ec);  // fails when another process created it first
    fs::remove(tmp, ec);
  }
  if (readFile(identityPath) != identity)
    fail(identityPath.string(), "the folder holds a different dataset (scenario, input files, seed, frame count, options or version differ); use another --out");
  const FrameRange range = shardFrames(o.frames, o.shard);
  GenerateReport report;
  std::vector<int64_t> todo;
  for (int64_t k = range.begin; k < range.end; ++k) {
    const fs::path dir = root / "frames" / frameFolderName(k);
    if (fs::exists(dir / kChecksumFile)) {
      if (!o.resume) fail(dir.string(), "frame already exists; use --resume to continue an interrupted run");
      ++report.skipped;
      continue;
    }
    todo.push_back(k);
  }
  // Leftovers of frames this shard owns that were in flight when a previous run died
  // (".NNNNNN.partial-*"). Other shards' temporaries are never touched: they may be writing now.
  const std::set<int64_t> mine(todo.begin(), todo.end());
  for (const auto& e : fs::directory_iterator(root / "frames")) {
    const std::string name = e.path().filename().string();
    if (name.size() < 9 || name[0] != '.' || name.find(".partial-") == std::string::npos) continue;
    int64_t k = -1;
    try {
      k = std::stoll(name.substr(1, name.find('.', 1) - 1));
    } catch (...) {
      continue;
    }
    if (!mine.count(k)) continue;
    if (!o.resume) fail(e.path().string(), "leftover of an interrupted run; use --resume (it removes these)");
    fs::remove_all(e.path(), ec);
  }
  const FrameSampler sampler(scenario);
  BoundedQueue<std::unique_ptr<PendingFrame>> queue(2);
  std::string writeError;
  std::mutex errorMutex;
  double writeSeconds = 0.0;
  std::thread writer([&] {
    std::unique_ptr<PendingFrame> p;
    while (queue.pop(p)) {
      const auto w0 = std::chrono::steady_clock::now();
      try {
        FrameWriteOptions wo;
        wo.exr = o.exr;
        wo.labelledObjectsOnly = true;
        // Paths are not content: the frame names the dataset's copy of the scenario.
        p->sample.scene.source = "scenario.json";
        wo.sample = p->sample.record;
        wo.sample["scenario"] = "scenario.json";
        wo.checksums = true;
        writeFrame((root / "frames" / frameFolderName(p->frame)).string(), p->sample.scene, p->sample.rig, p->image, p->sample.settings, wo);
      } catch (const std::exception& e) {
        std::lock_guard lock(errorMutex);
        if (writeError.empty()) writeError = fmt::format("frame {}: {}", p->frame, e.what());
      }
      writeSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      p.reset();
    }
  });
  auto stopWriter = [&] {
    queue.close();
    if (writer.joinable()) writer.join();
  };
  try {
    int64_t done = 0;
    for (int64_t k : todo) {
      {
        std::lock_guard lock(errorMutex);
        if (!writeError.empty()) break;
      }
      auto p = std::make_unique<PendingFrame>();
      p->frame = k;
      try {
        p->sample = sampler.sample(o.seed, k);
      } catch (const Error& e) {
        fail(fmt::format("frame {}", k), "{}", e.what());
      }
      p->sample.settings.threads = o.threads;
      p->sample.settings.labelsAllViews = o.labelsAllViews;
      const auto r0 = std::chrono::steady_clock::now();
      {
        const CompiledScene compiled(p->sample.scene, o.threads);
        p->image = renderLightField(compiled, p->sample.rig, p->sample.settings);
      }
      report.renderSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
      queue.push(std::move(p));
      ++report.rendered;
      ++done;
      if (o.progress) o.progress(done, int64_t(todo.size()), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  } catch (...) {
    stopWriter();
    throw;
  }
  stopWriter();
  report.writeSeconds = writeSeconds;
  if (!writeError.empty()) fail(o.out, "{} (frames written before it are kept; rerun with --resume)", writeError);

  // Shard manifest: every frame of the range with the digest of its checksums file.
  json frames = json::array();
  for (int64_t k = range.begin; k < range.end; ++k) {
    const fs::path sums = root / "frames" / frameFolderName(k) / kChecksumFile;
    frames.push_back({{"frame", k}, {"folder", "frames/" + frameFolderName(k)}, {"checksums_sha256", sha256File(sums.string())}});
  }
  const json shardManifest = {{"shard_index", o.shard.index}, {"shard_count", o.shard.count}, {"begin", range.begin}, {"end", range.end}, {"frames", frames}};
  writeFileAtomic(root / "manifests" / shardManifestName(o.shard), shardManifest.dump(1) + "\n");
  report.manifestWritten = assembleManifest(o.out);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

bool assembleManifest(const std::string& dir) {
  const fs::path root(dir);
  const json identity = json::parse(readFile(root / "dataset.json"));
  const int64_t total = identity["frames"].get<int64_t>();
  // Group shard manifests by shard count; any complete group (all indices present) will do.
  std::map<int, std::map<int, fs::path>> groups;
  const std::regex name(R"(shard-(\d+)-of-(\d+)\.json)");
  if (!fs::exists(root / "manifests")) return false;
  for (const auto& e : fs::directory_iterator(root / "manifests")) {
    std::smatch m;
    const std::string fname = e.path().filename().string();
    if (std::regex_match(fname, m, name)) groups[std::stoi(m[2])][std::stoi(m[1])] = e.path();
  }
  for (const auto& [count, shards] : groups) {
    if (int(shards.size()) != count) continue;
    json frames = json::array();
    for (const auto& [index, path] : shards) {
      const json shard = json::parse(readFile(path));  // named: a range-for over a temporary's member dangles
      for (const json& f : shard["frames"]) frames.push_back(f);
    }
    if (int64_t(frames.size()) != total) continue;
    const json manifest = {{"format", "prolit-dataset-manifest"},
                           {"format_version", 1},
                           {"dataset_sha256", sha256File((root / "dataset.json").string())},
                           {"frames", frames}};
    writeFileAtomic(root / "manifest.json", manifest.dump(1) + "\n");
    return true;
  }
  return false;
}

void mergeDatasets(const std::string& out, const std::vector<std::string>& inputs) {
  if (inputs.empty()) fail("merge", "no input datasets");
  const fs::path root(out);
  std::string identity;
  for (const std::string& in : inputs) {
    const std::string id = readFile(fs::path(in) / "dataset.json");
    if (identity.empty()) identity = id;
    if (id != identity) fail(in, "dataset.json differs from {}: not shards of one dataset", inputs.front());
  }
  std::error_code ec;
  fs::create_directories(root / "frames", ec);
  if (ec) fail(out, "cannot create folder: {}", ec.message());
  fs::create_directories(root / "manifests", ec);
  if (fs::exists(root / "dataset.json") && readFile(root / "dataset.json") != identity) fail(out, "holds a different dataset");
  writeFileAtomic(root / "dataset.json", identity);
  writeFileAtomic(root / "scenario.json", readFile(fs::path(inputs.front()) / "scenario.json"));
  for (const std::string& in : inputs) {
    for (const auto& e : fs::directory_iterator(fs::path(in) / "frames")) {
      const std::string name = e.path().filename().string();
      if (name.rfind('.', 0) == 0) continue;  // an interrupted frame
      const fs::path target = root / "frames" / name;
      if (fs::exists(target)) {
        if (readFile(target / kChecksumFile) != readFile(e.path() / kChecksumFile)) fail(target.string(), "frame exists with different content");
        continue;
      }
      // Copy (hard links where the file system allows) under a hidden name, then rename.
      const fs::path tmp = root / "frames" / ("." + name + ".partial-merge");
      fs::remove_all(tmp, ec);
      fs::create_directories(tmp, ec);
      for (const auto& f : fs::recursive_directory_iterator(e.path())) {
        const fs::path rel = fs::relative(f.path(), e.path());
        if (f.is_directory()) {
          fs::create_directories(tmp / rel);
          continue;
        }
        fs::create_hard_link(f.path(), tmp / rel, ec);
        if (ec) fs::copy_file(f.path(), tmp / rel);
      }
      fs::rename(tmp, target);
    }
    for (const auto& e : fs::directory_iterator(fs::path(in) / "manifests"))
      if (!fs::exists(root / "manifests" / e.path().filename())) fs::copy_file(e.path(), root / "manifests" / e.path().filename());
  }
  if (!assembleManifest(out)) fail(out, "merged shards do not cover every frame: some shard is missing or incomplete");
}

namespace {

bool readImage(const fs::path& path, int w, int h, int channels, OIIO::TypeDesc type, void* data, std::string& why) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) {
    why = "cannot decode";
    return false;
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width != w || spec.height != h || spec.nchannels != channels) {
    why = fmt::format("is {}x{}x{}, expected {}x{}x{}", spec.width, spec.height, spec.nchannels, w, h, channels);
    return false;
  }
  if (!in->read_image(0, 0, 0, channels, type, data)) {
    why = "decode failed";
    return false;
  }
  return true;
}

void validateFrame(const fs::path& dir, int64_t frame, const json& identity, std::vector<ValidationProblem>& problems) {
  auto problem = [&](std::string what) { problems.push_back({frame, std::move(what)}); };
  // Checksums: every listed file matches, and every file is listed.
  std::set<std::string> listed;
  {
    std::ifstream sums(dir / kChecksumFile);
    std::string line;
    while (std::getline(sums, line)) {
      if (line.size() < 67) {
        problem("malformed line in checksums.sha256");
        continue;
      }
      const std::string hash = line.substr(0, 64), name = line.substr(66);
      listed.insert(name);
      if (!fs::exists(dir / name)) {
        problem(name + " is missing");
        continue;
      }
      if (sha256File((dir / name).string()) != hash) problem(name + " does not match its checksum");
    }
  }
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) {
      const std::string rel = fs::relative(e.path(), dir).generic_string();
      if (rel != kChecksumFile && !listed.count(rel)) problem(rel + " is not in checksums.sha256");
    }
  json fj;
  try {
    fj = json::parse(readFile(dir / "frame.json"));
  } catch (const std::exception& e) {
    return problem(std::string("frame.json: ") + e.what());
  }
  const int w = identity.at("rig").at("width"), h = identity.at("rig").at("height");
  const int views = identity.at("rig").at("rows").get<int>() * identity.at("rig").at("cols").get<int>();
  std::vector<uint8_t> rgb(size_t(w) * h * 3);
  std::string why;
  for (json& v : fj["views"])
    if (!readImage(dir / (v["name"].get<std::string>() + ".png"), w, h, 3, OIIO::TypeDesc::UINT8, rgb.data(), why))
      problem(v["name"].get<std::string>() + ".png " + why);
  if (int(fj["views"].size()) != views) problem(fmt::format("frame.json lists {} views, the rig has {}", fj["views"].size(), views));
  // Centre-view labels agree with each other and with frame.json.
  const int centre = fj["rig"]["centre_view"];
  const std::string base = (dir / "labels" / fj["views"][size_t(centre)]["name"].get<std::string>()).string();
  std::vector<uint16_t> inst(size_t(w) * h), cls(size_t(w) * h);
  std::vector<uint8_t> seg(size_t(w) * h);
  if (!readImage(base + "_instance.png", w, h, 1, OIIO::TypeDesc::UINT16, inst.data(), why)) return problem("instance mask " + why);
  if (!readImage(base + "_class.png", w, h, 1, OIIO::TypeDesc::UINT16, cls.data(), why)) return problem("class mask " + why);
  if (!readImage(base + "_segmentation.png", w, h, 1, OIIO::TypeDesc::UINT8, seg.data(), why)) return problem("segmentation " + why);
  std::map<int, int> classOf;  // labelled instance -> class
  for (json& o : fj["objects"]) classOf[o["instance_id"]] = o["class_id"];
  for (size_t p = 0; p < inst.size(); ++p) {
    const auto it = classOf.find(inst[p]);
    const bool labelled = it != classOf.end();
    if (labelled && cls[p] != it->second) {
      problem(fmt::format("pixel {}: class {} but instance {} has class {}", p, cls[p], inst[p], it->second));
      break;
    }
    if (seg[p] != 0 && !labelled) {  // transparent/boundary pixels belong to a labelled object (opaque parts, e.g. a cap, may not be transparent)
      problem(fmt::format("pixel {}: segmentation {} on instance {}, which is not a labelled object", p, seg[p], inst[p]));
      break;
    }
  }
  // Poses and K: the model's projected bounding box holds the object's mask, and the projected
  // centre (frame.json) lands on or next to it.
  json& view = fj["views"][size_t(centre)];
  // Poses are relative to the rig frame; the centre view sits there for odd row/column counts.
  Mat4d rigWorld = Mat4d::Identity(), viewWorld = Mat4d::Identity();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      rigWorld(r, c) = fj["rig"]["world_from_camera"][r][c];
      viewWorld(r, c) = view["world_from_camera"][r][c];
    }
  const Mat4d viewFromRig = viewWorld.inverse() * rigWorld;
  Mat3d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K(r, c) = view["K"][r][c];
  for (json& o : fj["objects"]) {
    const int id = o["instance_id"];
    int count = 0;
    for (uint16_t v : inst) count += v == id;
    if (count == 0) continue;
    Mat3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = o["pose_camera_from_object"]["R"][r][c];
    Vec3d t(o["pose_camera_from_object"]["t_m"][0], o["pose_camera_from_object"]["t_m"][1], o["pose_camera_from_object"]["t_m"][2]);
    R = viewFromRig.topLeftCorner<3, 3>() * R;
    t = viewFromRig.topLeftCorner<3, 3>() * t + viewFromRig.topRightCorner<3, 1>();
    double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
    const Vec3d lo(o["bbox_object_m"]["min"][0], o["bbox_object_m"]["min"][1], o["bbox_object_m"]["min"][2]);
    const Vec3d hi(o["bbox_object_m"]["max"][0], o["bbox_object_m"]["max"][1], o["bbox_object_m"]["max"][2]);
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d pc = R * Vec3d(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(), corner & 4 ? hi.z() : lo.z()) + t;
      const Vec3d uv = K * (pc / pc.z());
      u0 = std::min(u0, uv.x());
      v0 = std::min(v0, uv.y());
      u1 = std::max(u1, uv.x());
      v1 = std::max(v1, uv.y());
    }
    int outside = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (inst[size_t(y) * w + x] == id && (x < u0 - 1 || x > u1 + 1 || y < v0 - 1 || y > v1 + 1)) ++outside;
    if (outside > 0) problem(fmt::format("object {}: {} mask pixels outside the projection of its pose", o["name"].get<std::string>(), outside));
    json& c2 = o["centre_2d_per_view"][size_t(centre)];
    if (!c2.is_null()) {
      const int cx = int(std::lround(c2[0].get<double>())), cy = int(std::lround(c2[1].get<double>()));
      bool near = false;
      for (int dy = -3; dy <= 3 && !near; ++dy)
        for (int dx = -3; dx <= 3 && !near; ++dx) {
          const int x = cx + dx, y = cy + dy;
          near = x >= 0 && y >= 0 && x < w && y < h && inst[size_t(y) * w + x] == id;
        }
      const bool occludedPossible = count < 50;
      if (!near && !occludedPossible) problem(fmt::format("object {}: projected centre ({}, {}) is not on its mask", o["name"].get<std::string>(), cx, cy));
    }
  }
}

}  // namespace

std::vector<ValidationProblem> validateDataset(const std::string& dir) {
  std::vector<ValidationProblem> problems;
  const fs::path root(dir);
  json identity;
  try {
    identity = json::parse(readFile(root / "dataset.json"));
    (void)identity.at("rig").at("width");
  } catch (const std::exception& e) {
    return {{-1, std::string("dataset.json: ") + e.what()}};
  }
  if (identity.value("format", "") != "prolit-dataset" || identity.value("format_version", 0) != 1)
    return {{-1, "dataset.json is not a prolit-dataset version 1"}};
  const int64_t total = identity["frames"];
  std::map<int64_t, std::string> expected;  // frame -> checksums digest from the manifest
  if (fs::exists(root / "manifest.json")) {
    json manifest = json::parse(readFile(root / "manifest.json"));
    if (manifest["dataset_sha256"] != sha256File((root / "dataset.json").string())) problems.push_back({-1, "manifest.json belongs to another dataset.json"});
    for (const json& f : manifest["frames"]) expected[f["frame"].get<int64_t>()] = f["checksums_sha256"];
  } else {
    problems.push_back({-1, "manifest.json is missing (a shard has not finished; run the missing shards or prolit merge)"});
  }
  for (int64_t k = 0; k < total; ++k) {
    const fs::path frameDir = root / "frames" / frameFolderName(k);
    if (!fs::exists(frameDir / kChecksumFile)) {
      problems.push_back({k, "frame is missing or incomplete"});
      continue;
    }
    if (expected.count(k) && sha256File((frameDir / kChecksumFile).string()) != expected[k])
      problems.push_back({k, "checksums.sha256 differs from the manifest"});
    try {
      validateFrame(frameDir, k, identity, problems);
    } catch (const std::exception& e) {  // malformed frame.json (missing keys, wrong types) or unreadable files
      problems.push_back({k, fmt::format("{}: malformed or unreadable: {}", (frameDir / "frame.json").string(), e.what())});
    }
  }
  return problems;
}

}  // namespace prolit
