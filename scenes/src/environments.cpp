#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/scenes/environments.h>
#include <prolit/scenes/procedural_texture.h>
#include <prolit/scenes/shapes.h>

#include <cmath>
#include <numbers>

namespace prolit {
namespace {


// Appends environment pieces to a scene; all random choices come from the style seed.
class Builder {
 public:
  Builder(SceneDesc& scene, const std::string& env, const EnvironmentStyle& style)
      : scene_(scene), env_(env), style_(style), rng_(hashCombine(style.seed, 0x656e76ULL)) {}

  float uniform(float lo, float hi) { return lo + (hi - lo) * rng_.uniform(); }

  // Random draws are made one per statement or inside braced lists (left to right): argument
  // evaluation order is unspecified in C++ and must not change the environment.
  // Colour jitter: each channel scaled by a factor in [1 - colorJitter, 1 + colorJitter].
  // A reflectance stays in [0, 1] (energy conservation); a radiance is only kept non-negative,
  // so a light meant to shine at 4 still does after the jitter.
  Rgb jitterRadiance(const Rgb& c) {
    Rgb out;
    for (int i = 0; i < 3; ++i) out[i] = c[i] * uniform(1.0f - style_.colorJitter, 1.0f + style_.colorJitter);
    return out.cwiseMax(0.0f);
  }
  Rgb jitter(const Rgb& reflectance) { return jitterRadiance(reflectance).cwiseMin(1.0f); }

  int texture(TextureKind kind, const Rgb& tint, int size = 256) {
    scene_.textures.push_back(makeProceduralTexture(kind, jitter(tint), hashCombine(style_.seed, scene_.textures.size()), size));
    scene_.textures.back().source = "procedural (" + env_ + ")";
    return int(scene_.textures.size()) - 1;
  }

  int textured(const std::string& name, int tex) { return diffuse(name, Rgb(1, 1, 1), tex); }

  int diffuse(const std::string& name, const Rgb& color, int tex = -1) {
    MaterialDesc m;
    m.name = env_ + "/" + name;
    m.type = MaterialType::Diffuse;
    m.baseColor = tex >= 0 ? Rgb(1, 1, 1) : jitter(color);
    m.baseColorTexture = tex;
    scene_.materials.push_back(m);
    return int(scene_.materials.size()) - 1;
  }

  int conductor(const std::string& name, const Rgb& color, float roughness) {
    MaterialDesc m;
    m.name = env_ + "/" + name;
    m.type = MaterialType::Conductor;
    m.baseColor = color;
    m.roughness = roughness;
    scene_.materials.push_back(m);
    return int(scene_.materials.size()) - 1;
  }

  void add(const std::string& name, MeshData mesh, int material, const Mat4f& worldFromObject) {
    mesh.name = env_ + "/" + name;
    mesh.source = "built-in environment " + env_;
    ObjectDesc o;
    o.name = mesh.name;
    o.mesh = int(scene_.meshes.size());
    o.material = material;
    o.worldFromObject = worldFromObject;
    scene_.meshes.push_back(std::move(mesh));
    scene_.objects.push_back(o);
  }

  /// Axis-aligned box from its min and max corners.
  void box(const std::string& name, const Vec3f& lo, const Vec3f& hi, int material) {
    add(name, makeBox(hi - lo), material, translation(0.5f * (lo + hi)));
  }

  void sky(const Rgb& zenith, const Rgb& horizon, const Rgb& ground, float cloudCover) {
    scene_.textures.push_back(makeSkyTexture(zenith, horizon, ground, cloudCover, hashCombine(style_.seed, 0x736b79ULL)));
    scene_.textures.back().source = "procedural sky (" + env_ + ")";
    scene_.environment.texture = int(scene_.textures.size()) - 1;
    scene_.environment.color = Rgb::Zero();
    scene_.environment.intensity = 1.0f;
  }

  static Mat4f translation(const Vec3f& t) {
    Mat4f m = Mat4f::Identity();
    m.block<3, 1>(0, 3) = t;
    return m;
  }
  static Mat4f trs(const Vec3f& t, float yawRad, const Vec3f& scale = Vec3f::Ones()) {
    Eigen::Affine3f a = Eigen::Affine3f::Identity();
    a.translate(t).rotate(Eigen::AngleAxisf(yawRad, Vec3f::UnitY())).scale(scale);
    return a.matrix();
  }

 private:
  SceneDesc& scene_;
  std::string env_;
  EnvironmentStyle style_;
  Pcg32 rng_;
};

// A room 6 x 6 x 2.8 m with two windows, a table (the support), a cabinet with books, a sofa,
// a rug, a floor lamp and a picture; daylight enters through the windows.
EnvironmentInfo buildRoom(SceneDesc& scene, const EnvironmentStyle& style) {
  Builder b(scene, "room", style);
  const int floorTex = b.texture(TextureKind::Wood, Rgb(0.45f, 0.30f, 0.18f));
  const int wallTex = b.texture(TextureKind::Plaster, Rgb(0.78f, 0.74f, 0.68f));
  const int tableTex = b.texture(TextureKind::Wood, Rgb(0.55f, 0.38f, 0.22f));
  const int fabricTex = b.texture(TextureKind::Fabric, Rgb(0.25f, 0.32f, 0.45f));
  const int rugTex = b.texture(TextureKind::Fabric, Rgb(0.55f, 0.2f, 0.15f));
  const int floorMat = b.textured("floor", floorTex), wallMat = b.textured("wall", wallTex);
  const int tableMat = b.textured("table", tableTex), fabricMat = b.textured("sofa", fabricTex);
  const int rugMat = b.textured("rug", rugTex), frameMat = b.diffuse("frame", Rgb(0.9f, 0.9f, 0.88f));
  const int metalMat = b.conductor("lamp_metal", Rgb(0.75f, 0.75f, 0.72f), 0.3f);
  const float W = 3.0f, H = 2.8f, T = 0.1f;
  b.add("floor", makeQuad(Vec2f(2 * W, 2 * W), 4.0f), floorMat, Mat4f::Identity());
  b.box("ceiling", {-W, H, -W}, {W, H + T, W}, wallMat);
  // Back wall (z = -W) with a 2.0 x 1.2 m window; left wall (x = -W) with a 1.6 x 1.2 m window.
  b.box("wall_back_low", {-W, 0, -W - T}, {W, 0.9f, -W}, wallMat);
  b.box("wall_back_high", {-W, 2.1f, -W - T}, {W, H, -W}, wallMat);
  b.box("wall_back_l", {-W, 0.9f, -W - T}, {-1.0f, 2.1f, -W}, wallMat);
  b.box("wall_back_r", {1.0f, 0.9f, -W - T}, {W, 2.1f, -W}, wallMat);
  b.box("wall_left_low", {-W - T, 0, -W}, {-W, 0.9f, W}, wallMat);
  b.box("wall_left_high", {-W - T, 2.1f, -W}, {-W, H, W}, wallMat);
  b.box("wall_left_a", {-W - T, 0.9f, -W}, {-W, 2.1f, -0.8f}, wallMat);
  b.box("wall_left_b", {-W - T, 0.9f, 0.8f}, {-W, 2.1f, W}, wallMat);
  b.box("wall_right", {W, 0, -W}, {W + T, H, W}, wallMat);
  b.box("wall_front", {-W, 0, W}, {W, H, W + T}, wallMat);
  b.box("window_sill", {-1.05f, 0.86f, -W - 0.02f}, {1.05f, 0.9f, -W + 0.12f}, frameMat);
  // Table: top 1.4 x 0.9 m, top face at 0.75 m.
  b.box("table_top", {-0.7f, 0.71f, -0.45f}, {0.7f, 0.75f, 0.45f}, tableMat);
  for (float sx : {-1.0f, 1.0f})
    for (float sz : {-1.0f, 1.0f})
      b.box("table_leg", {sx * 0.64f - 0.03f, 0, sz * 0.39f - 0.03f}, {sx * 0.64f + 0.03f, 0.71f, sz * 0.39f + 0.03f}, tableMat);
  b.box("rug", {-1.4f, 0, -1.0f}, {1.4f, 0.006f, 1.0f}, rugMat);
  // Cabinet against the right wall with a row of books of random colours.
  b.box("cabinet", {2.45f, 0, -1.8f}, {W, 0.9f, -0.4f}, tableMat);
  float z = -1.75f;
  for (int i = 0; z < -0.5f; ++i) {
    const float thick = b.uniform(0.03f, 0.07f), tall = b.uniform(0.18f, 0.3f), deep = b.uniform(0.14f, 0.22f);
    const int mat = b.diffuse("book", Rgb{b.uniform(0.1f, 0.8f), b.uniform(0.1f, 0.8f), b.uniform(0.1f, 0.8f)});
    b.box("book" + std::to_string(i), {2.75f - deep, 0.9f, z}, {2.75f, 0.9f + tall, z + thick}, mat);
    z += thick + 0.004f;
  }
  // Sofa against the front wall.
  b.box("sofa_seat", {-1.1f, 0, 2.2f}, {1.1f, 0.45f, 2.95f}, fabricMat);
  b.box("sofa_back", {-1.1f, 0.45f, 2.7f}, {1.1f, 0.95f, 2.95f}, fabricMat);
  b.box("sofa_arm_l", {-1.3f, 0, 2.2f}, {-1.1f, 0.65f, 2.95f}, fabricMat);
  b.box("sofa_arm_r", {1.1f, 0, 2.2f}, {1.3f, 0.65f, 2.95f}, fabricMat);
  // Floor lamp (brushed metal) and a framed picture on the right wall.
  b.add("lamp", makeLathe({{0, 0}, {0.18f, 0}, {0.18f, 0.03f}, {0.015f, 0.04f}, {0.015f, 1.45f}, {0.22f, 1.5f}, {0.12f, 1.75f}, {0, 1.75f}}, 48),
        metalMat, Builder::translation({-2.3f, 0, 2.2f}));
  const int pictureTex = b.texture(TextureKind::Leaves, Rgb(0.3f, 0.45f, 0.25f), 128);
  b.box("picture_frame", {W - 0.03f, 1.2f, 0.3f}, {W, 1.9f, 1.3f}, frameMat);
  Eigen::Affine3f pic = Eigen::Affine3f::Identity();
  pic.translate(Vec3f(W - 0.031f, 1.55f, 0.8f)).rotate(Eigen::AngleAxisf(kPi / 2, Vec3f::UnitZ()));
  b.add("picture", makeQuad(Vec2f(0.6f, 0.9f)), b.textured("picture", pictureTex), pic.matrix());
  b.sky(Rgb(0.35f, 0.5f, 0.9f), Rgb(0.9f, 0.9f, 0.95f), Rgb(0.25f, 0.22f, 0.2f), 0.4f);
  // A ceiling panel light, so the room is lit where the daylight from the windows does not reach.
  LightDesc panel;
  panel.name = "room/ceiling_panel";
  panel.type = LightType::Rect;
  panel.position = Vec3f(-1.0f, H - 0.01f, -1.0f);
  panel.edgeU = Vec3f(2.0f, 0.0f, 0.0f);
  panel.edgeV = Vec3f(0.0f, 0.0f, 2.0f);  // edgeU x edgeV = -y: emits downwards
  panel.intensity = b.jitterRadiance(Rgb(4.0f, 3.8f, 3.5f));
  scene.lights.push_back(panel);
  EnvironmentInfo info;
  info.name = "room";
  info.supports = {{"table", Vec3d(0, 0.75, 0), Vec2d(0.7, 0.45)}, {"floor", Vec3d(0, 0.006, 0), Vec2d(1.4, 1.0)}};
  info.boundsMin = Vec3d(-W + 0.2, 0.1, -W + 0.2);
  info.boundsMax = Vec3d(W - 0.2, H - 0.1, W - 0.2);
  return info;
}

std::vector<Vec2f> columnProfile(float height) {
  return {{0, 0}, {0.36f, 0}, {0.36f, 0.12f}, {0.3f, 0.2f}, {0.27f, 0.28f}, {0.22f, height - 0.3f}, {0.26f, height - 0.22f},
          {0.34f, height - 0.1f}, {0.34f, height}, {0, height}};
}

// Ruins of a temple on a stepped platform: ten columns with an architrave, an altar (the support),
// fallen drums and scattered blocks, under an open sky.
EnvironmentInfo buildTemple(SceneDesc& scene, const EnvironmentStyle& style) {
  Builder b(scene, "temple", style);
  const int groundTex = b.texture(TextureKind::Stone, Rgb(0.55f, 0.48f, 0.38f));
  const int tileTex = b.texture(TextureKind::StoneTiles, Rgb(0.72f, 0.68f, 0.6f));
  const int marbleTex = b.texture(TextureKind::Stone, Rgb(0.68f, 0.66f, 0.62f));
  const int groundMat = b.textured("ground", groundTex), tileMat = b.textured("steps", tileTex);
  const int marbleMat = b.textured("marble", marbleTex);
  b.add("ground", makeQuad(Vec2f(80, 80), 20.0f), groundMat, Mat4f::Identity());
  b.box("step0", {-4.5f, 0, -3.5f}, {4.5f, 0.2f, 3.5f}, tileMat);
  b.box("step1", {-4.2f, 0.2f, -3.2f}, {4.2f, 0.4f, 3.2f}, tileMat);
  b.box("step2", {-3.9f, 0.4f, -2.9f}, {3.9f, 0.6f, 2.9f}, tileMat);
  const float base = 0.6f, colH = 3.4f;
  const int standing = 10;
  for (int i = 0; i < standing; ++i) {
    const float x = -3.2f + 1.6f * float(i % 5), zc = i < 5 ? -2.4f : 2.4f;
    b.add("column" + std::to_string(i), makeLathe(columnProfile(colH), 32), marbleMat, Builder::translation({x, base, zc}));
    b.box("abacus" + std::to_string(i), {x - 0.4f, base + colH, zc - 0.4f}, {x + 0.4f, base + colH + 0.12f, zc + 0.4f}, marbleMat);
  }
  b.box("architrave_n", {-3.6f, base + colH + 0.12f, -2.75f}, {3.6f, base + colH + 0.5f, -2.05f}, marbleMat);
  b.box("architrave_s", {-3.6f, base + colH + 0.12f, 2.05f}, {2.0f, base + colH + 0.5f, 2.75f}, marbleMat);
  // Altar block: the main support, top at 1.45 m.
  b.box("altar", {-0.5f, base, -0.35f}, {0.5f, 1.45f, 0.35f}, marbleMat);
  b.box("altar_top", {-0.55f, 1.45f - 0.06f, -0.4f}, {0.55f, 1.45f, 0.4f}, marbleMat);
  // Fallen drums on the ground and blocks, placed by the style seed outside the platform.
  for (int i = 0; i < 6; ++i) {
    const float a = b.uniform(0.0f, 2 * kPi), r = b.uniform(6.0f, 14.0f);
    Eigen::Affine3f t = Eigen::Affine3f::Identity();
    const float len = b.uniform(0.5f, 1.4f);
    t.translate(Vec3f(r * std::sin(a), 0.27f, r * std::cos(a)))
        .rotate(Eigen::AngleAxisf(b.uniform(0.0f, kPi), Vec3f::UnitY()))
        .rotate(Eigen::AngleAxisf(kPi / 2, Vec3f::UnitZ()))
        .translate(Vec3f(0, -0.5f * len, 0));
    b.add("drum" + std::to_string(i), makeLathe({{0, 0}, {0.27f, 0}, {0.27f, len}, {0, len}}, 32), marbleMat, t.matrix());
  }
  for (int i = 0; i < 8; ++i) {
    const float a = b.uniform(0.0f, 2 * kPi), r = b.uniform(5.5f, 18.0f);
    const Vec3f size{b.uniform(0.4f, 1.2f), b.uniform(0.3f, 0.8f), b.uniform(0.4f, 1.0f)};  // braced: left to right
    b.add("block" + std::to_string(i), makeBox(size), marbleMat,
          Builder::trs(Vec3f(r * std::sin(a), 0.5f * size.y(), r * std::cos(a)), b.uniform(0.0f, kPi)));
  }
  b.sky(Rgb(0.12f, 0.22f, 0.5f), Rgb(0.45f, 0.47f, 0.5f), Rgb(0.15f, 0.13f, 0.11f), 0.35f);
  EnvironmentInfo info;
  info.name = "temple";
  info.supports = {{"altar", Vec3d(0, 1.45, 0), Vec2d(0.55, 0.4)}, {"platform", Vec3d(0, 0.6, 1.4), Vec2d(1.5, 0.5)}};
  info.boundsMin = Vec3d(-10, 0.3, -10);
  info.boundsMax = Vec3d(10, 6, 10);
  return info;
}

// A forest clearing: a tree stump (the support) on grass, trunks with conical or round crowns,
// rocks, bushes and a fallen log, placed by the style seed.
EnvironmentInfo buildForest(SceneDesc& scene, const EnvironmentStyle& style) {
  Builder b(scene, "forest", style);
  const int grassTex = b.texture(TextureKind::Grass, Rgb(0.18f, 0.32f, 0.09f));
  const int barkTex = b.texture(TextureKind::Bark, Rgb(0.3f, 0.22f, 0.15f));
  const int leafTex = b.texture(TextureKind::Leaves, Rgb(0.1f, 0.3f, 0.08f));
  const int rockTex = b.texture(TextureKind::Stone, Rgb(0.42f, 0.42f, 0.4f));
  const int stumpTex = b.texture(TextureKind::Wood, Rgb(0.5f, 0.38f, 0.25f));
  const int grassMat = b.textured("grass", grassTex), barkMat = b.textured("bark", barkTex);
  const int leafMat = b.textured("leaves", leafTex), rockMat = b.textured("rock", rockTex);
  const int stumpMat = b.textured("stump", stumpTex);
  b.add("ground", makeQuad(Vec2f(120, 120), 40.0f), grassMat, Mat4f::Identity());
  // Stump: top at 0.55 m, radius 0.4 m, flared roots.
  b.add("stump", makeLathe({{0, 0}, {0.55f, 0}, {0.45f, 0.08f}, {0.41f, 0.2f}, {0.4f, 0.55f}, {0, 0.55f}}, 48), stumpMat, Mat4f::Identity());
  for (int i = 0; i < 28; ++i) {
    const float a = b.uniform(0.0f, 2 * kPi), r = b.uniform(3.0f, 26.0f);
    const float trunkR = b.uniform(0.12f, 0.4f), trunkH = b.uniform(7.0f, 13.0f);
    const Vec3f at(r * std::sin(a), 0, r * std::cos(a));
    b.add("trunk" + std::to_string(i), makeLathe({{0, 0}, {trunkR * 1.3f, 0}, {trunkR, 0.4f}, {trunkR * 0.6f, trunkH}, {0, trunkH}}, 24),
          barkMat, Builder::trs(at, b.uniform(0.0f, 2 * kPi)));
    if (b.uniform(0.0f, 1.0f) < 0.6f) {  // spruce: stacked cones
      for (int k = 0; k < 3; ++k) {
        const float y0 = trunkH * (0.3f + 0.22f * k), rr = (3.0f - k) * b.uniform(0.6f, 0.9f);
        b.add("crown", makeLathe({{0, 0}, {rr, 0}, {0, 2.6f}}, 24), leafMat, Builder::translation(at + Vec3f(0, y0, 0)));
      }
    } else {  // broadleaf: a squashed sphere
      const float rr = b.uniform(1.5f, 3.0f);
      b.add("crown", makeSphere(1.0f, 16), leafMat, Builder::trs(at + Vec3f(0, trunkH, 0), 0.0f, Vec3f(rr, 0.8f * rr, rr)));
    }
  }
  for (int i = 0; i < 12; ++i) {
    const float a = b.uniform(0.0f, 2 * kPi), r = b.uniform(2.6f, 15.0f), s = b.uniform(0.15f, 0.6f);
    b.add("rock" + std::to_string(i), makeSphere(1.0f, 12), rockMat,
          Builder::trs(Vec3f(r * std::sin(a), 0.1f * s, r * std::cos(a)), b.uniform(0.0f, kPi), Vec3f(s * 1.3f, s * 0.6f, s)));
  }
  for (int i = 0; i < 10; ++i) {
    const float a = b.uniform(0.0f, 2 * kPi), r = b.uniform(2.8f, 12.0f), s = b.uniform(0.3f, 0.7f);
    b.add("bush" + std::to_string(i), makeSphere(1.0f, 12), leafMat,
          Builder::trs(Vec3f(r * std::sin(a), 0.3f * s, r * std::cos(a)), 0.0f, Vec3f(s, 0.75f * s, s)));
  }
  {
    const float a = b.uniform(0.0f, 2 * kPi);
    Eigen::Affine3f t = Eigen::Affine3f::Identity();
    t.translate(Vec3f(2.6f * std::sin(a), 0.22f, 2.6f * std::cos(a)))
        .rotate(Eigen::AngleAxisf(a, Vec3f::UnitY()))  // lathe axis -> tangential
        .rotate(Eigen::AngleAxisf(kPi / 2, Vec3f::UnitZ()))
        .translate(Vec3f(0, -1.5f, 0));
    b.add("log", makeLathe({{0, 0}, {0.22f, 0}, {0.22f, 3.0f}, {0, 3.0f}}, 24), barkMat, t.matrix());
  }
  b.sky(Rgb(0.18f, 0.3f, 0.5f), Rgb(0.45f, 0.5f, 0.48f), Rgb(0.08f, 0.09f, 0.05f), 0.5f);
  EnvironmentInfo info;
  info.name = "forest";
  info.supports = {{"stump", Vec3d(0, 0.55, 0), Vec2d(0.28, 0.28)}, {"ground", Vec3d(0, 0, 1.2), Vec2d(0.5, 0.3)}};
  info.boundsMin = Vec3d(-6, 0.15, -6);
  info.boundsMax = Vec3d(6, 4, 6);
  return info;
}

}  // namespace

const std::vector<std::string>& builtinEnvironmentNames() {
  static const std::vector<std::string> names = {"room", "temple", "forest"};
  return names;
}

EnvironmentInfo addBuiltinEnvironment(SceneDesc& scene, const std::string& name, const EnvironmentStyle& style) {
  if (name == "room") return buildRoom(scene, style);
  if (name == "temple") return buildTemple(scene, style);
  if (name == "forest") return buildForest(scene, style);
  fail("environment", "unknown built-in environment '{}' (room, temple, forest)", name);
}

void appendScene(SceneDesc& scene, const SceneDesc& part) {
  const int meshBase = int(scene.meshes.size()), texBase = int(scene.textures.size()), matBase = int(scene.materials.size());
  const int objectBase = int(scene.objects.size());
  scene.meshes.insert(scene.meshes.end(), part.meshes.begin(), part.meshes.end());
  scene.textures.insert(scene.textures.end(), part.textures.begin(), part.textures.end());
  for (MaterialDesc m : part.materials) {
    if (m.baseColorTexture >= 0) m.baseColorTexture += texBase;
    scene.materials.push_back(m);
  }
  for (ObjectDesc o : part.objects) {
    o.mesh += meshBase;
    o.material += matBase;
    if (o.labelParent >= 0) o.labelParent += objectBase;
    o.instanceId = 0;  // reassigned by finalizeScene
    scene.objects.push_back(o);
  }
  scene.lights.insert(scene.lights.end(), part.lights.begin(), part.lights.end());
}

}  // namespace prolit
