#pragma once
// Importers that turn files into SceneDesc parts. All throw prolit::Error whose message starts
// with the file path and names the problem (missing file or buffer, malformed data, index out of
// range, NaN/Inf, empty mesh). Nothing is written anywhere; they are pure readers.
#include <prolit/scenes/scene_desc.h>

#include <string>

namespace prolit {

struct GltfImportOptions {
  /// KHR_lights_punctual intensities: the spec says candela (lm/sr) for point/spot and lux for
  /// directional; Blender's exporter in "COMPAT" mode writes W/sr (and W/m^2). true = treat the
  /// number as radiometric (W/sr, W/m^2) as Blender does; false = divide by 683 lm/W.
  bool radiometricLightUnits = true;
};

/// Appends the meshes (one MeshData per primitive), textures, materials, objects (one per mesh
/// node primitive, worldFromObject = worldFromFile * node world matrix), KHR_lights_punctual
/// lights and cameras (converted to the OpenCV frame) of a glTF 2.0 file (.gltf or .glb).
/// Materials: KHR_materials_transmission > 0 -> Dielectric with KHR_materials_ior (absent: 1.5),
/// KHR_materials_volume (thicknessFactor 0 -> thin walled; attenuationColor/Distance),
/// KHR_materials_specular; else emissive -> Emitter; else metallic >= 0.5 -> Conductor; else Diffuse
/// (metallic 0, roughness 1, specular 0 renders as Lambertian).
void importGltf(const std::string& path, SceneDesc& scene, const Mat4f& worldFromFile,
                const GltfImportOptions& options = {});

/// Loads every mesh of a file through assimp (OBJ, PLY, STL, FBX, DAE, ...) and merges them, with
/// node transforms applied, into one mesh in the file's frame. Triangulates; keeps normals and
/// the first UV set when present.
MeshData loadMeshFile(const std::string& path);
/// PLY and STL files are checked against their own headers before assimp reads them: element and
/// list counts of ASCII and binary PLY must be all there, a binary STL must have 84 + 50 n bytes, an
/// ASCII STL must close every facet and the solid. Throws prolit::Error naming the file; other
/// formats pass unchecked. loadMeshFile calls it.
void checkMeshFileStructure(const std::string& path);

struct MeshReport {
  size_t openEdges = 0;       ///< edges used by exactly one triangle
  size_t nonManifoldEdges = 0;  ///< edges used by more than two triangles
  size_t degenerateTriangles = 0;
};

/// Throws prolit::Error (naming mesh.source) for an empty mesh, an index count not divisible by
/// 3, indices out of range, NaN/Inf positions/normals/uvs, or attribute arrays of the wrong size.
/// The cheap part of validateMesh: O(n), no edge analysis. Enough before handing buffers to Embree.
void checkMeshStructure(const MeshData& mesh);

/// checkMeshStructure, then edge statistics: throws prolit::Error (naming mesh.source) for an empty mesh, an index count not divisible by
/// 3, indices out of range, NaN/Inf positions/normals/uvs, or attribute arrays of the wrong size.
/// Returns edge statistics for the caller to warn about (e.g. open dielectric meshes).
MeshReport validateMesh(const MeshData& mesh);

/// Reads an image through OpenImageIO into linear RGB floats (row 0 = top). 8-bit data is
/// decoded from sRGB when `srgb` is true; float formats (EXR, HDR) are taken as linear.
TextureData loadTexture(const std::string& path, bool srgb);

}  // namespace prolit
