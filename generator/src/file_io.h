#pragma once
// Whole-file reads and atomic writes shared by the dataset generator and the exporters
// (internal to prolit::generator). Errors throw prolit::Error naming the path.
#include <prolit/core/error.h>

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace prolit::detail {

namespace fs = std::filesystem;

// Writes `text` to `path` through a temporary sibling and a rename: readers see the old file or the
// new one, never a partial one.
inline void writeFileAtomic(const fs::path& path, const std::string& text) {
  std::random_device rd;
  const fs::path tmp = path.parent_path() / fmt::format(".{}.partial-{:08x}", path.filename().string(), rd());
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) fail(tmp.string(), "cannot create file (folder missing or not writable?)");
    f << text;
    f.close();  // the last buffer is written here: check after it
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      fail(path.string(), "write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail(path.string(), "cannot rename into place: {}", ec.message());
  }
}

inline std::string readFile(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path.string(), "cannot read file");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace prolit::detail
