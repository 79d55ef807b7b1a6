#include <prolit/core/error.h>
#include <prolit/scenes/import.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace prolit {
namespace {

constexpr size_t kNone = static_cast<size_t>(-1);

/// Index of the first element with a NaN/Inf component, or kNone.
template <typename Vec>
size_t firstNonFinite(const std::vector<Vec>& v) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!v[i].allFinite()) return i;
  return kNone;
}

}  // namespace

void checkMeshStructure(const MeshData& mesh) {
  const std::string& where = mesh.source.empty() ? mesh.name : mesh.source;
  const size_t n = mesh.positions.size();
  if (n == 0 || mesh.indices.empty()) fail(where, "mesh is empty ({} vertices, {} indices)", n, mesh.indices.size());
  if (mesh.indices.size() % 3 != 0)
    fail(where, "index count {} is not a multiple of 3", mesh.indices.size());
  if (!mesh.normals.empty() && mesh.normals.size() != n)
    fail(where, "{} normals for {} vertices", mesh.normals.size(), n);
  if (!mesh.uvs.empty() && mesh.uvs.size() != n) fail(where, "{} uvs for {} vertices", mesh.uvs.size(), n);
  for (uint32_t index : mesh.indices)
    if (index >= n) fail(where, "index {} out of range ({} vertices)", index, n);
  if (const size_t bad = firstNonFinite(mesh.positions); bad != kNone)
    fail(where, "vertex {} has a NaN/Inf position ({}, {}, {})", bad, mesh.positions[bad].x(), mesh.positions[bad].y(),
         mesh.positions[bad].z());
  if (const size_t bad = firstNonFinite(mesh.normals); bad != kNone) fail(where, "vertex {} has a NaN/Inf normal", bad);
  if (const size_t bad = firstNonFinite(mesh.uvs); bad != kNone) fail(where, "vertex {} has a NaN/Inf uv", bad);
}

namespace {

/// Maps every vertex to the first vertex with the same position bits, so that seams where
/// normals or uvs are split do not count as open edges. -0 and +0 are treated as equal.
std::vector<uint32_t> weldedIds(const std::vector<Vec3f>& positions) {
  struct Key {
    uint32_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
      h ^= (h >> 29) + k.y * 0xBF58476D1CE4E5B9ull;
      h ^= (h >> 31) + k.z * 0x94D049BB133111EBull;
      return static_cast<size_t>(h ^ (h >> 32));
    }
  };
  auto bits = [](float f) { return std::bit_cast<uint32_t>(f + 0.0f); };  // f + 0 turns -0 into +0
  std::unordered_map<Key, uint32_t, KeyHash> first;
  first.reserve(positions.size());
  std::vector<uint32_t> ids(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    const Vec3f& p = positions[i];
    ids[i] = first.try_emplace(Key{bits(p.x()), bits(p.y()), bits(p.z())}, static_cast<uint32_t>(i)).first->second;
  }
  return ids;
}

/// Zero-area test without a tolerance: evaluated in double, the cross product of float edge
/// vectors vanishes only for coincident or (to double precision) collinear points, so thin but
/// valid slivers are not reported.
bool zeroArea(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3d e1 = b.cast<double>() - a.cast<double>(), e2 = c.cast<double>() - a.cast<double>();
  return e1.cross(e2).squaredNorm() == 0.0;
}

}  // namespace

MeshReport validateMesh(const MeshData& mesh) {
  checkMeshStructure(mesh);
  const std::vector<uint32_t> ids = weldedIds(mesh.positions);
  MeshReport report;
  std::vector<uint64_t> edges;
  edges.reserve(mesh.indices.size());
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const uint32_t* tri = &mesh.indices[3 * t];
    if (zeroArea(mesh.positions[tri[0]], mesh.positions[tri[1]], mesh.positions[tri[2]])) ++report.degenerateTriangles;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = ids[tri[k]], b = ids[tri[(k + 1) % 3]];
      if (a == b) continue;  // collapsed edge of a degenerate triangle
      edges.push_back((uint64_t(std::min(a, b)) << 32) | std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i + 1;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) ++report.openEdges;
    if (j - i > 2) ++report.nonManifoldEdges;
    i = j;
  }
  return report;
}

}  // namespace prolit
