#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/io/files.h>
#include <prolit/scenes/mesh_export.h>
#include <prolit/scenes/mesh_measure.h>

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace prolit {
namespace {

namespace fs = std::filesystem;

// Writes `bytes` to `path` (creating its folder) through prolit::io's atomic writer.
void writeAtomically(const std::string& path, const std::string& bytes) {
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    if (ec) fail(path, "cannot create folder: {}", ec.message());
  }
  io::writeFileAtomic(target, bytes);
}

template <typename T>
void put(std::string& out, const T& v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // x86-64 is little-endian, as the PLY header says
  out.append(b, sizeof(T));
}

}  // namespace

void writePly(const std::string& path, const MeshData& mesh, const std::string& units) {
  const bool normals = mesh.normals.size() == mesh.positions.size();
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment prolit mesh, " + units + "\n";
  out += "element vertex " + std::to_string(mesh.positions.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  out += "element face " + std::to_string(mesh.triangleCount()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int c = 0; c < 3; ++c) put(out, mesh.positions[i][c]);
    if (normals)
      for (int c = 0; c < 3; ++c) put(out, mesh.normals[i][c]);
  }
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    put(out, uint8_t(3));
    for (int c = 0; c < 3; ++c) put(out, int32_t(mesh.indices[3 * t + c]));
  }
  writeAtomically(path, out);
}

void writePointCloudPly(const std::string& path, const std::vector<OrientedPoint>& points) {
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment prolit point cloud, metres\n";
  out += "element vertex " + std::to_string(points.size()) +
         "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n";
  for (const OrientedPoint& p : points) {
    for (int c = 0; c < 3; ++c) put(out, p.position[c]);
    for (int c = 0; c < 3; ++c) put(out, p.normal[c]);
  }
  writeAtomically(path, out);
}

void writeGlb(const std::string& path, const MeshData& mesh, const MaterialDesc& material, float thickness) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "prolit";
  tinygltf::Buffer buffer;
  auto append = [&](const void* data, size_t bytes) {
    const size_t offset = buffer.data.size();
    buffer.data.resize(offset + bytes);
    std::memcpy(buffer.data.data() + offset, data, bytes);
    while (buffer.data.size() % 4) buffer.data.push_back(0);
    return offset;
  };
  const Eigen::AlignedBox3f box = pointBounds(mesh.positions);
  const Vec3f lo = box.min(), hi = box.max();
  auto addView = [&](size_t offset, size_t bytes, int target) {
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = offset;
    v.byteLength = bytes;
    v.target = target;
    model.bufferViews.push_back(v);
    return int(model.bufferViews.size()) - 1;
  };
  auto addAccessor = [&](int view, int componentType, size_t count, int type) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.componentType = componentType;
    a.count = count;
    a.type = type;
    model.accessors.push_back(a);
    return int(model.accessors.size()) - 1;
  };
  const size_t posBytes = mesh.positions.size() * sizeof(Vec3f);
  const int posAcc = addAccessor(addView(append(mesh.positions.data(), posBytes), posBytes, TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, mesh.positions.size(), TINYGLTF_TYPE_VEC3);
  model.accessors[posAcc].minValues = {lo.x(), lo.y(), lo.z()};
  model.accessors[posAcc].maxValues = {hi.x(), hi.y(), hi.z()};
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.attributes["POSITION"] = posAcc;
  if (mesh.normals.size() == mesh.positions.size()) {
    const size_t bytes = mesh.normals.size() * sizeof(Vec3f);
    prim.attributes["NORMAL"] = addAccessor(addView(append(mesh.normals.data(), bytes), bytes, TINYGLTF_TARGET_ARRAY_BUFFER),
                                            TINYGLTF_COMPONENT_TYPE_FLOAT, mesh.normals.size(), TINYGLTF_TYPE_VEC3);
  }
  const size_t idxBytes = mesh.indices.size() * sizeof(uint32_t);
  prim.indices = addAccessor(addView(append(mesh.indices.data(), idxBytes), idxBytes, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, mesh.indices.size(), TINYGLTF_TYPE_SCALAR);
  model.buffers.push_back(buffer);

  tinygltf::Material m;
  m.name = material.name;
  m.pbrMetallicRoughness.baseColorFactor = {material.baseColor.x(), material.baseColor.y(), material.baseColor.z(), 1.0};
  m.pbrMetallicRoughness.metallicFactor = material.type == MaterialType::Conductor ? 1.0 : 0.0;
  m.pbrMetallicRoughness.roughnessFactor = material.type == MaterialType::Diffuse ? 1.0 : material.roughness;
  if (material.type == MaterialType::Dielectric) {
    m.pbrMetallicRoughness.baseColorFactor = {1.0, 1.0, 1.0, 1.0};
    m.extensions["KHR_materials_transmission"] = tinygltf::Value(tinygltf::Value::Object{{"transmissionFactor", tinygltf::Value(1.0)}});
    m.extensions["KHR_materials_ior"] = tinygltf::Value(tinygltf::Value::Object{{"ior", tinygltf::Value(double(material.ior))}});
    tinygltf::Value::Object volume{{"thicknessFactor", tinygltf::Value(double(thickness))}};
    if (std::isfinite(material.attenuationDistance)) {
      volume["attenuationDistance"] = tinygltf::Value(double(material.attenuationDistance));
      volume["attenuationColor"] = tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(double(material.attenuationColor.x())),
                                                                           tinygltf::Value(double(material.attenuationColor.y())),
                                                                           tinygltf::Value(double(material.attenuationColor.z()))});
    }
    m.extensions["KHR_materials_volume"] = tinygltf::Value(volume);
    model.extensionsUsed = {"KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume"};
  }
  model.materials.push_back(m);
  prim.material = 0;
  tinygltf::Mesh gm;
  gm.name = mesh.name;
  gm.primitives.push_back(prim);
  model.meshes.push_back(gm);
  tinygltf::Node node;
  node.name = mesh.name;
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  std::ostringstream bytes;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, bytes, false, true)) fail(path, "glTF serialisation failed");
  writeAtomically(path, bytes.str());
}

std::vector<OrientedPoint> samplePointCloud(const MeshData& mesh, int count, uint64_t seed) {
  const size_t n = mesh.triangleCount();
  if (n == 0 || count <= 0) return {};
  std::vector<double> cdf(n + 1, 0.0);
  for (size_t t = 0; t < n; ++t) {
    const Vec3d a = mesh.positions[mesh.indices[3 * t]].cast<double>(), b = mesh.positions[mesh.indices[3 * t + 1]].cast<double>(),
                c = mesh.positions[mesh.indices[3 * t + 2]].cast<double>();
    cdf[t + 1] = cdf[t] + 0.5 * (b - a).cross(c - a).norm();
  }
  Pcg32 rng(seed);
  std::vector<OrientedPoint> points;
  points.reserve(size_t(count));
  for (int i = 0; i < count; ++i) {
    const double u = double(rng.uniform()) * cdf[n];
    const size_t t = std::min(n - 1, size_t(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin()) - 1);
    float r1 = rng.uniform(), r2 = rng.uniform();
    if (r1 + r2 > 1.0f) {  // fold the square onto the triangle: uniform barycentrics
      r1 = 1.0f - r1;
      r2 = 1.0f - r2;
    }
    const Vec3f a = mesh.positions[mesh.indices[3 * t]], b = mesh.positions[mesh.indices[3 * t + 1]], c = mesh.positions[mesh.indices[3 * t + 2]];
    points.push_back({a + r1 * (b - a) + r2 * (c - a), (b - a).cross(c - a).normalized()});
  }
  return points;
}

}  // namespace prolit
