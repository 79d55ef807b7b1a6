#pragma once
// Procedural meshes. All are in metres, in their object frame with +y up, closed ones are
// watertight and outward-oriented (counter-clockwise seen from outside).
#include <prolit/scenes/scene_desc.h>

#include <vector>

namespace prolit {

/// Surface of revolution about the +y axis. `profile` is a polyline of (radius, height) points;
/// points with radius 0 lie on the axis and become a single pole vertex. A profile that starts
/// and ends on the axis gives a closed solid. Vertices where the profile turns by more than
/// `creaseDeg` are split so the shading normal stays sharp there. The winding is chosen so that
/// the enclosed volume is positive (outward normals). Throws prolit::Error for fewer than 2 points,
/// negative radii or fewer than 3 segments.
MeshData makeLathe(const std::vector<Vec2f>& profile, int segments, float creaseDeg = 40.0f);

/// Axis-aligned box centred at the origin, with per-face normals and UVs in [0,1].
MeshData makeBox(const Vec3f& size);
/// UV sphere of `radius`, `rings` >= 2 latitude bands, smooth normals.
MeshData makeSphere(float radius, int rings = 48);
/// Quad in the xz-plane (normal +y) of size (sx, sz) centred at the origin; UVs span [0, uvRepeat].
MeshData makeQuad(const Vec2f& size, float uvRepeat = 1.0f);

/// Signed volume enclosed by a closed mesh (divergence theorem); positive when outward-oriented.
double signedVolume(const MeshData& mesh);

}  // namespace prolit
