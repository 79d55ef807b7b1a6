#pragma once
// Strict JSON reading shared by the scene reader and the scenario reader: every semantic error
// names the file and the JSON pointer of the offending value (e.g. "prolit.json at
// /lights/intensity: min 5 > max 2"), syntax errors name the line and column, and unknown keys
// are errors listing the allowed ones, so a typo never silently falls back to a default.
#include <prolit/core/error.h>
#include <prolit/core/math.h>

#include <nlohmann/json.hpp>

#include <initializer_list>
#include <cstdint>
#include <string>

namespace prolit::json_read {

using json = nlohmann::json;

/// The file and the JSON pointer of the value being read.
struct Ctx {
  std::string file;
  std::string ptr;
  Ctx at(const std::string& key) const { return {file, ptr + "/" + key}; }
  Ctx at(size_t i) const { return {file, ptr + "/" + std::to_string(i)}; }
  std::string where() const { return file + " at " + (ptr.empty() ? "/" : ptr); }
};

/// Reads and parses a JSON file; throws prolit::Error naming the file (and line/column).
json parseFile(const std::string& path);

/// Fails unless `j` is an object whose keys are all in `allowed`.
void checkKeys(const json& j, const Ctx& c, std::initializer_list<const char*> allowed);
double number(const json& j, const Ctx& c);  ///< finite number
int integer(const json& j, const Ctx& c);    ///< integral number
/// Integral number in [lo, hi] (no silent truncation of 32.5 or wrap of -1).
int64_t integerIn(const json& j, const Ctx& c, int64_t lo, int64_t hi);
/// Finite number that fits a float (1e308 is refused, not turned into infinity).
float real(const json& j, const Ctx& c);
/// real() > 0.
float positiveReal(const json& j, const Ctx& c);
bool boolean(const json& j, const Ctx& c);
std::string string(const json& j, const Ctx& c);

template <int N>
Eigen::Matrix<double, N, 1> vec(const json& j, const Ctx& c) {
  if (!j.is_array() || j.size() != N) fail(c.where(), "expected an array of {} numbers", N);
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = number(j[i], c.at(i));
  return v;
}

/// A grey level (one number) or linear RGB (three numbers).
Rgb color(const json& j, const Ctx& c);
/// Resolves a path relative to the folder of c.file; fails if the file does not exist.
std::string resolvePath(const std::string& p, const Ctx& c);
/// 4x4 row-major matrix (array of 4 rows).
Mat4d matrixRowMajor(const json& j, const Ctx& c);
/// {"translation", "rotation_axis_angle_deg" | "rotation_quat_xyzw", "scale"} or {"matrix"}.
Mat4d transform(const json& j, const Ctx& c);

}  // namespace prolit::json_read
