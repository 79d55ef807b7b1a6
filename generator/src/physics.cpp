#include <prolit/core/error.h>
#include <prolit/generator/physics.h>

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace prolit {
namespace {

double cross2(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

bool insideTriangle(const Vec2d& p, const Vec2d& a, const Vec2d& b, const Vec2d& c) {
  return cross2(a, b, p) > 1e-15 && cross2(b, c, p) > 1e-15 && cross2(c, a, p) > 1e-15;
}

// Ear clipping of a simple polygon; returns counter-clockwise triangles (index triples).
std::vector<std::array<int, 3>> triangulate(std::vector<Vec2d> poly) {
  double area = 0.0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec2d& a = poly[i];
    const Vec2d& b = poly[(i + 1) % poly.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  std::vector<int> idx(poly.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = int(i);
  if (area < 0.0) std::reverse(idx.begin(), idx.end());
  std::vector<std::array<int, 3>> tris;
  size_t guard = 0;
  while (idx.size() > 3 && guard++ < 100000) {
    bool clipped = false;
    for (size_t i = 0; i < idx.size(); ++i) {
      const int ip = idx[(i + idx.size() - 1) % idx.size()], ic = idx[i], in = idx[(i + 1) % idx.size()];
      const double c = cross2(poly[ip], poly[ic], poly[in]);
      if (std::abs(c) < 1e-14) {  // collinear or duplicate vertex: drop it, no triangle needed
        idx.erase(idx.begin() + long(i));
        clipped = true;
        break;
      }
      if (c < 0.0) continue;  // reflex
      bool ear = true;
      for (int j : idx)
        if (j != ip && j != ic && j != in && insideTriangle(poly[j], poly[ip], poly[ic], poly[in])) {
          ear = false;
          break;
        }
      if (!ear) continue;
      tris.push_back({ip, ic, in});
      idx.erase(idx.begin() + long(i));
      clipped = true;
      break;
    }
    if (!clipped) fail("collision shape", "profile polygon is not simple (self-intersecting?)");
  }
  if (idx.size() == 3 && std::abs(cross2(poly[idx[0]], poly[idx[1]], poly[idx[2]])) > 1e-14) tris.push_back({idx[0], idx[1], idx[2]});
  return tris;
}

btTransform toBt(const Mat4d& m) {
  btMatrix3x3 r(m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2));
  return btTransform(r, btVector3(m(0, 3), m(1, 3), m(2, 3)));
}

Mat4d fromBt(const btTransform& t) {
  Mat4d m = Mat4d::Identity();
  const btMatrix3x3& r = t.getBasis();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r[i][j];
  m(0, 3) = t.getOrigin().x();
  m(1, 3) = t.getOrigin().y();
  m(2, 3) = t.getOrigin().z();
  return m;
}

// Douglas-Peucker simplification of an open polyline, keeping points farther than tol from the chord.
void simplify(const std::vector<Vec2d>& in, size_t a, size_t b, double tol, std::vector<char>& keep) {
  if (b <= a + 1) return;
  const Vec2d d = in[b] - in[a];
  const double len = d.norm();
  size_t far = a;
  double best = -1.0;
  for (size_t i = a + 1; i < b; ++i) {
    const Vec2d q = in[i] - in[a];
    const double dist = len > 0.0 ? std::abs(d.x() * q.y() - d.y() * q.x()) / len : q.norm();
    if (dist > best) {
      best = dist;
      far = i;
    }
  }
  if (best > tol) {
    keep[far] = 1;
    simplify(in, a, far, tol, keep);
    simplify(in, far, b, tol, keep);
  }
}

std::vector<Vec2d> simplifiedProfile(const std::vector<Vec2f>& profile, double tolerance) {
  if (profile.size() < 3) fail("collision shape", "needs a profile of >= 3 points");
  std::vector<Vec2d> full;
  for (const Vec2f& p : profile) full.push_back(p.cast<double>());
  std::vector<char> keep(full.size(), 0);
  keep.front() = keep.back() = 1;
  simplify(full, 0, full.size() - 1, tolerance, keep);
  std::vector<Vec2d> poly;
  for (size_t i = 0; i < full.size(); ++i)
    if (keep[i]) poly.push_back(full[i]);
  if (poly.front().x() == 0.0 && poly.back().x() == 0.0 && (poly.front() - poly.back()).norm() < 1e-12) poly.pop_back();
  return poly;
}

}  // namespace

std::vector<std::array<Vec2d, 3>> profileTriangles(const std::vector<Vec2f>& profile, double tolerance) {
  std::vector<Vec2d> poly = simplifiedProfile(profile, tolerance);
  std::vector<std::array<Vec2d, 3>> out;
  for (const auto& t : triangulate(poly)) out.push_back({poly[t[0]], poly[t[1]], poly[t[2]]});
  return out;
}

std::vector<ConvexPiece> latheCollisionPieces(const std::vector<Vec2f>& profile, int sectors, double tolerance) {
  if (profile.size() < 3 || sectors < 3) fail("collision shape", "needs a profile of >= 3 points and >= 3 sectors");
  const std::vector<Vec2d> poly = simplifiedProfile(profile, tolerance);
  const auto tris = triangulate(poly);
  std::vector<ConvexPiece> pieces;
  // A triangle with an edge on the axis revolves into a cone frustum, which is convex: it becomes
  // one piece instead of `sectors` wedges that all meet on the axis (those would make every
  // contact at a floor or foot test sectors^2 piece pairs). Other triangles are swept per sector.
  std::vector<std::array<int, 3>> wedged;
  for (const auto& t : tris) {
    int onAxis = 0;
    for (int k : t) onAxis += poly[k].x() == 0.0;
    const auto& a = poly[t[0]];
    const auto& b = poly[t[1]];
    const auto& c = poly[t[2]];
    // Whole revolution is exact (convex) when the triangle has an edge on the axis: a cone frustum.
    const bool edgeOnAxis = onAxis >= 2;
    if (!edgeOnAxis) {
      wedged.push_back(t);
      continue;
    }
    ConvexPiece piece;
    for (const Vec2d* p : {&a, &b, &c})
      for (int s = 0; s < (p->x() > 0.0 ? sectors : 1); ++s) {
        const double phi = 2.0 * std::numbers::pi * s / sectors;
        piece.points.emplace_back(p->x() * std::sin(phi), p->y(), p->x() * std::cos(phi));
      }
    pieces.push_back(std::move(piece));
  }
  for (int s = 0; s < sectors; ++s) {
    const double a0 = 2.0 * std::numbers::pi * s / sectors, a1 = 2.0 * std::numbers::pi * (s + 1) / sectors;
    for (const auto& t : wedged) {
      ConvexPiece piece;
      for (int k : t) {
        const Vec2d& p = poly[k];
        // Same angular convention as makeLathe: (r sin(phi), y, r cos(phi)).
        piece.points.emplace_back(p.x() * std::sin(a0), p.y(), p.x() * std::cos(a0));
        if (p.x() > 0.0) piece.points.emplace_back(p.x() * std::sin(a1), p.y(), p.x() * std::cos(a1));
      }
      pieces.push_back(std::move(piece));
    }
  }
  return pieces;
}

DropResult simulateDrop(const std::vector<DropBody>& bodies, const DropSettings& settings) {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81, 0));

  // Static support: a 10 m wide, 1 m thick box whose top face is y = supportTopY.
  btBoxShape supportShape(btVector3(5.0, 0.5, 5.0));
  supportShape.setMargin(0.0);
  btRigidBody::btRigidBodyConstructionInfo supportInfo(0.0, nullptr, &supportShape);
  supportInfo.m_startWorldTransform.setIdentity();
  supportInfo.m_startWorldTransform.setOrigin(btVector3(0, settings.supportTopY - 0.5, 0));
  supportInfo.m_friction = settings.friction;
  supportInfo.m_restitution = settings.restitution;
  btRigidBody support(supportInfo);
  world.addRigidBody(&support);

  // Margins: Bullet inflates convex shapes by their margin; 0.1 mm keeps contacts robust while
  // staying well inside the 1 mm interpenetration budget.
  const double margin = 1e-4;
  std::vector<std::unique_ptr<btConvexHullShape>> hulls;
  std::vector<std::unique_ptr<btCompoundShape>> compounds;
  std::vector<std::unique_ptr<btRigidBody>> rigid;
  std::vector<btTransform> principals;
  for (const DropBody& b : bodies) {
    auto compound = std::make_unique<btCompoundShape>(true, 0);
    std::vector<btScalar> masses;
    double totalVolume = 0.0;
    const std::vector<ConvexPiece> pieces =
        b.pieces.empty() ? latheCollisionPieces(b.profile, b.sectors > 0 ? b.sectors : settings.sectors, settings.profileTolerance) : b.pieces;
    for (const ConvexPiece& piece : pieces) {
      auto hull = std::make_unique<btConvexHullShape>();
      for (const Vec3d& p : piece.points) hull->addPoint(btVector3(p.x(), p.y(), p.z()), false);
      // Margin first: recalcLocalAabb caches the AABB grown by the margin of the moment, and
      // Bullet's default (0.04 m) left there grew every piece's box by 4 cm a side, so pieces of
      // bodies 8 cm apart counted as overlapping pairs (each a manifold and a GJK run per step).
      hull->setMargin(margin);
      hull->recalcLocalAabb();
      // The piece's share of the body's mass is by its axis-aligned bounding-box volume, a proxy
      // for its true volume: a lathe's pieces are wall segments of similar shape, so the proxy
      // keeps the mass distribution (the centre of mass and inertia Bullet derives below) close
      // to the glass's while costing no hull volume integration.
      Vec3d lo = piece.points.front(), hi = lo;
      for (const Vec3d& p : piece.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const double v = std::max(1e-12, (hi - lo).prod());
      masses.push_back(btScalar(v));
      totalVolume += v;
      btTransform identity;
      identity.setIdentity();
      compound->addChildShape(identity, hull.get());
      hulls.push_back(std::move(hull));
    }
    for (btScalar& m : masses) m = btScalar(b.mass * m / totalVolume);
    // Put the body frame at the centre of mass with principal axes; children move the other way.
    btTransform principal;
    btVector3 inertia;
    compound->calculatePrincipalAxisTransform(masses.data(), principal, inertia);
    const btTransform inv = principal.inverse();
    for (int i = 0; i < compound->getNumChildShapes(); ++i) compound->updateChildTransform(i, inv * compound->getChildTransform(i), false);
    compound->recalculateLocalAabb();
    btRigidBody::btRigidBodyConstructionInfo info(b.mass, nullptr, compound.get(), inertia);
    info.m_startWorldTransform = toBt(b.worldFromObject) * principal;
    info.m_friction = settings.friction;
    info.m_restitution = settings.restitution;
    auto body = std::make_unique<btRigidBody>(info);
    body->setLinearVelocity(btVector3(b.linearVelocity.x(), b.linearVelocity.y(), b.linearVelocity.z()));
    body->setAngularVelocity(btVector3(b.angularVelocity.x(), b.angularVelocity.y(), b.angularVelocity.z()));
    // Thin walls (1.5-3 mm) against falls of a few m/s: continuous collision detection.
    body->setCcdMotionThreshold(0.001);
    body->setCcdSweptSphereRadius(0.0008);
    body->setSleepingThresholds(btScalar(settings.restSpeed), btScalar(settings.restAngularSpeed));
    // Air drag and rolling resistance, small enough not to change a fall visibly, let rolling
    // bodies (bottles and cylinders on their side) come to rest instead of rocking for seconds.
    body->setDamping(btScalar(settings.linearDamping), btScalar(settings.angularDamping));
    body->setRollingFriction(btScalar(settings.rollingFriction));
    body->setSpinningFriction(btScalar(settings.rollingFriction));
    world.addRigidBody(body.get());
    principals.push_back(principal);
    compounds.push_back(std::move(compound));
    rigid.push_back(std::move(body));
  }

  auto poses = [&] {
    std::vector<Mat4d> out;
    for (size_t i = 0; i < rigid.size(); ++i) out.push_back(fromBt(rigid[i]->getWorldTransform() * principals[i].inverse()));
    return out;
  };
  DropResult result;
  int calm = 0;
  for (int step = 1; step <= settings.maxSteps; ++step) {
    world.stepSimulation(btScalar(settings.timeStep), 0, btScalar(settings.timeStep));  // exactly one fixed substep
    result.steps = step;
    result.contactPairSteps += dispatcher.getNumManifolds();
    if (result.contactPairSteps > settings.maxContactPairSteps) {
      result.overBudget = true;  // finalPoses are those after this step
      break;
    }
    if (settings.captureEvery > 0 && step % settings.captureEvery == 0) result.captured.push_back(poses());
    bool still = true;
    for (const auto& body : rigid)
      if (body->getLinearVelocity().length() > settings.restSpeed || body->getAngularVelocity().length() > settings.restAngularSpeed)
        still = false;
    calm = still ? calm + 1 : 0;
    if (calm >= settings.restSteps) {
      result.settled = true;
      break;
    }
  }
  result.finalPoses = poses();
  for (const auto& body : rigid) world.removeRigidBody(body.get());
  world.removeRigidBody(&support);
  return result;
}

}  // namespace prolit
