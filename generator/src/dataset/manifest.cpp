// The dataset manifest from its shard manifests, and prolit merge.
#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/generator/dataset.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/json_read.h>
#include <prolit/version.h>

#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>

namespace prolit {

namespace fs = std::filesystem;
using json = nlohmann::json;

using io::readFile;
using io::writeFileAtomic;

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
  // User meshes (DIR/models): a merged dataset must export like the shards do.
  fs::create_directories(root / "models", ec);
  if (fs::exists(fs::path(inputs.front()) / "models"))
    for (const auto& e : fs::directory_iterator(fs::path(inputs.front()) / "models"))
      if (io::isRegularFileNotLink(e.path())) writeFileAtomic(root / "models" / e.path().filename(), readFile(e.path()));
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

}  // namespace prolit
