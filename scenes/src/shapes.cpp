#include <prolit/core/error.h>
#include <prolit/scenes/shapes.h>

#include <algorithm>
#include <cmath>

namespace prolit {
namespace {

struct ProfileVertex {
  Vec2f p;       // (radius, height)
  Vec2f normal;  // outward in the (r, y) plane, for the adjacent segment(s)
};

// Splits profile vertices at creases: each output entry is one ring of vertices; a crease vertex
// appears twice, once with the normal of the segment before it and once with the one after.
std::vector<std::vector<ProfileVertex>> profileStrips(const std::vector<Vec2f>& prof, float creaseDeg, float orientation) {
  const size_t n = prof.size();
  auto segNormal = [&](size_t i) -> Vec2f {  // normal of segment i -> i+1 (an Eigen value, not an expression)
    const Vec2f d = (prof[i + 1] - prof[i]).normalized();
    return Vec2f(d.y(), -d.x()) * orientation;
  };
  std::vector<std::vector<ProfileVertex>> strips(1);
  const float cosCrease = std::cos(degToRad(creaseDeg));
  for (size_t i = 0; i < n; ++i) {
    const bool hasPrev = i > 0, hasNext = i + 1 < n;
    if (hasPrev && hasNext) {
      const Vec2f a = segNormal(i - 1), b = segNormal(i);
      if (a.dot(b) < cosCrease) {
        strips.back().push_back({prof[i], a});
        strips.emplace_back();
        strips.back().push_back({prof[i], b});
      } else {
        strips.back().push_back({prof[i], (a + b).normalized()});
      }
    } else {
      strips.back().push_back({prof[i], hasNext ? segNormal(i) : segNormal(i - 1)});
    }
  }
  return strips;
}

}  // namespace

MeshData makeLathe(const std::vector<Vec2f>& profile, int segments, float creaseDeg) {
  if (profile.size() < 2) fail("lathe", "profile needs at least 2 points (got {})", profile.size());
  if (segments < 3) fail("lathe", "needs at least 3 segments (got {})", segments);
  for (const Vec2f& p : profile)
    if (!(p.x() >= 0.0f) || !p.allFinite()) fail("lathe", "profile radius must be finite and >= 0 (got {}, {})", p.x(), p.y());

  // The profile orientation decides which side is outside. Sum of the shoelace area of the
  // profile closed along the axis: positive when the polyline runs counter-clockwise in (r, y).
  double area2 = 0.0;
  for (size_t i = 0; i + 1 < profile.size(); ++i)
    area2 += double(profile[i].x()) * profile[i + 1].y() - double(profile[i + 1].x()) * profile[i].y();
  // For a counter-clockwise (r, y) loop the outward normal of a segment is its direction rotated
  // clockwise: (dy, -dx).
  const float orientation = area2 >= 0.0 ? 1.0f : -1.0f;

  MeshData mesh;
  mesh.name = "lathe";
  mesh.source = "lathe";
  const auto strips = profileStrips(profile, creaseDeg, orientation);
  for (const auto& strip : strips) {
    // Ring indices: axis points get one vertex, others `segments` vertices.
    std::vector<uint32_t> ringStart;
    for (const ProfileVertex& v : strip) {
      ringStart.push_back(static_cast<uint32_t>(mesh.positions.size()));
      const int count = v.p.x() == 0.0f ? 1 : segments;
      for (int s = 0; s < count; ++s) {
        const float phi = 2.0f * kPi * s / segments;
        const float c = std::cos(phi), sn = std::sin(phi);
        mesh.positions.emplace_back(v.p.x() * sn, v.p.y(), v.p.x() * c);
        Vec3f nrm(v.normal.x() * sn, v.normal.y(), v.normal.x() * c);
        mesh.normals.push_back(nrm.normalized());
        mesh.uvs.emplace_back(float(s) / segments, v.p.y());
      }
    }
    for (size_t i = 0; i + 1 < strip.size(); ++i) {
      const bool axisA = strip[i].p.x() == 0.0f, axisB = strip[i + 1].p.x() == 0.0f;
      if (axisA && axisB) continue;
      for (int s = 0; s < segments; ++s) {
        const int s1 = (s + 1) % segments;
        const uint32_t a0 = ringStart[i] + (axisA ? 0 : s), a1 = ringStart[i] + (axisA ? 0 : s1);
        const uint32_t b0 = ringStart[i + 1] + (axisB ? 0 : s), b1 = ringStart[i + 1] + (axisB ? 0 : s1);
        if (!axisA) mesh.indices.insert(mesh.indices.end(), {a0, a1, b1});
        if (!axisB) mesh.indices.insert(mesh.indices.end(), {a0, b1, b0});
      }
    }
  }
  if (signedVolume(mesh) < 0.0)
    for (size_t t = 0; t < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
  return mesh;
}

MeshData makeBox(const Vec3f& size) {
  MeshData mesh;
  mesh.name = mesh.source = "box";
  const Vec3f h = 0.5f * size;
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.0f, 1.0f}) {
      Vec3f n = Vec3f::Zero();
      n[axis] = sign;
      const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
      const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
      for (int k = 0; k < 4; ++k) {
        const float u = (k == 1 || k == 2) ? 1.0f : -1.0f, v = (k >= 2) ? 1.0f : -1.0f;
        Vec3f p;
        p[axis] = sign * h[axis];
        p[ua] = u * h[ua];
        p[va] = v * h[va];
        mesh.positions.push_back(p);
        mesh.normals.push_back(n);
        mesh.uvs.emplace_back(0.5f * (u + 1.0f), 0.5f * (v + 1.0f));
      }
      // (ua x va) = +axis, so (0,1,2) is CCW seen from +axis; flip for the negative face.
      if (sign > 0)
        mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      else
        mesh.indices.insert(mesh.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
    }
  return mesh;
}

MeshData makeSphere(float radius, int rings) {
  if (!(radius > 0.0f) || rings < 2) fail("sphere", "needs radius > 0 and rings >= 2");
  std::vector<Vec2f> profile;
  for (int i = 0; i <= rings; ++i) {
    const float theta = kPi * i / rings;  // from the bottom pole to the top pole
    profile.emplace_back(i == 0 || i == rings ? 0.0f : radius * std::sin(theta), -radius * std::cos(theta));
  }
  MeshData mesh = makeLathe(profile, 2 * rings, 90.0f);
  for (size_t i = 0; i < mesh.positions.size(); ++i) mesh.normals[i] = mesh.positions[i].normalized();
  mesh.name = mesh.source = "sphere";
  return mesh;
}

MeshData makeQuad(const Vec2f& size, float uvRepeat) {
  MeshData mesh;
  mesh.name = mesh.source = "quad";
  const float hx = 0.5f * size.x(), hz = 0.5f * size.y();
  mesh.positions = {Vec3f(-hx, 0, -hz), Vec3f(hx, 0, -hz), Vec3f(hx, 0, hz), Vec3f(-hx, 0, hz)};
  mesh.normals.assign(4, Vec3f(0, 1, 0));
  mesh.uvs = {Vec2f(0, 0), Vec2f(uvRepeat, 0), Vec2f(uvRepeat, uvRepeat), Vec2f(0, uvRepeat)};
  mesh.indices = {0, 2, 1, 0, 3, 2};  // CCW seen from +y
  return mesh;
}

double signedVolume(const MeshData& mesh) {
  double v = 0.0;
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Vec3d a = mesh.positions[mesh.indices[t]].cast<double>();
    const Vec3d b = mesh.positions[mesh.indices[t + 1]].cast<double>();
    const Vec3d c = mesh.positions[mesh.indices[t + 2]].cast<double>();
    v += a.dot(b.cross(c));
  }
  return v / 6.0;
}

}  // namespace prolit
