// Where the CLI finds its bundled data (scenes, scenarios, textures, the LIT-S model).
#include "commands.h"

#include <prolit/core/error.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace prolit::cli {

namespace fs = std::filesystem;

std::string dataPath(const std::string& relative) {
  std::vector<fs::path> tried;
  if (const char* env = std::getenv("PROLIT_DATA_DIR"); env && *env) {
    const fs::path p = fs::path(env) / relative;
    if (!fs::exists(p)) fail(p.string(), "not found (PROLIT_DATA_DIR is set to '{}')", env);
    return p.string();
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) tried.push_back(exe.parent_path().parent_path() / "share" / "prolit" / relative);  // installed: PREFIX/bin/prolit
  tried.push_back(fs::path(PROLIT_BUILD_TREE_DATA_DIR) / relative);  // a build tree: the source tree it was built from
  for (const fs::path& p : tried)
    if (fs::exists(p, ec)) return p.string();
  std::string list;
  for (const fs::path& p : tried) list += (list.empty() ? "" : ", ") + p.string();
  fail(relative, "bundled data not found (looked at {}); set PROLIT_DATA_DIR to the folder holding scenes/ and assets/", list);
}

std::string demoScenePath() { return dataPath("scenes/demo/wine_cup.json"); }
std::string defaultScenarioPath() { return dataPath("scenes/scenarios/prolit.json"); }
std::string bundledModelPath() { return dataPath("assets/models/lit-s"); }

void refuseBundledData(const fs::path& path, const char* option) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  for (const char* folder : {"assets", "scenes"}) {
    fs::path data;
    try {
      data = fs::weakly_canonical(fs::absolute(dataPath(folder)), ec);
    } catch (const Error&) {
      continue;  // no bundled data found: nothing to protect
    }
    auto [a, b] = std::mismatch(data.begin(), data.end(), p.begin(), p.end());
    if (a == data.end())
      fail(path.string(), "{}: lies in prolit's bundled data ({}): refusing to write there; copy it elsewhere first", option, data.string());
  }
}

}  // namespace prolit::cli
