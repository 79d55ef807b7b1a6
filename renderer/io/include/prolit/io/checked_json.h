#pragma once
// Checked reads of JSON values, for every typed reader of a prolit file (frames, captures, models,
// checkpoints, reports): every number finite, integers whole and in range, and every error naming
// the file and the JSON key. Thread safety: stateless.
#include <prolit/core/error.h>
#include <prolit/core/math.h>
#include <prolit/io/files.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <string>

namespace prolit::io {

using json = nlohmann::json;

/// The JSON document in `path` (a regular file of at most `maxBytes`); a parse error names the file.
inline json readJsonFile(const fs::path& path, uint64_t maxBytes = 64 << 20) {
  const std::string bytes = readFile(path, maxBytes);
  try {
    return json::parse(bytes);
  } catch (const json::exception& e) {
    fail(path.string(), "is not valid JSON ({})", e.what());
  }
}

struct Reader {
  std::string file;
  std::string where(const std::string& key) const { return fmt::format("{} at {}", file, key); }

  const json& at(const json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object() || !j.contains(key)) fail(where(path), "missing '{}'", key);
    return j[key];
  }
  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(where(path), "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(where(path), "not a finite number");
    return v;
  }
  int64_t integer(const json& j, const std::string& path, int64_t lo, int64_t hi) const {
    const double v = number(j, path);
    if (v != std::floor(v) || v < double(lo) || v > double(hi)) fail(where(path), "expected an integer in [{}, {}]", lo, hi);
    return int64_t(v);
  }
  bool boolean(const json& j, const std::string& path) const {
    if (!j.is_boolean()) fail(where(path), "expected true or false");
    return j.get<bool>();
  }
  std::string string(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(where(path), "expected a string");
    return j.get<std::string>();
  }
  template <int R, int C>
  Eigen::Matrix<double, R, C> matrix(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != R) fail(where(path), "expected {} rows", R);
    Eigen::Matrix<double, R, C> m;
    for (int r = 0; r < R; ++r) {
      if (!j[r].is_array() || j[r].size() != C) fail(where(path), "expected {} columns in row {}", C, r);
      for (int c = 0; c < C; ++c) m(r, c) = number(j[r][c], fmt::format("{}/{}/{}", path, r, c));
    }
    return m;
  }
  Vec3d vec3(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != 3) fail(where(path), "expected [x, y, z]");
    return {number(j[0], path + "/0"), number(j[1], path + "/1"), number(j[2], path + "/2")};
  }
};

}  // namespace prolit::io
