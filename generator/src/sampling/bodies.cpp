#include "sampling.h"

#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/mesh_measure.h>
#include <prolit/scenes/shapes.h>

#include <fmt/format.h>

namespace prolit::sampling {

namespace {

MaterialDesc glassMaterial(const Scenario& s, Stream& r, const std::string& name, json& rec) {
  MaterialDesc m;
  m.name = name;
  m.type = MaterialType::Dielectric;
  m.ior = float(r.in(s.glass.ior));
  m.mediumPriority = 2;
  rec["ior"] = m.ior;
  if (r.chance(s.glass.tintProbability)) {
    // A slight tint: one random hue whose most absorbed channel keeps 1 - strength.
    const double strength = r.in(s.glass.tintStrength);
    Rgb hue{float(r.u()), float(r.u()), float(r.u())};  // braced: evaluated left to right
    hue = hue / std::max(1e-6f, hue.maxCoeff());
    m.attenuationColor = (Rgb::Ones() - float(strength) * (Rgb::Ones() - hue)).cwiseMax(0.01f);
    m.attenuationDistance = float(r.in(s.glass.attenuationDistance));
    rec["attenuation_color"] = rgb(m.attenuationColor);
    rec["attenuation_distance_m"] = m.attenuationDistance;
  }
  return m;
}

}  // namespace

void measure(Body& b) {
  Eigen::AlignedBox3f box = pointBounds(b.mesh.positions);
  if (b.attachedMesh) box.extend(pointBounds(b.attachedMesh->positions));
  const Vec3f lo = box.min(), hi = box.max();
  b.centre = (0.5f * (lo + hi)).cast<double>();
  b.boxMin = lo.cast<double>();
  b.boxMax = hi.cast<double>();
  b.radius = 0.0;
  for (const Vec3f& p : b.mesh.positions) b.radius = std::max(b.radius, (p.cast<double>() - b.centre).norm());
  if (b.attachedMesh)
    for (const Vec3f& p : b.attachedMesh->positions) b.radius = std::max(b.radius, (p.cast<double>() - b.centre).norm());
}

ConvexPiece hullPiece(const MeshData& m, double scale) {
  ConvexPiece piece;
  for (const Vec3f& p : m.positions) piece.points.push_back(p.cast<double>() * scale);
  return piece;
}

std::vector<Body> drawGlassObjects(const Scenario& s, uint64_t seed, int64_t index, int draw) {
  std::vector<Body> bodies;
  Stream r(seed, index, kObjects, uint64_t(draw));
  const int count = r.in(s.objectCount);
  for (int i = 0; i < count; ++i) {
    const ObjectClassSpec& cls = s.classes[size_t(r.u() * double(s.classes.size())) % s.classes.size()];
    Body b;
    b.name = fmt::format("{}_{}", cls.name, i);
    b.className = cls.name;
    b.classId = cls.classId;
    b.target = true;
    b.mass = cls.massKg;
    b.record = {{"name", b.name}, {"class", cls.name}, {"class_id", cls.classId}};
    b.material = glassMaterial(s, r, b.name + "/glass", b.record);
    if (cls.meshFile.empty()) {
      b.profile = glassware(cls.name).profile;
      b.mesh = makeGlassware(cls.name);
      if (cls.name == "bottle") {
        b.attachedMesh = makeBottleCap();
        MaterialDesc cap;
        cap.name = b.name + "/cap";
        cap.baseColor = Rgb(0.05f, 0.05f, 0.06f);
        b.attachedMaterial = cap;
        for (const ConvexPiece& p : latheCollisionPieces(b.profile, b.sectors, 5e-4)) b.pieces.push_back(p);
        b.pieces.push_back(hullPiece(*b.attachedMesh));
      }
      // Liquid is decided after the motion (it needs the vessel to stay upright).
      b.record["liquid_draw"] = {{"u", r.u()}, {"fill", r.in(s.liquid.fill)}, {"ior", r.in(s.liquid.ior)},
                                 {"tint", r.in(s.liquid.tintStrength)}, {"distance", r.in(s.liquid.attenuationDistance)},
                                 {"hue", {r.u(), r.u(), r.u()}}};
    } else {
      b.mesh = loadMeshFile(cls.meshFile);
      for (Vec3f& p : b.mesh.positions) p *= float(cls.scale);
      b.pieces = {hullPiece(b.mesh)};
    }
    b.mesh.name = b.name;
    measure(b);
    bodies.push_back(std::move(b));
  }
  return bodies;
}

// Opaque solids of revolution (cylinder, square prism, sphere, cone).
std::vector<Body> drawDistractors(const Scenario& s, uint64_t seed, int64_t index, int draw) {
  std::vector<Body> bodies;
  Stream r(seed, index, kDistractors, uint64_t(draw));
  const int count = r.in(s.distractors.count);
  for (int i = 0; i < count; ++i) {
    Body b;
    const double size = r.in(s.distractors.size);
    const int shape = int(r.u() * 4.0) % 4;
    const float rad0 = float(size * 0.5 * (0.5 + 0.5 * r.u())), h = float(size * (0.4 + 0.6 * r.u()));
    static const char* names[] = {"cylinder", "prism", "sphere", "cone"};
    b.name = fmt::format("distractor_{}_{}", names[shape], i);
    int segments = 32;
    b.sectors = 16;
    if (shape == 0) b.profile = {{0, 0}, {rad0, 0}, {rad0, h}, {0, h}};
    if (shape == 1) {
      b.profile = {{0, 0}, {rad0, 0}, {rad0, h}, {0, h}};
      segments = b.sectors = 4;
    }
    if (shape == 2)
      for (int k = 0; k <= 12; ++k) {
        const float a = float(kPiD) * k / 12.0f;
        b.profile.emplace_back(k == 0 || k == 12 ? 0.0f : float(size * 0.5) * std::sin(a), float(size * 0.5) * (1.0f - std::cos(a)));
      }
    if (shape == 3) b.profile = {{0, 0}, {rad0, 0}, {0, h}};
    b.mesh = makeLathe(b.profile, segments);
    b.mesh.name = b.name;
    b.pieces = {hullPiece(b.mesh)};  // every distractor shape is convex: one hull, exact
    b.material.name = b.name;
    const Rgb colour{float(0.1 + 0.8 * r.u()), float(0.1 + 0.8 * r.u()), float(0.1 + 0.8 * r.u())};
    if (r.chance(s.distractors.metalProbability)) {
      b.material.type = MaterialType::Conductor;
      b.material.roughness = float(0.05 + 0.4 * r.u());
    }
    b.material.baseColor = colour;
    b.mass = 0.1 + 0.3 * r.u();
    b.record = {{"name", b.name}, {"shape", names[shape]}, {"size_m", size}, {"color", rgb(colour)},
                {"material", b.material.type == MaterialType::Conductor ? "conductor" : "diffuse"}};
    measure(b);
    bodies.push_back(std::move(b));
  }
  return bodies;
}

}  // namespace prolit::sampling
