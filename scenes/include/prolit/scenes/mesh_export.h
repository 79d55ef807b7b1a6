#pragma once
// Writers for meshes and point clouds. Units are whatever the mesh holds (prolit: metres). Every
// writer writes to a temporary file and renames it into place, so a failure never leaves a partial
// file; errors throw prolit::Error naming the path.
#include <prolit/scenes/scene_desc.h>

#include <cstdint>
#include <string>
#include <vector>

namespace prolit {

struct OrientedPoint {
  Vec3f position;
  Vec3f normal;
};

/// Binary little-endian PLY: vertex (x, y, z[, nx, ny, nz]) float, face list (uchar, int); `units`
/// names the length unit of the coordinates in the header comment ("comment prolit mesh, UNITS").
void writePly(const std::string& path, const MeshData& mesh, const std::string& units = "metres");
/// Binary little-endian PLY point cloud with normals (no faces).
void writePointCloudPly(const std::string& path, const std::vector<OrientedPoint>& points);
/// Binary glTF 2.0 with one node and one mesh. `material.type` Dielectric writes
/// KHR_materials_transmission (1), KHR_materials_ior and KHR_materials_volume (thicknessFactor =
/// `thickness` metres; attenuation when finite); other types write a plain PBR material.
void writeGlb(const std::string& path, const MeshData& mesh, const MaterialDesc& material, float thickness);

/// `count` points uniformly distributed over the mesh surface (area-weighted triangle choice,
/// uniform barycentrics), with the geometric normal of their triangle. Deterministic in `seed`.
std::vector<OrientedPoint> samplePointCloud(const MeshData& mesh, int count, uint64_t seed);

}  // namespace prolit
