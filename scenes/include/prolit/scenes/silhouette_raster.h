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
// of the front-facing triangles sum to a chain whose winding number at a point is the number of
// front faces covering it (all wind the same way), so filling where it is non-zero (scanlines at
// pixel centres) sets the same pixels as filling every front triangle, except centres on, or
// within rounding of, an edge (measure zero), whatever the mesh. Sides that cancel (shared by two
// front faces, seams welded) are dropped, which is where the speed comes from: only the outline is
// scanned. The particle filter's hot loop. With a vertex behind the near limit it falls back to
// the triangles.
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

/// The undirected edges of a triangle mesh, for the outline fill. Vertices at bitwise-equal
/// positions are welded to the first of them; edge e joins the representatives vertices[2e] <=
/// vertices[2e + 1] (equal for a side welded to a point); side k of triangle t (corner k to corner
/// k + 1) is edge sides[3t + k] >> 1, run from the lower vertex to the higher when its low bit is 0.
/// Valid only for the vertices and indices it was compiled from (checked: their counts).
struct MeshEdges {
  std::vector<uint32_t> vertices;
  std::vector<uint32_t> sides;
  size_t vertexCount = 0;  ///< of the mesh compiled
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
  const MeshEdges* edges = nullptr;   ///< compileMeshEdges(vertices, indices), for a closed mesh's outline fill (optional)
};

/// Sets `mask[y * width + x] = value` at every pixel centre the silhouette of `mesh` at
/// `cameraFromObject` (rigid, metres) seen through `K` covers; other pixels are left as they are.
/// Returns bounds that contain every pixel set (the triangle fill: the visited triangles' pixel
/// boxes; the outline fill: the outline's rows in the image and its x extent), clipped to the image.
PixelBounds rasteriseSilhouette(const RasterMesh& mesh, const Mat4d& cameraFromObject, const Mat3d& K, int width, int height, uint8_t* mask,
                                uint8_t value = 1);

}  // namespace prolit
