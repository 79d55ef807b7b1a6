#pragma once
// Rigid-body drops for "falling" ProLIT samples: objects (surfaces of revolution, e.g. the glass
// models) fall under gravity onto a static support and collide with it and with each other
// (Bullet, double precision). Concave glasses collide with their real shape: the solid region of
// the profile is triangulated and every triangle, swept over an angular sector, becomes one
// convex piece of a compound shape, so a cup can hold another object and rests on its foot.
//
// Units: metres, kilograms, seconds; world +y up; poses are worldFromObject (object frame of the
// profile: symmetry axis +y, base at y = 0). Deterministic: a pure function of the inputs (fixed
// time step, single-threaded solver). Not thread-safe; one instance per simulation.
#include <prolit/core/math.h>

#include <array>
#include <memory>
#include <vector>

namespace prolit {

/// One convex piece of a collision shape, as the points whose hull it is (object frame).
struct ConvexPiece {
  std::vector<Vec3d> points;
};

/// The profile polygon (closed along the axis, simplified to `tolerance` metres) cut into
/// triangles by ear clipping; the building block of latheCollisionPieces.
std::vector<std::array<Vec2d, 3>> profileTriangles(const std::vector<Vec2f>& profile, double tolerance = 0.0);

/// Convex decomposition of the solid of revolution of a closed (radius, height) profile: ear-clipped
/// triangles of the profile polygon, each swept over `sectors` equal angular sectors. The pieces lie
/// inside any lathe mesh of the profile whose segment count is a multiple of `sectors` (chords of
/// the same circle). The profile is first simplified (Douglas-Peucker) to within `tolerance`
/// metres. Throws prolit::Error for a degenerate profile.
std::vector<ConvexPiece> latheCollisionPieces(const std::vector<Vec2f>& profile, int sectors, double tolerance = 0.0);

struct DropBody {
  std::vector<Vec2f> profile;  ///< closed profile (starts and ends on the axis); ignored when `pieces` is set
  std::vector<ConvexPiece> pieces;  ///< explicit collision shape (object frame), e.g. the hull of a user mesh
  int sectors = 0;             ///< collision sectors for this body's profile (0 = DropSettings::sectors)
  double mass = 0.2;           ///< kg
  Mat4d worldFromObject = Mat4d::Identity();  ///< initial pose (rigid)
  Vec3d linearVelocity = Vec3d::Zero();       ///< m/s
  Vec3d angularVelocity = Vec3d::Zero();      ///< rad/s, world frame
};

struct DropSettings {
  double supportTopY = 0.0;                  ///< the support is a large box whose top face is y = supportTopY
  double timeStep = 1.0 / 600.0;             ///< s, fixed
  int maxSteps = 6000;                       ///< 10 s at the default step
  double restSpeed = 0.005;                  ///< m/s: settled when every body is slower than this...
  double restAngularSpeed = 0.05;            ///< rad/s ...and turns slower than this...
  int restSteps = 60;                        ///< ...for this many consecutive steps
  int sectors = 24;                          ///< collision-shape sectors per body (chord error 0.9% of r)
  double profileTolerance = 2e-4;            ///< m, profile simplification for the collision shape
  double friction = 0.6, restitution = 0.1;  ///< glass on wood, roughly
  double linearDamping = 0.02, angularDamping = 0.2;  ///< per second (Bullet's damping factors)
  double rollingFriction = 0.01;  ///< Bullet rolling/spinning friction: rolling bodies stop within ~1 s
  int captureEvery = 0;                      ///< > 0: record poses every this many steps (the fall)
  /// Work budget of one simulation: the sum over steps of the contact pairs Bullet's narrow phase
  /// keeps (persistent manifolds, one per touching or nearly touching pair of convex pieces), the
  /// quantity its time grows with. A drop that needs more stops with DropResult::overBudget set;
  /// callers treat it as a drop to redraw. Work, not seconds: the same bodies and settings give the
  /// same result whatever the machine's load (a wall-clock limit made generate's output depend on it).
  int64_t maxContactPairSteps = 400'000;
};

struct DropResult {
  std::vector<Mat4d> finalPoses;                 ///< worldFromObject per body
  std::vector<std::vector<Mat4d>> captured;      ///< per capture: poses per body
  bool settled = false;
  bool overBudget = false;        ///< stopped at maxContactPairSteps (then settled is false)
  int steps = 0;
  int64_t contactPairSteps = 0;   ///< the work done (see DropSettings::maxContactPairSteps)
};

/// Drops simulated and the work they did, summed (benchmarks: `prolit bench --scenario
/// --sequences`). `seconds` is measured and only reported; it never decides an output.
struct PhysicsTally {
  int drops = 0;
  int64_t steps = 0;
  int64_t contactPairSteps = 0;
  double seconds = 0.0;
  void add(const DropResult& r) {
    ++drops;
    steps += r.steps;
    contactPairSteps += r.contactPairSteps;
  }
};

/// Drops the bodies onto the support and runs until everything rests, maxSteps or the work budget.
DropResult simulateDrop(const std::vector<DropBody>& bodies, const DropSettings& settings);

}  // namespace prolit
