#include <prolit/core/error.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/shapes.h>

#include <cmath>
#include <optional>

namespace prolit {
namespace {

// Appends points of a smooth curve r(y) for y from y0 to y1 (exclusive of y0).
void appendCurve(std::vector<Vec2f>& p, float y0, float y1, int steps, auto radius) {
  for (int i = 1; i <= steps; ++i) {
    const float y = y0 + (y1 - y0) * float(i) / float(steps);
    p.emplace_back(radius((y - y0) / (y1 - y0)), y);
  }
}

// Quarter-round corner from a to b around centre c (radius |a - c|), `steps` segments, excluding a.
void appendArc(std::vector<Vec2f>& p, const Vec2f& c, float r, float a0, float a1, int steps) {
  for (int i = 1; i <= steps; ++i) {
    const float a = a0 + (a1 - a0) * float(i) / float(steps);
    p.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
  }
}

float smoothstep(float t) { return t * t * (3.0f - 2.0f * t); }

GlasswareInfo wineCup() {
  // Solid foot (7 cm, 2 mm rim) and stem (8 mm); bowl 8.55 cm wide at 80% of its height.
  const float bowlBottom = 0.075f, height = 0.1785f, rim = height - 0.001f, maxR = 0.04275f;
  std::vector<Vec2f> o{{0.0f, 0.0f}, {0.035f, 0.0f}, {0.035f, 0.002f}, {0.012f, 0.005f}, {0.004f, 0.010f}, {0.004f, bowlBottom}};
  const float norm = std::sin(0.8f * kPi * 0.62f);
  appendCurve(o, bowlBottom, rim, 32, [&](float t) { return std::min(maxR, 0.004f + (maxR - 0.004f) * std::sin(t * kPi * 0.62f) / norm); });
  // The cavity starts where the bowl is 2.4 cm wide.
  size_t start = 6;
  while (o[start].x() < 0.012f) ++start;
  return {"wine_cup", 2 * maxR, height, 0.002f, vesselProfile(o, start, 0.002f)};
}

GlasswareInfo tallCup() {
  // Tumbler: 8.0 cm at the base, 9.8 cm at the rim, 1 cm thick floor, 2.5 mm wall.
  const float height = 0.12f, h = height - 0.00125f, rb = 0.040f, rt = 0.049f;
  std::vector<Vec2f> o{{0.0f, 0.0f}, {rb - 0.004f, 0.0f}};
  appendArc(o, Vec2f(rb - 0.004f, 0.004f), 0.004f, -kPi / 2, 0.0f, 6);
  o.emplace_back(rb + (rt - rb) * 0.01f / h, 0.010f);
  const size_t start = o.size() - 1;
  appendCurve(o, 0.010f, h, 16, [&](float t) { return rb + (rt - rb) * (0.010f + t * (h - 0.010f)) / h; });
  return {"tall_cup", 2 * rt, height, 0.0025f, vesselProfile(o, start, 0.0025f)};
}

GlasswareInfo glassJar() {
  // Jar: 10.49 cm body, rounded base, shoulder to a 8.4 cm neck with a lip, 6 mm floor, 3 mm wall.
  const float R = 0.05245f, height = 0.1069f, h = height - 0.0015f;
  std::vector<Vec2f> o{{0.0f, 0.0f}, {R - 0.012f, 0.0f}};
  appendArc(o, Vec2f(R - 0.012f, 0.012f), 0.012f, -kPi / 2, 0.0f, 8);  // base corner, ends at (R, 0.012)
  const size_t start = 2;  // the cavity follows the rounded base
  appendCurve(o, 0.012f, 0.085f, 8, [&](float) { return R; });
  appendCurve(o, 0.085f, 0.097f, 8, [&](float t) { return R - (R - 0.042f) * smoothstep(t); });  // shoulder
  appendCurve(o, 0.097f, 0.0985f, 1, [&](float) { return 0.042f; });
  o.emplace_back(0.044f, 0.0995f);  // screw lip
  o.emplace_back(0.044f, 0.1015f);
  o.emplace_back(0.042f, 0.1025f);
  o.emplace_back(0.042f, h);
  return {"glass_jar", 2 * R, height, 0.003f, vesselProfile(o, start, 0.003f)};
}

GlasswareInfo champagneFlute() {
  // Flute: 7 cm foot, 7 mm solid stem up to 10 cm, a tall bowl 7 cm wide at its widest.
  const float stemTop = 0.10f, height = 0.23f, rim = height - 0.00075f, maxR = 0.035f;
  std::vector<Vec2f> o{{0.0f, 0.0f}, {0.035f, 0.0f}, {0.035f, 0.0018f}, {0.010f, 0.005f}, {0.0035f, 0.012f}, {0.0035f, stemTop}};
  appendCurve(o, stemTop, rim, 40, [&](float t) {
    const float belly = std::sin(std::min(1.0f, t / 0.55f) * kPi / 2);  // widens over the lower 55%
    return 0.0035f + (maxR - 0.0035f) * belly - 0.004f * std::max(0.0f, t - 0.55f) / 0.45f;
  });
  size_t start = 6;
  while (o[start].x() < 0.010f) ++start;
  return {"champagne_flute", 2 * maxR, height, 0.0015f, vesselProfile(o, start, 0.0015f)};
}

GlasswareInfo bottle() {
  // Coffee-shop bottle: 6.6 cm body to 9.5 cm, shoulder to a 3.2 cm neck, thread ring, rim at
  // 14.5 cm; 5 mm floor, 2.5 mm wall.
  const float R = 0.033f, height = 0.145f, h = height - 0.00125f, neck = 0.016f;
  std::vector<Vec2f> o{{0.0f, 0.0f}, {R - 0.006f, 0.0f}};
  appendArc(o, Vec2f(R - 0.006f, 0.006f), 0.006f, -kPi / 2, 0.0f, 6);
  const size_t start = 2;
  appendCurve(o, 0.006f, 0.095f, 8, [&](float) { return R; });
  appendCurve(o, 0.095f, 0.125f, 12, [&](float t) { return R - (R - neck) * smoothstep(t); });
  appendCurve(o, 0.125f, 0.131f, 2, [&](float) { return neck; });
  o.emplace_back(neck + 0.0015f, 0.132f);  // ring under the cap
  o.emplace_back(neck + 0.0015f, 0.134f);
  o.emplace_back(neck, 0.135f);
  o.emplace_back(neck, h);
  return {"bottle", 2 * R, height, 0.0025f, vesselProfile(o, start, 0.0025f)};
}

// Crossing of segments ab and cd strictly inside both (2D), if any.
std::optional<Vec2f> crossing(const Vec2f& a, const Vec2f& b, const Vec2f& c, const Vec2f& d) {
  const Vec2f r = b - a, q = d - c;
  const float den = r.x() * q.y() - r.y() * q.x();
  if (std::abs(den) < 1e-12f) return std::nullopt;
  const Vec2f ac = c - a;
  const float t = (ac.x() * q.y() - ac.y() * q.x()) / den, u = (ac.x() * r.y() - ac.y() * r.x()) / den;
  if (t <= 1e-6f || t >= 1 - 1e-6f || u <= 1e-6f || u >= 1 - 1e-6f) return std::nullopt;
  return a + t * r;
}

// Removes self-intersection loops of an open polyline: where segment i crosses a later segment j,
// the points between them are replaced by the crossing point (the outermost loop first).
void removeLoops(std::vector<Vec2f>& pts) {
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i + 1 < pts.size() && !changed; ++i)
      for (size_t j = pts.size() - 1; j > i + 2 && !changed; --j) {
        const auto x = crossing(pts[i], pts[i + 1], pts[j - 1], pts[j]);
        if (!x) continue;
        pts.erase(pts.begin() + std::ptrdiff_t(i) + 1, pts.begin() + std::ptrdiff_t(j));
        pts.insert(pts.begin() + std::ptrdiff_t(i) + 1, *x);
        changed = true;
      }
  }
}

}  // namespace

std::vector<Vec2f> vesselProfile(const std::vector<Vec2f>& outer, size_t cavityStart, float wall) {
  if (outer.size() < 3 || cavityStart == 0 || cavityStart >= outer.size() - 1) fail("vessel", "cavity must start inside the outer profile");
  if (outer.front().x() != 0.0f) fail("vessel", "the outer profile must start on the axis");
  // Inward normal of a segment: the outer curve runs with the material on its left.
  auto leftNormal = [](const Vec2f& a, const Vec2f& b) -> Vec2f {
    const Vec2f d = (b - a).normalized();
    return Vec2f(-d.y(), d.x());
  };
  std::vector<Vec2f> inner(outer.size());
  for (size_t i = cavityStart; i < outer.size(); ++i) {
    const Vec2f nPrev = leftNormal(outer[i - 1], outer[i]);
    const Vec2f nNext = i + 1 < outer.size() ? leftNormal(outer[i], outer[i + 1]) : nPrev;
    Vec2f n = (nPrev + nNext).normalized();
    const float c = std::max(0.5f, n.dot(nPrev));  // miter keeps the wall thickness at corners
    inner[i] = outer[i] + (wall / c) * n;
  }
  // Offsetting inwards by more than a feature's size (the 2 mm thread lip of the jar, the ring of
  // the bottle's neck under a 2.5-3 mm wall) folds the inner curve into a small bow-tie loop: a
  // self-intersecting shell with no consistent inside. Cut every loop at its crossing point.
  std::vector<Vec2f> cavity(inner.begin() + std::ptrdiff_t(cavityStart), inner.end());
  removeLoops(cavity);
  std::vector<Vec2f> p(outer.begin(), outer.end());
  // Half-round rim from the outer top to the inner top.
  const Vec2f top = outer.back(), innerTop = cavity.back();
  const Vec2f centre = 0.5f * (top + innerTop);
  const float r = 0.5f * (top - innerTop).norm();
  const float a0 = std::atan2(top.y() - centre.y(), top.x() - centre.x());
  appendArc(p, centre, r, a0, a0 + kPi, 8);
  p.back() = innerTop;
  for (size_t i = cavity.size() - 1; i-- > 0;) p.push_back(cavity[i]);
  p.emplace_back(0.0f, cavity.front().y());
  return p;
}

double profileVolume(const std::vector<Vec2f>& prof) {
  // V = pi * |sum over segments of integral r^2 dy| for the closed loop (closing along the axis adds 0).
  double v = 0.0;
  for (size_t i = 0; i + 1 < prof.size(); ++i) {
    const double r0 = prof[i].x(), r1 = prof[i + 1].x(), dy = double(prof[i + 1].y()) - prof[i].y();
    v += dy * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0;
  }
  return std::abs(std::numbers::pi * v);
}

double profileDiameter(const std::vector<Vec2f>& prof) {
  // Two points of the surface at azimuths phi1, phi2: the distance is largest for opposite
  // azimuths, giving sqrt((r1 + r2)^2 + (y1 - y2)^2).
  double best = 0.0;
  for (const Vec2f& a : prof)
    for (const Vec2f& b : prof) best = std::max(best, std::hypot(double(a.x()) + b.x(), double(a.y()) - b.y()));
  return best;
}

double profileDiameter(const std::vector<std::vector<Vec2f>>& profiles) {
  std::vector<Vec2f> all;
  for (const auto& p : profiles) all.insert(all.end(), p.begin(), p.end());
  return profileDiameter(all);
}

nlohmann::json glasswareModelsInfo() {
  nlohmann::json info = nlohmann::json::object();
  int classId = 1;
  for (const GlasswareInfo& g : glasswareCatalogue()) {
    const std::vector<std::vector<Vec2f>> parts = labelledProfiles(g.name);
    float rMax = 0.0f, yMin = 1e9f, yMax = -1e9f;
    for (const auto& prof : parts)
      for (const Vec2f& p : prof) {
        rMax = std::max(rMax, p.x());
        yMin = std::min(yMin, p.y());
        yMax = std::max(yMax, p.y());
      }
    info[g.name] = {{"class_id", classId++},
                    {"diameter_m", profileDiameter(parts)},
                    {"min_m", {-rMax, yMin, -rMax}},
                    {"size_m", {2 * rMax, yMax - yMin, 2 * rMax}},
                    {"parts", parts.size() > 1 ? nlohmann::json{"glass", "cap"} : nlohmann::json{"glass"}},
                    {"volume_m3", profileVolume(g.profile)},
                    {"wall_m", g.wall},
                    {"symmetries_continuous", {{{"axis", {0, 1, 0}}, {"offset_m", {0, 0, 0}}}}}};
  }
  return info;
}

const std::vector<GlasswareInfo>& glasswareCatalogue() {
  static const std::vector<GlasswareInfo> catalogue{wineCup(), tallCup(), glassJar(), champagneFlute(), bottle()};
  return catalogue;
}

const GlasswareInfo& glassware(const std::string& name) {
  std::string names;
  for (const GlasswareInfo& g : glasswareCatalogue()) {
    if (g.name == name) return g;
    names += (names.empty() ? "" : ", ") + g.name;
  }
  fail("glassware", "unknown object '{}' (known: {})", name, names);
}

MeshData makeGlassware(const std::string& name, int segments) {
  MeshData mesh = makeLathe(glassware(name).profile, segments, 50.0f);
  mesh.name = mesh.source = name;
  return mesh;
}

namespace {
// Screw cap 3.6 cm wide, from 13.3 cm to 15.8 cm, closed solid (it sits over the bottle's neck,
// leaving the glass rim inside it).
const std::vector<Vec2f>& bottleCapProfile() {
  static const std::vector<Vec2f> p{{0.0f, 0.1330f}, {0.0180f, 0.1330f}, {0.0180f, 0.1565f}, {0.0165f, 0.1580f}, {0.0f, 0.1580f}};
  return p;
}
}  // namespace

std::vector<std::vector<Vec2f>> labelledProfiles(const std::string& name) {
  std::vector<std::vector<Vec2f>> parts{glassware(name).profile};
  if (name == "bottle") parts.push_back(bottleCapProfile());
  return parts;
}

std::vector<std::vector<Vec2f>> silhouetteProfiles(const std::string& name) {
  std::vector<std::vector<Vec2f>> out;
  for (const std::vector<Vec2f>& p : labelledProfiles(name)) {
    size_t top = 0;
    for (size_t i = 0; i < p.size(); ++i)
      if (p[i].y() > p[top].y()) top = i;  // the first highest point: the rim's crown
    std::vector<Vec2f> envelope(p.begin(), p.begin() + ptrdiff_t(top) + 1);
    if (envelope.back().x() > 0.0f) envelope.push_back({0.0f, envelope.back().y()});
    out.push_back(std::move(envelope));
  }
  return out;
}

MeshData makeBottleCap(int segments) {
  MeshData mesh = makeLathe(bottleCapProfile(), segments, 40.0f);
  mesh.name = mesh.source = "bottle_cap";
  return mesh;
}

MeshData makeSilhouetteSolid(const std::string& name, int segments) {
  MeshData solid;
  for (const std::vector<Vec2f>& profile : silhouetteProfiles(name)) {
    const MeshData part = makeLathe(profile, segments);
    const uint32_t base = uint32_t(solid.positions.size());
    solid.positions.insert(solid.positions.end(), part.positions.begin(), part.positions.end());
    for (uint32_t i : part.indices) solid.indices.push_back(base + i);
  }
  return solid;
}

MeshData makeLabelledGlassware(const std::string& name, int segments) {
  MeshData m = makeGlassware(name, segments);
  if (name != "bottle") return m;
  const MeshData cap = makeBottleCap(segments);
  const uint32_t base = uint32_t(m.positions.size());
  m.positions.insert(m.positions.end(), cap.positions.begin(), cap.positions.end());
  if (!m.normals.empty() && cap.normals.size() == cap.positions.size()) m.normals.insert(m.normals.end(), cap.normals.begin(), cap.normals.end());
  if (!m.uvs.empty() && cap.uvs.size() == cap.positions.size()) m.uvs.insert(m.uvs.end(), cap.uvs.begin(), cap.uvs.end());
  if (m.normals.size() != m.positions.size()) m.normals.clear();
  if (m.uvs.size() != m.positions.size()) m.uvs.clear();
  for (uint32_t i : cap.indices) m.indices.push_back(base + i);
  return m;
}

}  // namespace prolit
