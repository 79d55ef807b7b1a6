#pragma once
// The one object raster: the silhouette of a posed triangle mesh, without occluders. Used by the
// exporters (BOP masks and px_count_all, NDDS visibility: bop_toolkit's definition, the object
// alone) and by the estimator's particle filter (estimator-spec 6.3).
//
// The mesh is projected with the view's intrinsics and its triangles filled by edge functions at
// pixel centres (OpenCV convention: integer (u, v) is a pixel centre), without a z-buffer, because
// only the union silhouette matters; this fills the interior of see-through objects, as the
// instance labels do. Triangles with a vertex at z <= 1 mm are skipped (behind or at the camera).
// For a closed mesh only one facing is drawn (it alone covers the whole silhouette); an open mesh
// draws both. The mesh is compiled once (it is only read); re-posing costs one vertex transform.
//
// A closed mesh with its edges compiled (MeshEdges) is filled from its outline instead: the sides
// of the front-facing triangles that no other front-facing triangle cancels form closed loops whose
// winding number at a point is the number of front faces covering it, so filling where it is
// non-zero (scanlines at pixel centres) sets the same pixels as filling every front triangle,
// except centres lying exactly on the outline (measure zero), at a fraction of the cost: the
// particle filter's hot loop. With a vertex behind the near limit it falls back to the triangles.
// Thread safety: pure; scratch buffers are thread-local.
#include <prolit/core/math.h>

#include <cstdint>
#include <span>
#include <vector>

namespace prolit {

/// Inclusive pixel bounds; empty when x1 < x0.
struct PixelBounds {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

/// The undirected edges of a triangle mesh, for the outline fill. Edge e joins vertices
/// vertices[2e] < vertices[2e + 1]; side k of triangle t (corner k to corner k + 1) is edge
/// sides[3t + k] >> 1, run from the lower vertex to the higher when its low bit is 0.
struct MeshEdges {
  std::vector<uint32_t> vertices;
  std::vector<uint32_t> sides;
};
/// Compiles the edges of the triangles `indices` (3 per triangle) over `vertices`, welding vertices
/// at bitwise-equal positions; any triangle soup is accepted. Throws prolit::Error on an index
/// beyond the vertices.
MeshEdges compileMeshEdges(std::span<const Vec3f> vertices, std::span<const uint32_t> indices);

/// A triangle mesh in its object frame (metres), viewed for rasterising: spans into data the caller owns.
struct RasterMesh {
  std::span<const Vec3f> vertices;
  std::span<const uint32_t> indices;  ///< 3 per triangle, each < vertices.size()
  bool closed = false;                ///< a closed shell: one facing suffices
  const MeshEdges* edges = nullptr;   ///< compileMeshEdges(indices), for a closed mesh's outline fill (optional)
};

/// Sets `mask[y * width + x] = value` at every pixel centre the silhouette of `mesh` at
/// `cameraFromObject` (rigid, metres) seen through `K` covers; other pixels are left as they are.
/// Returns the bounds of the triangles' pixel boxes that were visited (a superset of what was set).
PixelBounds rasteriseSilhouette(const RasterMesh& mesh, const Mat4d& cameraFromObject, const Mat3d& K, int width, int height, uint8_t* mask,
                                uint8_t value = 1);

}  // namespace prolit
