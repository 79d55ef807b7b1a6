// loadMeshFile: assimp scene -> one merged MeshData in the file's frame.
//
// Strictness: assimp repairs some malformed input and only says so in its log (e.g. the OBJ
// reader drops an empty "f" line with "Ignoring empty face" and still returns a mesh). A mesh
// repaired behind our back is not the mesh in the file, so errors assimp logs while reading are
// turned into prolit::Error. Errors about what loadMeshFile discards (materials, textures,
// animation, ...) are ignored: a plain OBJ without its .mtl logs "failed to locate material".
//
// Allocation guard: assimp 5.2's OFF reader allocates its vertex and face arrays from the
// header's counts before reading them, so a bogus count (assimp's invalid/OutOfMemory.off claims
// 3.5e11 vertices) costs ~16 GB and a minute before it fails. The header is checked against the
// file size first.
#include <prolit/io/files.h>
#include <fmt/format.h>
#include <prolit/core/error.h>
#include <prolit/scenes/import.h>

#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <assimp/LogStream.hpp>
#include <assimp/Logger.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

namespace prolit {
namespace {

/// Geometry errors logged by assimp on this thread while a ScopedLogCapture is alive.
thread_local std::vector<std::string>* tlLoggedErrors = nullptr;

/// loadMeshFile keeps positions, normals and uv set 0 only; errors about anything else (an OBJ
/// without its .mtl, a 3DS camera track, an extra FBX binormal layer) do not change them.
bool concernsGeometry(const std::string& message) {
  static constexpr const char* kIgnoredTopics[] = {"material", "texture", "animation", "camera",
                                                   "light",    "binormal", "tangent",  "bone"};
  std::string lower = message;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  return std::none_of(std::begin(kIgnoredTopics), std::end(kIgnoredTopics),
                      [&](const char* topic) { return lower.find(topic) != std::string::npos; });
}

/// Assimp's logger is one process-wide object, and its DefaultLogger keeps the last message in
/// shared state (to drop repeats), which races between threads and would hide the same error
/// in two consecutive reads. This logger keeps no state: errors go to the calling thread's sink
/// (a read runs entirely on the calling thread), everything else is dropped.
class ThreadErrorLogger : public Assimp::Logger {
 public:
  bool attachStream(Assimp::LogStream*, unsigned int) override { return false; }
  bool detachStream(Assimp::LogStream*, unsigned int) override { return false; }

 private:
  void OnDebug(const char*) override {}
  void OnVerboseDebug(const char*) override {}
  void OnInfo(const char*) override {}
  void OnWarn(const char*) override {}
  void OnError(const char* message) override {
    // A reader that logs per element must not make the capture grow with the file.
    if (tlLoggedErrors && tlLoggedErrors->size() < 16 && concernsGeometry(message)) tlLoggedErrors->emplace_back(message);
  }
};

/// Routes assimp's errors to `errors` for its lifetime. Installs ThreadErrorLogger once, unless
/// the program has set up an assimp logger of its own (then repairs go unreported).
class ScopedLogCapture {
 public:
  explicit ScopedLogCapture(std::vector<std::string>& errors) {
    static std::once_flag once;
    std::call_once(once, [] {
      if (Assimp::DefaultLogger::isNullLogger()) Assimp::DefaultLogger::set(new ThreadErrorLogger);  // assimp owns it
    });
    tlLoggedErrors = &errors;
  }
  ~ScopedLogCapture() { tlLoggedErrors = nullptr; }
  ScopedLogCapture(const ScopedLogCapture&) = delete;
  ScopedLogCapture& operator=(const ScopedLogCapture&) = delete;
};

/// Rejects OFF headers whose vertex and face counts cannot fit in the file (every vertex and face
/// takes at least one byte in text and binary OFF). Mirrors assimp's header grammar:
/// [ST][C][N][4][n]OFF [dimension] vertices faces edges, with '#' comments.
void checkOffHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> tokens;
  std::string line;
  while (tokens.size() < 4 && std::getline(in, line)) {
    std::istringstream words(line.substr(0, line.find('#')));
    for (std::string word; tokens.size() < 4 && words >> word;) tokens.push_back(word);
  }
  size_t next = 0;
  if (next < tokens.size() && tokens[next].size() >= 3 && tokens[next].ends_with("OFF")) {
    const bool hasDimension = tokens[next].size() >= 4 && tokens[next][tokens[next].size() - 4] == 'n';
    next += hasDimension ? 2 : 1;
  }
  if (next + 1 >= tokens.size()) return;  // let assimp report the malformed header
  unsigned long long vertices = 0, faces = 0;
  const auto parse = [](const std::string& t, unsigned long long& v) {
    return std::from_chars(t.data(), t.data() + t.size(), v).ec == std::errc();
  };
  if (!parse(tokens[next], vertices) || !parse(tokens[next + 1], faces)) return;
  const auto bytes = static_cast<unsigned long long>(std::filesystem::file_size(path));
  if (vertices > bytes || faces > bytes || vertices + faces > bytes)
    fail(path, "OFF header claims {} vertices and {} faces, more than a {}-byte file can hold", vertices, faces, bytes);
}

bool hasExtension(const std::string& path, const char* extension) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == extension;
}

Mat4d toEigen(const aiMatrix4x4& m) {
  Mat4d out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out(r, c) = m[r][c];
  return out;
}

struct MergeState {
  const aiScene* scene = nullptr;
  const std::string* path = nullptr;
  bool keepNormals = true;
  bool keepUvs = true;
  MeshData out;
};

bool isTriangleMesh(const aiMesh& mesh) { return (mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE) && mesh.mNumVertices > 0; }

void appendMesh(MergeState& state, const aiMesh& mesh, const Mat4d& fileFromMesh, const std::string& nodeName) {
  const Mat3d linear = fileFromMesh.topLeftCorner<3, 3>();
  const double det = linear.determinant();
  if (det == 0.0 || !std::isfinite(det)) fail(*state.path, "node '{}' has a singular or non-finite transform", nodeName);
  const Mat3d normalMatrix = linear.inverse().transpose();
  MeshData& out = state.out;
  if (out.positions.size() + mesh.mNumVertices > std::numeric_limits<uint32_t>::max())
    fail(*state.path, "more than 2^32 vertices after merging");
  const auto base = static_cast<uint32_t>(out.positions.size());
  for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
    const aiVector3D& p = mesh.mVertices[v];
    out.positions.push_back((fileFromMesh * Eigen::Vector4d(p.x, p.y, p.z, 1.0)).head<3>().cast<float>());
    if (state.keepNormals) {
      const aiVector3D& n = mesh.mNormals[v];
      out.normals.push_back((normalMatrix * Vec3d(n.x, n.y, n.z)).normalized().cast<float>());
    }
    if (state.keepUvs) out.uvs.emplace_back(mesh.mTextureCoords[0][v].x, mesh.mTextureCoords[0][v].y);
  }
  // A mirroring transform flips the winding; swap two corners so the geometric normal keeps
  // agreeing with the (transformed) shading normals.
  const bool mirrored = det < 0.0;
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    const aiFace& face = mesh.mFaces[f];
    if (face.mNumIndices != 3) continue;  // points/lines that share the mesh with triangles
    out.indices.push_back(base + face.mIndices[0]);
    out.indices.push_back(base + face.mIndices[mirrored ? 2 : 1]);
    out.indices.push_back(base + face.mIndices[mirrored ? 1 : 2]);
  }
}

void visit(MergeState& state, const aiNode& node, const Mat4d& fileFromParent, int depth) {
  if (depth > 1024) fail(*state.path, "node hierarchy deeper than 1024 levels");
  const Mat4d fileFromNode = fileFromParent * toEigen(node.mTransformation);
  for (unsigned i = 0; i < node.mNumMeshes; ++i) {
    if (node.mMeshes[i] >= state.scene->mNumMeshes) fail(*state.path, "node '{}' references a missing mesh", node.mName.C_Str());
    const aiMesh& mesh = *state.scene->mMeshes[node.mMeshes[i]];
    if (isTriangleMesh(mesh)) appendMesh(state, mesh, fileFromNode, node.mName.C_Str());
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) visit(state, *node.mChildren[c], fileFromNode, depth + 1);
}

/// Normals/uvs are kept only when every triangle mesh has them, so the merged arrays stay one
/// per position.
void chooseAttributes(MergeState& state) {
  for (unsigned m = 0; m < state.scene->mNumMeshes; ++m) {
    const aiMesh& mesh = *state.scene->mMeshes[m];
    if (!isTriangleMesh(mesh)) continue;
    state.keepNormals &= mesh.HasNormals();
    state.keepUvs &= mesh.HasTextureCoords(0) && mesh.mNumUVComponents[0] >= 2;
  }
}

}  // namespace

MeshData loadMeshFile(const std::string& path) {
  io::requireRegularFile(path, "mesh file");  // directories, FIFOs and /dev/zero are refused, not "not found"
  if (hasExtension(path, ".off")) checkOffHeader(path);
  checkMeshFileStructure(path);
  // Large meshes take tens of seconds in assimp (5 M triangles: about 30 s): say so instead of
  // looking hung.
  if (const auto size = std::filesystem::file_size(path); size > (uintmax_t(64) << 20))
    fmt::print(stderr, "prolit: reading mesh {} ({} MB), this can take a while\n", path, size >> 20);
  Assimp::Importer importer;
  // aiProcess_FlipUVs: assimp's uv origin is bottom-left; ours (like glTF) is top-left.
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                         aiProcess_ValidateDataStructure | aiProcess_FlipUVs;
  std::vector<std::string> loggedErrors;
  const aiScene* scene = nullptr;
  try {
    ScopedLogCapture capture(loggedErrors);
    scene = importer.ReadFile(path, flags);
  } catch (const std::exception& e) {
    fail(path, "import failed: {}", e.what());
  }
  if (!scene) fail(path, "import failed: {}", importer.GetErrorString());
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) fail(path, "import is incomplete (file holds no full scene)");
  if (!loggedErrors.empty()) fail(path, "importer reported a problem: {}", loggedErrors.front());

  MergeState state;
  state.scene = scene;
  state.path = &path;
  chooseAttributes(state);
  if (scene->mRootNode) visit(state, *scene->mRootNode, Mat4d::Identity(), 0);
  if (state.out.indices.empty()) fail(path, "contains no triangle mesh");
  if (!state.keepNormals) state.out.normals.clear();
  if (!state.keepUvs) state.out.uvs.clear();
  state.out.name = std::filesystem::path(path).stem().string();
  state.out.source = path;
  checkMeshStructure(state.out);
  return std::move(state.out);
}

}  // namespace prolit
