// Structure checks of PLY and STL files before assimp reads them (see import.h): assimp loops
// forever or asserts on some truncated ASCII PLY files and loads a cut file's first part silently.
#include <prolit/core/error.h>
#include <prolit/io/files.h>
#include <prolit/scenes/import.h>

#include <algorithm>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace prolit {
namespace {

struct PlyProperty {
  bool list = false;
  int size = 0;       ///< scalar bytes (or list item bytes)
  int countSize = 0;  ///< list count bytes
};
struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

int plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// Reads an unsigned list count of `size` bytes at p (little or big endian).
uint64_t readCount(const unsigned char* p, int size, bool bigEndian) {
  uint64_t v = 0;
  for (int i = 0; i < size; ++i) v |= uint64_t(p[bigEndian ? size - 1 - i : i]) << (8 * i);
  return v;
}

void checkPly(const std::string& path, const std::string& bytes) {
  const size_t headerEnd = bytes.find("end_header");
  if (bytes.compare(0, 3, "ply") != 0) return;  // not PLY after all: let assimp decide
  if (headerEnd == std::string::npos || headerEnd > (1u << 20)) fail(path, "PLY header has no end_header line (truncated or not PLY)");
  size_t body = bytes.find('\n', headerEnd);
  if (body == std::string::npos) fail(path, "PLY file ends after its header: no vertex or face data");
  ++body;
  std::istringstream header(bytes.substr(0, headerEnd));
  std::string line, format;
  std::vector<PlyElement> elements;
  while (std::getline(header, line)) {
    std::istringstream w(line);
    std::string key;
    w >> key;
    if (key == "format") {
      w >> format;
    } else if (key == "element") {
      PlyElement e;
      std::string count;
      w >> e.name >> count;
      if (std::from_chars(count.data(), count.data() + count.size(), e.count).ec != std::errc())
        fail(path, "PLY header: element '{}' has no valid count", e.name);
      if (e.count > bytes.size()) fail(path, "PLY header claims {} {} records, more than a {}-byte file can hold", e.count, e.name, bytes.size());
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) fail(path, "PLY header: property before any element");
      PlyProperty p;
      std::string type;
      w >> type;
      if (type == "list") {
        std::string countType, itemType;
        w >> countType >> itemType;
        p.list = true;
        p.countSize = plyTypeSize(countType);
        p.size = plyTypeSize(itemType);
        if (!p.countSize || !p.size) fail(path, "PLY header: unknown list type '{} {}'", countType, itemType);
      } else {
        p.size = plyTypeSize(type);
        if (!p.size) fail(path, "PLY header: unknown property type '{}'", type);
      }
      elements.back().properties.push_back(p);
    }
  }
  auto truncated = [&](const PlyElement& e, uint64_t record) {
    fail(path, "PLY is truncated or malformed: element '{}' ends at record {} of the {} its header promises", e.name, record, e.count);
  };
  if (format == "ascii") {
    const char* p = bytes.data() + body;
    const char* end = bytes.data() + bytes.size();
    // next whitespace-separated token; false at end of file
    auto token = [&](const char*& b, const char*& e) {
      while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')) ++p;
      if (p == end) return false;
      b = p;
      while (p < end && !(*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')) ++p;
      e = p;
      return true;
    };
    for (const PlyElement& el : elements)
      for (uint64_t r = 0; r < el.count; ++r)
        for (const PlyProperty& prop : el.properties) {
          const char *b = nullptr, *e = nullptr;
          if (!token(b, e)) truncated(el, r);
          if (!prop.list) continue;
          uint64_t n = 0;
          if (std::from_chars(b, e, n).ec != std::errc() || n > 1024) truncated(el, r);  // a face missing its vertex count
          for (uint64_t i = 0; i < n; ++i)
            if (!token(b, e)) truncated(el, r);
        }
    return;
  }
  if (format != "binary_little_endian" && format != "binary_big_endian") fail(path, "PLY header: unknown format '{}'", format);
  const bool big = format == "binary_big_endian";
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  size_t at = body;
  for (const PlyElement& el : elements) {
    bool scalarOnly = true;
    size_t stride = 0;
    for (const PlyProperty& prop : el.properties) {
      scalarOnly &= !prop.list;
      stride += prop.size;
    }
    if (scalarOnly) {  // fixed records: one size check
      if (stride && (bytes.size() - at) / stride < el.count) truncated(el, (bytes.size() - at) / stride);
      at += size_t(el.count) * stride;
      continue;
    }
    for (uint64_t r = 0; r < el.count; ++r)
      for (const PlyProperty& prop : el.properties) {
        if (!prop.list) {
          if (bytes.size() - at < size_t(prop.size)) truncated(el, r);
          at += prop.size;
          continue;
        }
        if (bytes.size() - at < size_t(prop.countSize)) truncated(el, r);
        const uint64_t n = readCount(data + at, prop.countSize, big);
        at += prop.countSize;
        if (n > (bytes.size() - at) / prop.size) truncated(el, r);
        at += size_t(n) * prop.size;
      }
  }
}

void checkStl(const std::string& path, const std::string& bytes) {
  if (bytes.size() >= 84) {
    uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);  // little-endian on every platform prolit builds on
    if (84 + 50 * uint64_t(n) == bytes.size()) return;  // a complete binary STL
  }
  if (bytes.compare(0, 5, "solid") != 0) {
    uint32_t n = 0;
    if (bytes.size() >= 84) std::memcpy(&n, bytes.data() + 80, 4);
    fail(path, "binary STL is truncated or malformed: its header promises {} triangles ({} bytes), the file has {} bytes", n,
         84 + 50 * uint64_t(n), bytes.size());
  }
  // ASCII STL: every facet closed, and the solid closed at the end.
  size_t facets = 0, closed = 0;
  for (size_t p = bytes.find("facet"); p != std::string::npos; p = bytes.find("facet", p + 5)) {
    const bool isEnd = p >= 3 && bytes.compare(p - 3, 3, "end") == 0;
    (isEnd ? closed : facets) += 1;
  }
  const size_t endsolid = bytes.rfind("endsolid");
  if (facets == 0 || facets != closed || endsolid == std::string::npos || bytes.find("facet", endsolid) != std::string::npos)
    fail(path, "ASCII STL is truncated or malformed: {} facets opened, {} closed{}", facets, closed, endsolid == std::string::npos ? ", no endsolid" : "");
}

}  // namespace

void checkMeshFileStructure(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".ply" && ext != ".stl") return;
  const std::string bytes = io::readFile(path);
  if (ext == ".ply") checkPly(path, bytes);
  if (ext == ".stl") checkStl(path, bytes);
}

}  // namespace prolit
