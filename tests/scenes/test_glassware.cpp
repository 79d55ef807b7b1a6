// The five ProLIT glass objects: closed, outward, documented sizes, volumes that match the
// profile by Pappus' theorem, and real wall thickness.
#include <prolit/core/error.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/mesh_export.h>
#include <prolit/scenes/shapes.h>
#include <prolit/scenes/silhouette_raster.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>

#include "triangle_intersections.h"

#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>

namespace prolit {
namespace {

class Glassware : public ::testing::TestWithParam<std::string> {};

TEST_P(Glassware, MeshIsClosedOutwardAndManifold) {
  const MeshData m = makeGlassware(GetParam(), 96);
  const MeshReport r = validateMesh(m);
  EXPECT_EQ(r.openEdges, 0u);
  EXPECT_EQ(r.nonManifoldEdges, 0u);
  EXPECT_EQ(r.degenerateTriangles, 0u);
  EXPECT_GT(signedVolume(m), 0.0);
}

// The silhouette solids (silhouetteProfiles: outer wall closed by a disc at the rim) cast exactly
// the labelled object's silhouette: rasterised with the labelled mesh's segments at 60 random
// poses seen from all around (from above into the cavity too), the masks are identical.
TEST_P(Glassware, SilhouetteSolidCastsTheLabelledObjectsSilhouette) {
  const int segments = 24, w = 160, h = 160;
  for (const std::vector<Vec2f>& profile : silhouetteProfiles(GetParam())) EXPECT_EQ(validateMesh(makeLathe(profile, segments)).openEdges, 0u);
  const MeshData solid = makeSilhouetteSolid(GetParam(), segments);
  const MeshData labelled = makeLabelledGlassware(GetParam(), segments);
  EXPECT_LT(solid.indices.size(), labelled.indices.size() * 3 / 4) << "the point: fewer triangles";
  Mat3d K;
  K << 180.0, 0.0, 79.5, 0.0, 180.0, 79.5, 0.0, 0.0, 1.0;
  uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1p-53;
  };
  int64_t differing = 0, covered = 0;
  for (int k = 0; k < 60; ++k) {
    const Vec3d axis = Vec3d(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalized();
    Mat4d pose = Mat4d::Identity();
    pose.topLeftCorner<3, 3>() = Eigen::AngleAxisd(2.0 * 3.14159265358979 * uniform(), axis).toRotationMatrix();
    pose.topRightCorner<3, 1>() = Vec3d(0.04 * (uniform() - 0.5), 0.04 * (uniform() - 0.5), 0.45 + 0.2 * uniform()) -
                                  pose.topLeftCorner<3, 3>() * Vec3d(0.0, 0.06, 0.0);
    std::vector<uint8_t> a(size_t(w) * h, 0), b(size_t(w) * h, 0);
    rasteriseSilhouette(RasterMesh{solid.positions, solid.indices, true}, pose, K, w, h, a.data());
    rasteriseSilhouette(RasterMesh{labelled.positions, labelled.indices, true}, pose, K, w, h, b.data());
    for (size_t p = 0; p < a.size(); ++p) {
      differing += a[p] != b[p];
      covered += b[p];
    }
  }
  EXPECT_GT(covered, 60 * 500) << "the objects are in view (test set-up)";
  EXPECT_EQ(differing, 0);
}

// The outline fill (a closed mesh with compiled edges) sets the pixels the triangle fill sets: the
// silhouette solid and the labelled mesh at 60 random poses, some cut by the image border, and one
// with a vertex behind the near limit, where the outline fill would be wrong (such vertices have
// no projection) and the raster must fall back to the triangles. Pixel centres on, or within
// rounding of, an edge, where the two may differ, do not occur at random poses.
TEST_P(Glassware, OutlineFillSetsThePixelsOfTheTriangleFill) {
  const int w = 120, h = 100;
  const MeshData labelled = makeLabelledGlassware(GetParam(), 24);
  const MeshData solid = makeSilhouetteSolid(GetParam(), 24);
  Mat3d K;
  K << 180.0, 0.0, 59.5, 0.0, 180.0, 49.5, 0.0, 0.0, 1.0;
  uint64_t state = 777;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1p-53;
  };
  for (const MeshData* mesh : {static_cast<const MeshData*>(&solid), &labelled}) {
    const MeshEdges edges = compileMeshEdges(mesh->positions, mesh->indices);
    // closed: every edge is run once each way, so the sides of all faces cancel
    std::vector<int> net(edges.vertices.size() / 2, 0);
    for (uint32_t side : edges.sides) net[side >> 1] += (side & 1) ? -1 : 1;
    for (int n : net) ASSERT_EQ(n, 0);
    int64_t covered = 0, differing = 0;
    for (int k = 0; k <= 60; ++k) {
      const Vec3d axis = Vec3d(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalized();
      Mat4d pose = Mat4d::Identity();
      pose.topLeftCorner<3, 3>() = Eigen::AngleAxisd(2.0 * 3.14159265358979 * uniform(), axis).toRotationMatrix();
      // the last pose puts the middle of the object 1 cm in front of the camera: part of it is behind
      const double depth = k == 60 ? 0.01 : 0.35 + 0.3 * uniform();
      pose.topRightCorner<3, 1>() = Vec3d(0.2 * (uniform() - 0.5), 0.2 * (uniform() - 0.5), depth) - pose.topLeftCorner<3, 3>() * Vec3d(0.0, 0.07, 0.0);
      double nearest = 1e9;
      for (const Vec3f& v : mesh->positions) nearest = std::min(nearest, (pose.topLeftCorner<3, 3>() * v.cast<double>() + pose.topRightCorner<3, 1>()).z());
      if (k == 60) {
        ASSERT_LE(nearest, 1e-3) << "the last pose must reach behind the near limit (test set-up)";
      } else {
        ASSERT_GT(nearest, 1e-3) << "test set-up";
      }
      std::vector<uint8_t> outline(size_t(w) * h, 0), triangles(size_t(w) * h, 0);
      const PixelBounds b = rasteriseSilhouette(RasterMesh{mesh->positions, mesh->indices, true, &edges}, pose, K, w, h, outline.data(), 3);
      rasteriseSilhouette(RasterMesh{mesh->positions, mesh->indices, true}, pose, K, w, h, triangles.data(), 3);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const size_t p = size_t(y) * w + x;
          differing += outline[p] != triangles[p];
          covered += outline[p] == 3;
          if (outline[p]) {
            EXPECT_TRUE(x >= b.x0 && x <= b.x1 && y >= b.y0 && y <= b.y1) << "set pixel outside the returned bounds";
          }
        }
    }
    EXPECT_GT(covered, 60 * 300) << "the objects are in view (test set-up)";
    EXPECT_EQ(differing, 0);
  }
}

TEST_P(Glassware, NoTwoTrianglesIntersect) {
  // A self-intersecting shell has no consistent inside, so refraction through it is wrong.
  EXPECT_EQ(prolit::testing::intersectingTrianglePairs(makeGlassware(GetParam(), 48)), 0);
}

TEST(GlasswareCatalogue, TriangleIntersectionTestFindsACrossingPair) {
  // The check itself: two triangles through each other are found, two touching ones are not.
  MeshData m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2f, 0.2f, -0.5f}, {0.2f, 0.2f, 0.5f}, {0.6f, 0.6f, 0.0f}, {1, 1, 0}};
  m.indices = {0, 1, 2, 3, 4, 5};
  EXPECT_EQ(prolit::testing::intersectingTrianglePairs(m), 1);
  m.indices = {0, 1, 2, 1, 6, 2};  // sharing an edge
  EXPECT_EQ(prolit::testing::intersectingTrianglePairs(m), 0);
  m.positions.push_back({0.3f, 0.3f, 0.001f});  // far apart: no crossing
  m.indices = {0, 1, 2, 5, 6, 7};
  EXPECT_EQ(prolit::testing::intersectingTrianglePairs(m), 0);
}

TEST_P(Glassware, BoundingBoxMatchesTheDocumentedSize) {
  const GlasswareInfo& g = glassware(GetParam());
  const MeshData m = makeGlassware(GetParam(), 256);
  Vec3f lo = Vec3f::Constant(1e9f), hi = -lo;
  for (const Vec3f& p : m.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  EXPECT_NEAR(hi.y() - lo.y(), g.height, 0.01 * g.height);
  EXPECT_NEAR(hi.x() - lo.x(), g.width, 0.01 * g.width);
  EXPECT_NEAR(hi.z() - lo.z(), g.width, 0.01 * g.width);
  EXPECT_NEAR(lo.y(), 0.0f, 1e-6f);  // standing on y = 0
}

TEST_P(Glassware, MeshVolumeMatchesPappusVolumeOfTheProfile) {
  // A lathe with N segments inscribes an N-gon: its volume is N/(2 pi) sin(2 pi / N) of the
  // solid of revolution, which Pappus' theorem gives exactly from the profile.
  const int n = 128;
  const GlasswareInfo& g = glassware(GetParam());
  const double expected = profileVolume(g.profile) * n / (2 * std::numbers::pi) * std::sin(2 * std::numbers::pi / n);
  EXPECT_NEAR(signedVolume(makeGlassware(GetParam(), n)), expected, 1e-6 * expected + 1e-12);
}

TEST_P(Glassware, WallHasItsNominalThickness) {
  // Every inner-surface profile point lies one wall thickness (within 15%) from the outer polyline.
  const GlasswareInfo& g = glassware(GetParam());
  const auto& p = g.profile;
  size_t rimIndex = 0;  // the outer curve ends at the highest point before the rim arc
  for (size_t i = 0; i < p.size(); ++i)
    if (p[i].y() > p[rimIndex].y()) rimIndex = i;
  auto distanceToOuter = [&](const Vec2f& q) {
    double best = 1e9;
    for (size_t i = 0; i + 1 < rimIndex; ++i) {
      const Vec2f a = p[i], b = p[i + 1], ab = b - a;
      const float t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0f, 1.0f);
      best = std::min(best, double((a + t * ab - q).norm()));
    }
    return best;
  };
  int checked = 0;
  for (size_t i = rimIndex + 12; i + 2 < p.size(); ++i) {  // inner points, past the rim arc
    EXPECT_NEAR(distanceToOuter(p[i]), g.wall, 0.15 * g.wall) << GetParam() << " inner point " << i;
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

INSTANTIATE_TEST_SUITE_P(ProLitObjects, Glassware,
                         ::testing::Values("wine_cup", "tall_cup", "glass_jar", "champagne_flute", "bottle"));

TEST(GlasswareCatalogue, UnknownNameListsTheKnownOnes) {
  try {
    glassware("goblet");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("champagne_flute"), std::string::npos);
  }
}

TEST(GlasswareCatalogue, BottleCapIsClosedAndCoversTheNeck) {
  const MeshData cap = makeBottleCap(64);
  EXPECT_EQ(validateMesh(cap).openEdges, 0u);
  EXPECT_GT(signedVolume(cap), 0.0);
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

namespace fs = std::filesystem;

TEST(GlasswareExport, PlyAndGlbReadBackByAssimpAndTinygltfAreTheSameClosedMesh) {
  const testing::TempDir scratch("glassware_export");
  const fs::path& dir = scratch.path();
  const MeshData mesh = makeGlassware("glass_jar", 64);
  MaterialDesc glass;
  glass.type = MaterialType::Dielectric;
  glass.ior = 1.52f;
  writePly((dir / "jar.ply").string(), mesh);
  writeGlb((dir / "jar.glb").string(), mesh, glass, 0.003f);
  const MeshData ply = loadMeshFile((dir / "jar.ply").string());  // assimp's PLY reader
  EXPECT_EQ(ply.triangleCount(), mesh.triangleCount());
  EXPECT_NEAR(signedVolume(ply), signedVolume(mesh), 1e-9);
  SceneDesc scene;
  importGltf((dir / "jar.glb").string(), scene, Mat4f::Identity());  // tinygltf's reader
  ASSERT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(scene.meshes[0].positions, mesh.positions);
  EXPECT_EQ(scene.meshes[0].indices, mesh.indices);
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.materials[0].type, MaterialType::Dielectric);
  EXPECT_FLOAT_EQ(scene.materials[0].ior, 1.52f);
  EXPECT_FALSE(scene.materials[0].thinWalled);  // volume thickness > 0: a solid glass body
  EXPECT_FALSE(fs::exists(dir / "jar.ply.partial"));
}

TEST(GlasswareExport, PointCloudLiesOnTheSurfaceAndIsUniformInArea) {
  const MeshData mesh = makeGlassware("tall_cup", 48);
  const auto points = samplePointCloud(mesh, 20000, 5);
  ASSERT_EQ(points.size(), 20000u);
  // Every point lies on some triangle (brute force on a subset).
  for (size_t i = 0; i < points.size(); i += 97) {
    double best = 1e9;
    for (size_t t = 0; t < mesh.triangleCount(); ++t) {
      const Vec3d a = mesh.positions[mesh.indices[3 * t]].cast<double>(), b = mesh.positions[mesh.indices[3 * t + 1]].cast<double>(),
                  c = mesh.positions[mesh.indices[3 * t + 2]].cast<double>();
      const Vec3d n = (b - a).cross(c - a).normalized(), p = points[i].position.cast<double>();
      const double d = std::abs((p - a).dot(n));
      // Inside test by barycentric signs.
      const Vec3d q = p - d * n * ((p - a).dot(n) > 0 ? 1 : -1);
      const double s1 = (b - a).cross(q - a).dot(n), s2 = (c - b).cross(q - b).dot(n), s3 = (a - c).cross(q - c).dot(n);
      if (s1 >= -1e-12 && s2 >= -1e-12 && s3 >= -1e-12) best = std::min(best, d);
    }
    ASSERT_LT(best, 1e-6) << "point " << i;
  }
  // Counts per height band follow the surface area per band (chi-square, 10 bands).
  const int bands = 10;
  std::vector<double> area(bands, 0.0), count(bands, 0.0);
  const float height = glassware("tall_cup").height;
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Vec3f a = mesh.positions[mesh.indices[3 * t]], b = mesh.positions[mesh.indices[3 * t + 1]], c = mesh.positions[mesh.indices[3 * t + 2]];
    // Split each triangle's area by sub-sampling its barycentric grid.
    const double ta = 0.5 * (b - a).cross(c - a).norm();
    const int k = 8;
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k - i; ++j) {
        const Vec3f p = a + (i + 1.0f / 3) / k * (b - a) + (j + 1.0f / 3) / k * (c - a);
        area[std::min(bands - 1, int(p.y() / height * bands))] += ta / (k * (k + 1) / 2.0);
      }
  }
  for (const auto& p : points) count[std::min(bands - 1, int(p.position.y() / height * bands))] += 1;
  const double total = std::accumulate(area.begin(), area.end(), 0.0);
  double chi = 0;
  for (int b = 0; b < bands; ++b) {
    const double e = area[b] / total * points.size();
    chi += (count[b] - e) * (count[b] - e) / e;
  }
  EXPECT_LT(chi, 33.7);  // chi-square, 9 dof, p = 1e-4 (band areas carry a small sub-sampling error)
}

TEST(GlasswareExport, ModelsInfoOfTheLabelledModelMatchesBruteForceOverMeshVertices) {
  const nlohmann::json info = glasswareModelsInfo();
  for (const GlasswareInfo& g : glasswareCatalogue()) {
    // The labelled model (the bottle with its cap); even segment count: opposite vertices exist.
    const MeshData m = makeLabelledGlassware(g.name, 16);
    double best = 0;
    Vec3f lo = Vec3f::Constant(1e30f), hi = -lo;
    for (const Vec3f& a : m.positions) {
      lo = lo.cwiseMin(a);
      hi = hi.cwiseMax(a);
      for (const Vec3f& b : m.positions) best = std::max(best, double((a - b).norm()));
    }
    EXPECT_NEAR(info[g.name]["diameter_m"].get<double>(), best, 1e-6) << g.name;
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(info[g.name]["min_m"][a].get<double>(), lo[a], 1e-6) << g.name << " axis " << a;
      EXPECT_NEAR(info[g.name]["size_m"][a].get<double>(), hi[a] - lo[a], 1e-6) << g.name << " axis " << a;
    }
    EXPECT_EQ(info[g.name]["symmetries_continuous"][0]["axis"], nlohmann::json({0, 1, 0}));
  }
  EXPECT_EQ(info["wine_cup"]["class_id"], 1);
  EXPECT_EQ(info["bottle"]["class_id"], 5);
  EXPECT_NEAR(info["bottle"]["size_m"][1].get<double>(), 0.158, 1e-6) << "the bottle is labelled with its cap";
  EXPECT_EQ(info["bottle"]["parts"], nlohmann::json({"glass", "cap"}));
}

}  // namespace
}  // namespace prolit
