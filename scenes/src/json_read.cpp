#include <prolit/io/files.h>
#include <prolit/scenes/json_read.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

namespace prolit::json_read {
namespace {

namespace fs = std::filesystem;

std::string lineColumn(const std::string& text, size_t byte) {
  size_t line = 1, col = 1;
  for (size_t i = 0; i < std::min(byte, text.size()); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

}  // namespace

json parseFile(const std::string& path) {
  const std::string text = io::readFile(path, uint64_t(256) << 20);  // regular files only: no FIFO or /dev/zero
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    fail(path, "malformed JSON at {}: {}", lineColumn(text, e.byte == 0 ? 0 : e.byte - 1), e.what());
  }
}

int integer(const json& j, const Ctx& c) {
  const double v = number(j, c);
  if (v != std::floor(v) || std::abs(v) > 2147483647.0) fail(c.where(), "expected an integer");
  return int(v);
}

int64_t integerIn(const json& j, const Ctx& c, int64_t lo, int64_t hi) {
  const double v = number(j, c);
  if (v != std::floor(v) || v < double(lo) || v > double(hi)) fail(c.where(), "expected an integer in [{}, {}] (got {})", lo, hi, v);
  return int64_t(v);
}

float real(const json& j, const Ctx& c) {
  const double v = number(j, c);
  if (std::abs(v) > 3.0e38) fail(c.where(), "value {} is out of range", v);
  return float(v);
}

float positiveReal(const json& j, const Ctx& c) {
  const float v = real(j, c);
  if (!(v > 0.0f)) fail(c.where(), "must be > 0 (got {})", v);
  return v;
}

bool boolean(const json& j, const Ctx& c) {
  if (!j.is_boolean()) fail(c.where(), "expected true or false");
  return j.get<bool>();
}

void checkKeys(const json& j, const Ctx& c, std::initializer_list<const char*> allowed) {
  if (!j.is_object()) fail(c.where(), "expected an object");
  std::set<std::string> ok(allowed.begin(), allowed.end());
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!ok.count(it.key())) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      fail(c.where(), "unknown key '{}' (allowed: {})", it.key(), list);
    }
}

double number(const json& j, const Ctx& c) {
  if (!j.is_number()) fail(c.where(), "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(c.where(), "value is not finite");
  return v;
}

Rgb color(const json& j, const Ctx& c) {
  if (j.is_number()) return Rgb::Constant(real(j, c));
  const Vec3d v = vec<3>(j, c);
  if (v.cwiseAbs().maxCoeff() > 3.0e38) fail(c.where(), "colour component out of range");
  return v.cast<float>().array();
}

std::string string(const json& j, const Ctx& c) {
  if (!j.is_string()) fail(c.where(), "expected a string");
  return j.get<std::string>();
}

std::string resolvePath(const std::string& p, const Ctx& c) {
  const fs::path base = fs::path(c.file).parent_path();
  const fs::path full = fs::path(p).is_absolute() ? fs::path(p) : base / p;
  try {
    io::requireRegularFile(full, "input file");
  } catch (const Error& e) {
    // The CC0 maps the bundled HDRI scenario uses come with a Debian package: say which.
    if (full.lexically_normal().string().starts_with("/usr/share/blender/"))
      fail(c.where(), "{} (part of Debian's blender-data package: apt-get install blender-data, or bash tools/setup.sh, which installs it)",
           e.what());
    fail(c.where(), "{}", e.what());
  }
  return full.lexically_normal().string();
}

Mat4d matrixRowMajor(const json& j, const Ctx& c) {
  if (!j.is_array() || j.size() != 4) fail(c.where(), "expected a 4x4 row-major matrix (array of 4 rows)");
  Mat4d m;
  for (int r = 0; r < 4; ++r) m.row(r) = vec<4>(j[r], c.at(r)).transpose();
  return m;
}

// {"translation":[x,y,z], "rotation_axis_angle_deg":[ax,ay,az,deg] | "rotation_quat_xyzw":[...],
//  "scale": s | [sx,sy,sz]} or {"matrix": 4x4 row-major}.
Mat4d transform(const json& j, const Ctx& c) {
  checkKeys(j, c, {"translation", "rotation_axis_angle_deg", "rotation_quat_xyzw", "scale", "matrix"});
  if (j.contains("matrix")) {
    if (j.size() != 1) fail(c.where(), "'matrix' excludes translation/rotation/scale");
    return matrixRowMajor(j["matrix"], c.at("matrix"));
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (j.contains("translation")) t.translate(vec<3>(j["translation"], c.at("translation")));
  if (j.contains("rotation_axis_angle_deg") && j.contains("rotation_quat_xyzw"))
    fail(c.where(), "give one rotation, not both");
  if (j.contains("rotation_axis_angle_deg")) {
    const Vec4d a = vec<4>(j["rotation_axis_angle_deg"], c.at("rotation_axis_angle_deg"));
    if (a.head<3>().norm() < 1e-12) fail(c.at("rotation_axis_angle_deg").where(), "rotation axis is zero");
    t.rotate(Eigen::AngleAxisd(radiansFromDegrees(a[3]), a.head<3>().normalized()));
  }
  if (j.contains("rotation_quat_xyzw")) {
    const Vec4d q = vec<4>(j["rotation_quat_xyzw"], c.at("rotation_quat_xyzw"));
    if (q.norm() < 1e-12) fail(c.at("rotation_quat_xyzw").where(), "quaternion is zero");
    t.rotate(Quatd(q[3], q[0], q[1], q[2]).normalized());
  }
  if (j.contains("scale")) {
    const json& s = j["scale"];
    const Vec3d sc = s.is_number() ? Vec3d::Constant(number(s, c.at("scale"))) : vec<3>(s, c.at("scale"));
    if ((sc.array() == 0.0).any()) fail(c.at("scale").where(), "scale must not be zero");
    t.scale(sc);
  }
  return t.matrix();
}

}  // namespace prolit::json_read
