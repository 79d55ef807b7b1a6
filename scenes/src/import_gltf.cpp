// importGltf: tinygltf model -> SceneDesc parts (see import.h for the mapping).
//
// Frames: node matrices are composed in double; objects, lights and cameras are all placed by
// worldFromFile * nodeWorld so that they stay in one frame. UVs are copied unchanged: glTF puts
// the uv origin at the top-left of the image, which is our row-0-top texture convention.
// Accessors are read with explicit bounds checks instead of trusting the file, and every mesh
// goes through validateMesh, so bad indices and NaN/Inf data end as prolit::Error.
#include <prolit/core/color.h>
#include <prolit/core/error.h>
#include <prolit/scenes/import.h>

#include <fmt/format.h>
#include <tiny_gltf.h>

#include <Eigen/SVD>
#include <dlfcn.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace prolit {
namespace {

constexpr double kLumensPerWatt = 683.0;

void warn(const std::string& where, const std::string& problem) {
  fmt::print(stderr, "prolit: warning: {}: {}\n", where, problem);
}

/// Debian's libdraco (a dependency of assimp) exports its own, layout-incompatible build of the
/// tinygltf symbols. When it precedes libtinygltf in the executable's link order, our calls bind
/// to it and crash inside the loader, so refuse with a message that says how to fix the link.
void checkTinygltfBinding(const std::string& path) {
  static const std::string boundTo = [] {
    Dl_info info{};
    const bool found = dladdr(reinterpret_cast<void*>(&tinygltf::FileExists), &info) != 0 && info.dli_fname;
    return found ? std::string(info.dli_fname) : std::string();
  }();
  if (boundTo.find("libdraco") != std::string::npos)
    fail(path, "tinygltf symbols resolve to {}, not libtinygltf: link TinyGLTF::TinyGLTF before assimp::assimp", boundTo);
}

tinygltf::Model loadModel(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) fail(path, "file not found");
  checkTinygltfBinding(path);
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warning;
  // .glb files start with the magic "glTF"; JSON starts with '{' (after optional whitespace/BOM).
  char magic[4] = {};
  std::ifstream(path, std::ios::binary).read(magic, 4);
  const bool binary = std::memcmp(magic, "glTF", 4) == 0;
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warning, path)
                         : loader.LoadASCIIFromFile(&model, &err, &warning, path);
  auto trim = [](std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    return s;
  };
  // tinygltf can return true and still report an error (e.g. a missing required property).
  if (!ok || !err.empty()) fail(path, "cannot load glTF: {}", err.empty() ? "unknown error" : trim(err));
  if (!warning.empty()) warn(path, trim(warning));
  return model;
}

// ---------------------------------------------------------------------------------------------
// Extension values

const tinygltf::Value* extension(const tinygltf::ExtensionMap& extensions, const char* name) {
  const auto it = extensions.find(name);
  return it != extensions.end() && it->second.IsObject() ? &it->second : nullptr;
}

double number(const tinygltf::Value* object, const char* key, double fallback) {
  if (!object || !object->Has(key)) return fallback;
  const tinygltf::Value& v = object->Get(key);
  return v.IsNumber() ? v.GetNumberAsDouble() : fallback;
}

Rgb rgbOf(const std::vector<double>& v, const Rgb& fallback) {
  return v.size() >= 3 ? Rgb(float(v[0]), float(v[1]), float(v[2])) : fallback;
}

Rgb color(const tinygltf::Value* object, const char* key, const Rgb& fallback) {
  if (!object || !object->Has(key)) return fallback;
  const tinygltf::Value& v = object->Get(key);
  if (!v.IsArray() || v.ArrayLen() < 3) return fallback;
  Rgb c;
  for (int i = 0; i < 3; ++i) c[i] = float(v.Get(i).GetNumberAsDouble());
  return c;
}

// ---------------------------------------------------------------------------------------------
// Accessors

/// A bounds-checked window onto an accessor's elements.
struct AccessorView {
  const unsigned char* data = nullptr;  ///< first element
  size_t stride = 0;
  size_t count = 0;
  int componentType = 0;
  bool normalized = false;
};

const char* typeName(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown";
  }
}

AccessorView viewAccessor(const std::string& where, const tinygltf::Model& model, int index, int type,
                          const char* what) {
  if (index < 0 || size_t(index) >= model.accessors.size()) fail(where, "{} accessor {} does not exist", what, index);
  const tinygltf::Accessor& acc = model.accessors[size_t(index)];
  if (acc.sparse.isSparse) fail(where, "{} accessor {} is sparse (not supported)", what, index);
  if (acc.type != type)
    fail(where, "{} accessor {} has type {} (expected {})", what, index, typeName(acc.type), typeName(type));
  if (acc.bufferView < 0 || size_t(acc.bufferView) >= model.bufferViews.size())
    fail(where, "{} accessor {} has no valid bufferView", what, index);
  const tinygltf::BufferView& view = model.bufferViews[size_t(acc.bufferView)];
  if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size())
    fail(where, "bufferView {} references missing buffer {}", acc.bufferView, view.buffer);
  const tinygltf::Buffer& buffer = model.buffers[size_t(view.buffer)];
  const int componentSize = tinygltf::GetComponentSizeInBytes(uint32_t(acc.componentType));
  const int components = tinygltf::GetNumComponentsInType(uint32_t(acc.type));
  if (componentSize <= 0 || components <= 0)
    fail(where, "{} accessor {} has invalid component type {}", what, index, acc.componentType);
  const size_t elementSize = size_t(componentSize) * size_t(components);
  AccessorView out;
  out.stride = view.byteStride ? view.byteStride : elementSize;
  out.count = acc.count;
  out.componentType = acc.componentType;
  out.normalized = acc.normalized;
  if (out.stride < elementSize)
    fail(where, "{} accessor {}: byteStride {} is smaller than the element ({} bytes)", what, index, out.stride, elementSize);
  if (view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset)
    fail(where, "bufferView {} (offset {}, length {}) exceeds buffer {} ({} bytes)", acc.bufferView, view.byteOffset,
         view.byteLength, view.buffer, buffer.data.size());
  if (out.count > 0) {
    // Written to avoid overflow: offset + stride * (count - 1) + elementSize <= byteLength.
    const bool fits = acc.byteOffset <= view.byteLength && elementSize <= view.byteLength - acc.byteOffset &&
                      (out.count - 1) <= (view.byteLength - acc.byteOffset - elementSize) / out.stride;
    if (!fits)
      fail(where, "{} accessor {} ({} elements of {} bytes, stride {}, offset {}) exceeds bufferView {} ({} bytes)", what,
           index, out.count, elementSize, out.stride, acc.byteOffset, acc.bufferView, view.byteLength);
  }
  out.data = buffer.data.data() + view.byteOffset + acc.byteOffset;
  return out;
}

template <typename T>
T load(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // glTF data is little-endian and need not be aligned
  return v;
}

std::vector<Vec3f> readVec3(const std::string& where, const tinygltf::Model& model, int index, const char* what) {
  const AccessorView v = viewAccessor(where, model, index, TINYGLTF_TYPE_VEC3, what);
  if (v.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
    fail(where, "{} accessor {} must hold floats (component type {})", what, index, v.componentType);
  std::vector<Vec3f> out(v.count);
  for (size_t i = 0; i < v.count; ++i) {
    const unsigned char* p = v.data + i * v.stride;
    out[i] = Vec3f(load<float>(p), load<float>(p + 4), load<float>(p + 8));
  }
  return out;
}

std::vector<Vec2f> readUv(const std::string& where, const tinygltf::Model& model, int index) {
  const AccessorView v = viewAccessor(where, model, index, TINYGLTF_TYPE_VEC2, "TEXCOORD_0");
  std::vector<Vec2f> out(v.count);
  for (size_t i = 0; i < v.count; ++i) {
    const unsigned char* p = v.data + i * v.stride;
    switch (v.componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: out[i] = Vec2f(load<float>(p), load<float>(p + 4)); break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        if (!v.normalized) fail(where, "TEXCOORD_0 accessor {}: unsigned bytes must be normalized", index);
        out[i] = Vec2f(p[0] / 255.0f, p[1] / 255.0f);
        break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
        if (!v.normalized) fail(where, "TEXCOORD_0 accessor {}: unsigned shorts must be normalized", index);
        out[i] = Vec2f(load<uint16_t>(p) / 65535.0f, load<uint16_t>(p + 2) / 65535.0f);
        break;
      default: fail(where, "TEXCOORD_0 accessor {} has unsupported component type {}", index, v.componentType);
    }
  }
  return out;
}

std::vector<uint32_t> readIndices(const std::string& where, const tinygltf::Model& model, int index) {
  const AccessorView v = viewAccessor(where, model, index, TINYGLTF_TYPE_SCALAR, "indices");
  std::vector<uint32_t> out(v.count);
  for (size_t i = 0; i < v.count; ++i) {
    const unsigned char* p = v.data + i * v.stride;
    switch (v.componentType) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out[i] = p[0]; break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: out[i] = load<uint16_t>(p); break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: out[i] = load<uint32_t>(p); break;
      default: fail(where, "indices accessor {} has unsupported component type {}", index, v.componentType);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Import state

class GltfImporter {
 public:
  GltfImporter(const std::string& path, const tinygltf::Model& model, SceneDesc& scene, const Mat4f& worldFromFile,
               const GltfImportOptions& options)
      : path_(path), model_(model), scene_(scene), worldFromFile_(worldFromFile.cast<double>()), options_(options) {}

  void run();

 private:
  void visitNode(int index, const Mat4d& fileFromParent, int depth);
  void addMeshObjects(const tinygltf::Node& node, const Mat4d& fileFromNode);
  void addLight(const tinygltf::Node& node, int index, const Mat4d& fileFromNode);
  void addCamera(const tinygltf::Node& node, int index, const Mat4d& fileFromNode);
  int meshFor(int mesh, int primitive);  // -1: primitive skipped
  int materialFor(int material);
  int textureFor(int texture);
  MaterialDesc convertMaterial(const tinygltf::Material& m, const std::string& where);
  TextureData convertImage(int image);
  Mat4d localMatrix(const tinygltf::Node& node, int index) const;
  std::string nodeWhere(const tinygltf::Node& node, int index) const {
    return node.name.empty() ? fmt::format("{} node {}", path_, index) : fmt::format("{} node '{}'", path_, node.name);
  }

  const std::string& path_;
  const tinygltf::Model& model_;
  SceneDesc& scene_;
  Mat4d worldFromFile_;
  GltfImportOptions options_;
  std::vector<char> visited_;
  std::map<std::pair<int, int>, int> meshOf_;  ///< (glTF mesh, primitive) -> scene mesh; -1 = skipped
  std::map<int, int> materialOf_;              ///< glTF material (-1 = none) -> scene material
  std::map<int, int> textureOf_;               ///< glTF image -> scene texture
};

void GltfImporter::run() {
  visited_.assign(model_.nodes.size(), 0);
  std::vector<int> roots;
  if (model_.defaultScene >= 0) {
    if (size_t(model_.defaultScene) >= model_.scenes.size()) fail(path_, "default scene {} does not exist", model_.defaultScene);
    roots = model_.scenes[size_t(model_.defaultScene)].nodes;
  } else {
    // No default scene: every node that is nobody's child is a root.
    std::vector<char> isChild(model_.nodes.size(), 0);
    for (const tinygltf::Node& node : model_.nodes)
      for (int child : node.children)
        if (child >= 0 && size_t(child) < isChild.size()) isChild[size_t(child)] = 1;
    for (size_t i = 0; i < model_.nodes.size(); ++i)
      if (!isChild[i]) roots.push_back(int(i));
  }
  for (int root : roots) visitNode(root, Mat4d::Identity(), 0);
}

Mat4d GltfImporter::localMatrix(const tinygltf::Node& node, int index) const {
  const std::string where = nodeWhere(node, index);
  Mat4d m = Mat4d::Identity();
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) fail(where, "matrix has {} values (expected 16)", node.matrix.size());
    m = Eigen::Map<const Mat4d>(node.matrix.data());  // glTF matrices are column-major, like Eigen's
  } else {
    if (!node.translation.empty() && node.translation.size() != 3) fail(where, "translation must have 3 values");
    if (!node.rotation.empty() && node.rotation.size() != 4) fail(where, "rotation must have 4 values");
    if (!node.scale.empty() && node.scale.size() != 3) fail(where, "scale must have 3 values");
    Eigen::Affine3d trs = Eigen::Affine3d::Identity();
    if (!node.translation.empty()) trs.translate(Vec3d(node.translation[0], node.translation[1], node.translation[2]));
    if (!node.rotation.empty()) {
      // glTF stores (x, y, z, w); Eigen's constructor takes (w, x, y, z).
      Quatd q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
      if (!(q.norm() > 0.0)) fail(where, "rotation quaternion has zero length");
      trs.rotate(q.normalized());
    }
    if (!node.scale.empty()) trs.scale(Vec3d(node.scale[0], node.scale[1], node.scale[2]));
    m = trs.matrix();
  }
  if (!m.allFinite()) fail(where, "transform contains NaN/Inf");
  return m;
}

void GltfImporter::visitNode(int index, const Mat4d& fileFromParent, int depth) {
  if (index < 0 || size_t(index) >= model_.nodes.size()) fail(path_, "node {} does not exist", index);
  if (depth > 1024) fail(path_, "node hierarchy deeper than 1024 levels");
  // glTF node graphs are forests: a second visit means a cycle or a node with two parents.
  if (visited_[size_t(index)]) fail(path_, "node {} is reached twice (cycle or several parents)", index);
  visited_[size_t(index)] = 1;
  const tinygltf::Node& node = model_.nodes[size_t(index)];
  const Mat4d fileFromNode = fileFromParent * localMatrix(node, index);
  if (node.mesh >= 0) {
    if (size_t(node.mesh) >= model_.meshes.size()) fail(nodeWhere(node, index), "mesh {} does not exist", node.mesh);
    if (node.skin >= 0) warn(nodeWhere(node, index), "skinning is ignored; the mesh is imported in its bind pose");
    addMeshObjects(node, fileFromNode);
  }
  if (node.camera >= 0) {
    if (size_t(node.camera) >= model_.cameras.size()) fail(nodeWhere(node, index), "camera {} does not exist", node.camera);
    addCamera(node, index, fileFromNode);
  }
  if (extension(node.extensions, "KHR_lights_punctual")) addLight(node, index, fileFromNode);
  for (int child : node.children) visitNode(child, fileFromNode, depth + 1);
}

void GltfImporter::addMeshObjects(const tinygltf::Node& node, const Mat4d& fileFromNode) {
  const tinygltf::Mesh& mesh = model_.meshes[size_t(node.mesh)];
  const std::string base = !node.name.empty() ? node.name : !mesh.name.empty() ? mesh.name : fmt::format("mesh{}", node.mesh);
  const Mat4f worldFromObject = (worldFromFile_ * fileFromNode).cast<float>();
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const int sceneMesh = meshFor(node.mesh, int(p));
    if (sceneMesh < 0) continue;
    ObjectDesc object;
    object.name = mesh.primitives.size() == 1 ? base : fmt::format("{}.{}", base, p);
    object.mesh = sceneMesh;
    object.material = materialFor(mesh.primitives[p].material);
    object.worldFromObject = worldFromObject;
    scene_.objects.push_back(std::move(object));
  }
}

int GltfImporter::meshFor(int meshIndex, int primitiveIndex) {
  if (const auto it = meshOf_.find({meshIndex, primitiveIndex}); it != meshOf_.end()) return it->second;
  const tinygltf::Mesh& mesh = model_.meshes[size_t(meshIndex)];
  const tinygltf::Primitive& prim = mesh.primitives[size_t(primitiveIndex)];
  const std::string meshName = mesh.name.empty() ? fmt::format("mesh{}", meshIndex) : mesh.name;
  const std::string where = fmt::format("{} mesh '{}' primitive {}", path_, meshName, primitiveIndex);
  int& slot = meshOf_[{meshIndex, primitiveIndex}];
  slot = -1;
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;  // absent mode = triangles
  if (mode != TINYGLTF_MODE_TRIANGLES) {
    warn(where, fmt::format("primitive mode {} is not TRIANGLES (4); skipped", mode));
    return slot;
  }
  if (!prim.targets.empty()) warn(where, "morph targets are ignored");
  const auto attribute = [&](const char* name) {
    const auto it = prim.attributes.find(name);
    return it == prim.attributes.end() ? -1 : it->second;
  };
  MeshData data;
  data.name = mesh.primitives.size() == 1 ? meshName : fmt::format("{}.{}", meshName, primitiveIndex);
  data.source = where;
  const int position = attribute("POSITION");
  if (position < 0) fail(where, "has no POSITION attribute");
  data.positions = readVec3(where, model_, position, "POSITION");
  if (const int normal = attribute("NORMAL"); normal >= 0) data.normals = readVec3(where, model_, normal, "NORMAL");
  if (const int uv = attribute("TEXCOORD_0"); uv >= 0) data.uvs = readUv(where, model_, uv);
  if (prim.indices >= 0) {
    data.indices = readIndices(where, model_, prim.indices);
  } else {
    data.indices.resize(data.positions.size());
    for (size_t i = 0; i < data.indices.size(); ++i) data.indices[i] = uint32_t(i);
  }
  checkMeshStructure(data);  // throws for bad indices, NaN/Inf and attribute count mismatches
  slot = int(scene_.meshes.size());
  scene_.meshes.push_back(std::move(data));
  return slot;
}

int GltfImporter::materialFor(int material) {
  if (const auto it = materialOf_.find(material); it != materialOf_.end()) return it->second;
  MaterialDesc desc;
  if (material < 0) {
    // No material: a plain diffuse (MaterialDesc defaults) rather than glTF's default, which
    // is a rough white metal and would become a Conductor here.
    desc.name = "default";
  } else {
    if (size_t(material) >= model_.materials.size()) fail(path_, "material {} does not exist", material);
    const tinygltf::Material& m = model_.materials[size_t(material)];
    const std::string where = m.name.empty() ? fmt::format("{} material {}", path_, material)
                                             : fmt::format("{} material '{}'", path_, m.name);
    desc = convertMaterial(m, where);
  }
  const int index = int(scene_.materials.size());
  scene_.materials.push_back(std::move(desc));
  materialOf_[material] = index;
  return index;
}

MaterialDesc GltfImporter::convertMaterial(const tinygltf::Material& m, const std::string& where) {
  MaterialDesc d;
  d.name = m.name;
  const tinygltf::PbrMetallicRoughness& pbr = m.pbrMetallicRoughness;
  d.baseColor = rgbOf(pbr.baseColorFactor, Rgb(1.0f, 1.0f, 1.0f));
  const double transmission = number(extension(m.extensions, "KHR_materials_transmission"), "transmissionFactor", 0.0);
  const double emissiveStrength =
      number(extension(m.extensions, "KHR_materials_emissive_strength"), "emissiveStrength", 1.0);
  const Rgb emission = rgbOf(m.emissiveFactor, Rgb(0.0f, 0.0f, 0.0f)) * float(emissiveStrength);

  // Precedence as documented in import.h: transmission, emission, metallic, diffuse.
  if (transmission > 0.0) {
    d.type = MaterialType::Dielectric;
    d.ior = float(number(extension(m.extensions, "KHR_materials_ior"), "ior", 1.5));
    if (!(d.ior >= 1.0f) || !std::isfinite(d.ior)) fail(where, "ior {} must be a finite value >= 1", d.ior);
    // KHR_materials_volume: absent or thicknessFactor 0 means a thin-walled surface.
    const tinygltf::Value* volume = extension(m.extensions, "KHR_materials_volume");
    d.thinWalled = !(number(volume, "thicknessFactor", 0.0) > 0.0);
    d.attenuationColor = color(volume, "attenuationColor", Rgb(1.0f, 1.0f, 1.0f));
    d.attenuationDistance = float(number(volume, "attenuationDistance", std::numeric_limits<double>::infinity()));
    if (!(d.attenuationDistance > 0.0f)) fail(where, "attenuationDistance {} must be > 0", d.attenuationDistance);
    const tinygltf::Value* specular = extension(m.extensions, "KHR_materials_specular");
    d.specularFactor = float(number(specular, "specularFactor", 1.0));
    d.specularTint = color(specular, "specularColorFactor", Rgb(1.0f, 1.0f, 1.0f));
  } else if ((emission > 0.0f).any()) {
    // Emission before metallic: glTF's default metallicFactor is 1, so a lamp material that never
    // set it would otherwise become a mirror.
    d.type = MaterialType::Emitter;
    d.emission = emission;
    d.twoSidedEmission = m.doubleSided;
  } else if (pbr.metallicFactor >= 0.5) {
    d.type = MaterialType::Conductor;
    d.roughness = float(pbr.roughnessFactor);
  } else {
    d.type = MaterialType::Diffuse;
    if (pbr.baseColorTexture.index >= 0) {
      if (pbr.baseColorTexture.texCoord != 0)
        warn(where, fmt::format("baseColorTexture uses TEXCOORD_{}; only TEXCOORD_0 is imported", pbr.baseColorTexture.texCoord));
      d.baseColorTexture = textureFor(pbr.baseColorTexture.index);
    }
  }
  return d;
}

int GltfImporter::textureFor(int texture) {
  if (size_t(texture) >= model_.textures.size()) fail(path_, "texture {} does not exist", texture);
  const int image = model_.textures[size_t(texture)].source;
  if (image < 0 || size_t(image) >= model_.images.size()) fail(path_, "texture {} has no valid image source", texture);
  if (const auto it = textureOf_.find(image); it != textureOf_.end()) return it->second;
  const int index = int(scene_.textures.size());
  scene_.textures.push_back(convertImage(image));
  textureOf_[image] = index;
  return index;
}

/// "a%20b.png" -> "a b.png" (glTF URIs are percent-encoded).
std::string decodeUri(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

TextureData GltfImporter::convertImage(int imageIndex) {
  const tinygltf::Image& image = model_.images[size_t(imageIndex)];
  const bool external = !image.uri.empty() && image.uri.rfind("data:", 0) != 0;
  if (image.image.empty()) {
    // tinygltf only warns when an external image is missing or undecodable; loadTexture gives
    // the precise error (file not found, OIIO's message) for that file.
    if (external) return loadTexture((std::filesystem::path(path_).parent_path() / decodeUri(image.uri)).string(), true);
    fail(path_, "image {} could not be decoded", imageIndex);
  }
  const std::string where = external ? (std::filesystem::path(path_).parent_path() / decodeUri(image.uri)).string()
                                     : fmt::format("{} image {}", path_, imageIndex);
  const int bytesPerChannel = image.bits == 16 ? 2 : 1;
  if ((image.bits != 8 && image.bits != 16) || image.component < 1 || image.component > 4 || image.width < 1 ||
      image.height < 1)
    fail(where, "unsupported decoded image ({} x {}, {} channels, {} bits)", image.width, image.height, image.component,
         image.bits);
  const size_t pixels = size_t(image.width) * size_t(image.height);
  if (image.image.size() != pixels * size_t(image.component) * size_t(bytesPerChannel))
    fail(where, "decoded image holds {} bytes, expected {}", image.image.size(),
         pixels * size_t(image.component) * size_t(bytesPerChannel));

  float lut8[256];
  for (int i = 0; i < 256; ++i) lut8[i] = linearFromSrgb(float(i) / 255.0f);
  TextureData tex;
  tex.source = where;
  tex.width = image.width;
  tex.height = image.height;
  tex.rgb.resize(pixels * 3);
  for (size_t i = 0; i < pixels; ++i)
    for (int c = 0; c < 3; ++c) {
      // Grey (+ alpha) replicates channel 0; alpha is dropped.
      const size_t at = (i * size_t(image.component) + size_t(image.component >= 3 ? c : 0)) * size_t(bytesPerChannel);
      tex.rgb[i * 3 + size_t(c)] =
          bytesPerChannel == 1 ? lut8[image.image[at]] : linearFromSrgb(load<uint16_t>(&image.image[at]) / 65535.0f);
    }
  return tex;
}

void GltfImporter::addLight(const tinygltf::Node& node, int index, const Mat4d& fileFromNode) {
  const std::string where = nodeWhere(node, index);
  const tinygltf::Value& ext = *extension(node.extensions, "KHR_lights_punctual");
  const tinygltf::Value& lightRef = ext.Get("light");
  if (!lightRef.IsNumber()) fail(where, "KHR_lights_punctual has no light index");
  const int lightIndex = lightRef.GetNumberAsInt();
  if (lightIndex < 0 || size_t(lightIndex) >= model_.lights.size()) fail(where, "light {} does not exist", lightIndex);
  const tinygltf::Light& light = model_.lights[size_t(lightIndex)];

  LightDesc desc;
  desc.name = !node.name.empty()    ? node.name
              : !light.name.empty() ? light.name
                                    : fmt::format("light{}", lightIndex);
  if (light.type == "point") {
    desc.type = LightType::Point;
  } else if (light.type == "spot") {
    desc.type = LightType::Spot;
    desc.innerConeRad = float(light.spot.innerConeAngle);
    desc.outerConeRad = float(light.spot.outerConeAngle);
    if (!(desc.innerConeRad >= 0.0f && desc.innerConeRad < desc.outerConeRad && desc.outerConeRad <= 0.5f * kPi))
      fail(where, "spot cone angles must satisfy 0 <= inner < outer <= pi/2 (got {}, {})", desc.innerConeRad, desc.outerConeRad);
  } else if (light.type == "directional") {
    desc.type = LightType::Directional;
  } else {
    fail(where, "unknown light type '{}'", light.type);
  }
  const double scale = options_.radiometricLightUnits ? 1.0 : 1.0 / kLumensPerWatt;
  desc.intensity = rgbOf(light.color, Rgb(1.0f, 1.0f, 1.0f)) * float(light.intensity * scale);
  const Mat4d worldFromNode = worldFromFile_ * fileFromNode;
  desc.position = worldFromNode.topRightCorner<3, 1>().cast<float>();
  // glTF lights shine along the node's local -z.
  const Vec3d direction = worldFromNode.topLeftCorner<3, 3>() * Vec3d(0.0, 0.0, -1.0);
  if (!(direction.norm() > 0.0)) fail(where, "light node transform collapses its direction");
  desc.direction = direction.normalized().cast<float>();
  scene_.lights.push_back(std::move(desc));
}

void GltfImporter::addCamera(const tinygltf::Node& node, int index, const Mat4d& fileFromNode) {
  const tinygltf::Camera& camera = model_.cameras[size_t(node.camera)];
  const std::string name = !node.name.empty()     ? node.name
                           : !camera.name.empty() ? camera.name
                                                  : fmt::format("camera{}", index);
  if (camera.type != "perspective") {
    warn(nodeWhere(node, index), fmt::format("camera type '{}' is not supported; skipped", camera.type));
    return;
  }
  // Cameras are rigid: drop any scale/shear with the closest rotation (polar decomposition).
  Mat4d worldFromCamera = worldFromFile_ * fileFromNode;
  const Eigen::JacobiSVD<Mat3d> svd(worldFromCamera.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3d rotation = svd.matrixU() * svd.matrixV().transpose();
  if (rotation.determinant() < 0.0 || svd.singularValues().minCoeff() <= 0.0)
    fail(nodeWhere(node, index), "camera transform is mirrored or singular");
  worldFromCamera.topLeftCorner<3, 3>() = rotation;
  NamedCamera out;
  out.name = name;
  out.worldFromCamera = openCvFromGltfCamera(worldFromCamera);
  if (camera.perspective.yfov > 0.0) out.yfovRad = camera.perspective.yfov;
  scene_.cameras.push_back(std::move(out));
}

}  // namespace

void importGltf(const std::string& path, SceneDesc& scene, const Mat4f& worldFromFile, const GltfImportOptions& options) {
  const tinygltf::Model model = loadModel(path);
  // A file that fails half way leaves `scene` as it was: drop whatever was appended.
  const size_t meshes = scene.meshes.size(), textures = scene.textures.size(), materials = scene.materials.size(),
               objects = scene.objects.size(), lights = scene.lights.size(), cameras = scene.cameras.size();
  try {
    GltfImporter(path, model, scene, worldFromFile, options).run();
  } catch (...) {
    scene.meshes.resize(meshes);
    scene.textures.resize(textures);
    scene.materials.resize(materials);
    scene.objects.resize(objects);
    scene.lights.resize(lights);
    scene.cameras.resize(cameras);
    throw;
  }
}

}  // namespace prolit
