// Drops of the glass models onto a support, checked against geometry computed independently of
// Bullet: the render meshes and the exact 2D profiles (point-in-polygon for interpenetration).
#include <prolit/generator/physics.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/shapes.h>

#include <gtest/gtest.h>

#include <cmath>

namespace prolit {
namespace {

Mat4d pose(const Vec3d& t, double angleRad = 0.0, const Vec3d& axis = Vec3d::UnitX()) {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angleRad, axis.normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

double polygonArea(const std::vector<Vec2f>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec2f& u = p[i];
    const Vec2f& v = p[(i + 1) % p.size()];
    a += double(u.x()) * v.y() - double(v.x()) * u.y();
  }
  return std::abs(0.5 * a);
}

// Depth of (r, y) inside the closed profile polygon: > 0 inside (distance to the boundary), < 0 outside.
double depthInside(const std::vector<Vec2f>& prof, double r, double y) {
  bool inside = false;
  double best = 1e9;
  for (size_t i = 0; i < prof.size(); ++i) {
    const Vec2d a = prof[i].cast<double>(), b = prof[(i + 1) % prof.size()].cast<double>();
    if ((a.y() > y) != (b.y() > y) && r < a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y())) inside = !inside;
    const Vec2d ab = b - a, q(r, y);
    const double t = std::clamp((q - a).dot(ab) / std::max(1e-30, ab.squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + t * ab - q).norm());
  }
  return inside ? best : -best;
}

double minWorldY(const MeshData& mesh, const Mat4d& worldFromObject) {
  double lo = 1e9;
  for (const Vec3f& p : mesh.positions) lo = std::min(lo, (worldFromObject * p.cast<double>().homogeneous()).y());
  return lo;
}

TEST(CollisionShape, TrianglesTileTheProfileExactly) {
  // Ear clipping must cover the profile polygon exactly once: triangle areas sum to its area and
  // the Pappus volumes (area x centroid radius x 2 pi) sum to the solid's volume.
  for (const GlasswareInfo& g : glasswareCatalogue()) {
    double area = 0, volume = 0;
    for (const auto& t : profileTriangles(g.profile)) {
      const double a = 0.5 * std::abs((t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x());
      area += a;
      volume += a * (t[0].x() + t[1].x() + t[2].x()) / 3.0 * 2.0 * std::numbers::pi;
    }
    EXPECT_NEAR(area, polygonArea(g.profile), 1e-9 * polygonArea(g.profile)) << g.name;
    EXPECT_NEAR(volume, profileVolume(g.profile), 1e-6 * profileVolume(g.profile)) << g.name;
  }
}

TEST(CollisionShape, PiecesLieInsideTheRenderMesh) {
  // Every hull point of every piece lies inside the closed profile (or on it) once mapped back
  // to (radius, height): the collision shape never sticks out of the glass.
  for (const GlasswareInfo& g : glasswareCatalogue())
    for (const ConvexPiece& piece : latheCollisionPieces(g.profile, 24, 2e-4))
      for (const Vec3d& p : piece.points) ASSERT_GT(depthInside(g.profile, std::hypot(p.x(), p.z()), p.y()), -2.5e-4) << g.name;
}

TEST(Drop, UprightCupComesToRestStandingOnItsBase) {
  const GlasswareInfo& cup = glassware("tall_cup");
  DropBody body;
  body.profile = cup.profile;
  body.worldFromObject = pose(Vec3d(0, 0.08, 0), 0.05);  // 8 cm up, slightly tilted
  const DropResult r = simulateDrop({body}, DropSettings{});
  EXPECT_TRUE(r.settled) << r.steps << " steps";
  const Mat4d& p = r.finalPoses[0];
  EXPECT_GT(p(1, 1), 0.999) << "the cup's axis should be vertical after settling";
  const double base = minWorldY(makeGlassware("tall_cup", 128), p);
  EXPECT_GT(base, -0.001) << "sinks into the support";
  EXPECT_LT(base, 0.001) << "floats above the support";
}

// A wine cup released 15 cm up, tipped 1.2 rad and spinning: it lands on its rim and rolls.
DropBody tippedWineCup() {
  DropBody body;
  body.profile = glassware("wine_cup").profile;
  body.worldFromObject = pose(Vec3d(0, 0.15, 0), 1.2, Vec3d(0.3, 0, 1));
  body.angularVelocity = Vec3d(0.5, 1.0, -0.3);
  return body;
}

TEST(Drop, TippedWineCupRestsOnTheSupportWithoutSinking) {
  const DropResult r = simulateDrop({tippedWineCup()}, DropSettings{});
  EXPECT_TRUE(r.settled);
  const double lowest = minWorldY(makeGlassware("wine_cup", 128), r.finalPoses[0]);
  EXPECT_GT(lowest, -0.001);
  EXPECT_LT(lowest, 0.001);
}

TEST(Drop, SameInputsGiveIdenticalPoses) {
  DropBody body;
  body.profile = glassware("champagne_flute").profile;
  body.worldFromObject = pose(Vec3d(0, 0.1, 0), 0.7, Vec3d(1, 0, 1));
  DropSettings settings;
  settings.maxSteps = 600;
  const DropResult a = simulateDrop({body}, settings), b = simulateDrop({body}, settings);
  EXPECT_EQ(a.finalPoses[0], b.finalPoses[0]);
}

// The work budget: a drop stops at a contact-pair count, not at a time, so where it stops is a
// function of the inputs alone. A tipped cup landing on the support costs contact work every step
// it touches; a budget of half its full drop's work stops it at the same step with the same poses
// every time (and a heap of glass on glass, the case the budget is for, reaches it the same way).
TEST(Drop, WorkBudgetStopsAtTheSameStepEveryTime) {
  const DropBody a = tippedWineCup();
  const DropResult full = simulateDrop({a}, DropSettings{});
  ASSERT_FALSE(full.overBudget);
  ASSERT_TRUE(full.settled);
  ASSERT_GT(full.contactPairSteps, 1000);
  DropSettings tight;
  tight.maxContactPairSteps = full.contactPairSteps / 2;
  const DropResult first = simulateDrop({a}, tight), second = simulateDrop({a}, tight);
  EXPECT_TRUE(first.overBudget);
  EXPECT_FALSE(first.settled);
  EXPECT_LT(first.steps, full.steps);
  EXPECT_GT(first.contactPairSteps, tight.maxContactPairSteps);
  EXPECT_EQ(first.steps, second.steps);
  EXPECT_EQ(first.contactPairSteps, second.contactPairSteps);
  EXPECT_EQ(first.finalPoses[0], second.finalPoses[0]);
}

// Contact work is only where bodies nearly touch: two upright jars falling side by side 1 cm apart,
// half a metre above the support, make no contact pair at all in their first 30 steps. (Each
// piece's box once kept Bullet's default 4 cm margin, so pieces 8 cm apart paired up: 27,000
// pairs a step for three jars in the air, and drops that ran for 15 s of CPU.)
TEST(Drop, BodiesApartMakeNoContactPairs) {
  const GlasswareInfo& jar = glassware("glass_jar");
  const double radius = 0.5 * double(jar.width);  // widest radius (the collision pieces reach it at phi = 90 degrees)
  DropBody left, right;
  left.profile = right.profile = jar.profile;
  left.worldFromObject = pose(Vec3d(-radius - 0.005, 0.5, 0), 0.0);
  right.worldFromObject = pose(Vec3d(radius + 0.005, 0.5, 0), 0.0);
  DropSettings settings;
  settings.maxSteps = 30;
  const DropResult r = simulateDrop({left, right}, settings);
  EXPECT_EQ(r.steps, 30);
  EXPECT_EQ(r.contactPairSteps, 0);
  // The same jars 0.1 mm apart (inside the margins) do pair up: the count measures nearness.
  left.worldFromObject = pose(Vec3d(-radius - 0.00005, 0.5, 0), 0.0);
  right.worldFromObject = pose(Vec3d(radius + 0.00005, 0.5, 0), 0.0);
  EXPECT_GT(simulateDrop({left, right}, settings).contactPairSteps, 0);
}

}  // namespace
}  // namespace prolit
