#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/scenes/silhouette_raster.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>
#include <vector>

namespace prolit {

MeshEdges compileMeshEdges(std::span<const Vec3f> vertices, std::span<const uint32_t> indices) {
  // Weld vertices at bitwise-equal positions (a lathe's seam, a pole), so that the two copies of a
  // seam edge are one edge whose sides cancel: the outline then holds only real outline edges.
  std::vector<uint32_t> weld(vertices.size());
  {
    std::unordered_map<uint64_t, std::vector<uint32_t>> byHash;
    for (uint32_t v = 0; v < vertices.size(); ++v) {
      const Vec3f& p = vertices[v];
      uint32_t bits[3];
      std::memcpy(bits, p.data(), sizeof bits);
      std::vector<uint32_t>& same = byHash[hashCombine(hashCombine(bits[0], bits[1]), bits[2])];
      weld[v] = v;
      for (uint32_t u : same)
        if (std::memcmp(vertices[u].data(), p.data(), sizeof bits) == 0) {
          weld[v] = u;
          break;
        }
      if (weld[v] == v) same.push_back(v);
    }
  }
  MeshEdges out;
  out.vertexCount = vertices.size();
  const size_t triangles = indices.size() / 3;
  out.sides.resize(3 * triangles);
  std::unordered_map<uint64_t, uint32_t> ids;
  ids.reserve(3 * triangles / 2 + 1);
  for (size_t t = 0; t < triangles; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = indices[3 * t + k], j = indices[3 * t + (k + 1) % 3];
      if (i >= vertices.size() || j >= vertices.size()) fail("mesh edges", "triangle {} names vertex {} of {}", t, std::max(i, j), vertices.size());
      const uint32_t from = weld[i], to = weld[j];
      const uint32_t lo = std::min(from, to), hi = std::max(from, to);
      const auto [it, added] = ids.try_emplace((uint64_t(lo) << 32) | hi, uint32_t(out.vertices.size() / 2));
      if (added) {
        out.vertices.push_back(lo);
        out.vertices.push_back(hi);
      }
      out.sides[3 * t + k] = (it->second << 1) | uint32_t(from > to);
    }
  return out;
}

namespace {

// Scanline fill of the outline of the front faces (see the header): uv are the projected vertices,
// all in front of the camera.
PixelBounds fillOutline(const RasterMesh& mesh, const std::vector<Vec2d>& uv, int width, int height, uint8_t* mask, uint8_t value) {
  const MeshEdges& edges = *mesh.edges;
  const size_t triangles = mesh.indices.size() / 3;
  PROLIT_CHECK(edges.sides.size() == 3 * triangles);
  PROLIT_CHECK(edges.vertexCount == uv.size());  // compiled from this mesh (its indices were checked then)
  thread_local std::vector<int> net;  // per edge: front sides run low -> high minus those run high -> low
  net.assign(edges.vertices.size() / 2, 0);
  for (size_t t = 0; t < triangles; ++t) {
    const uint32_t i0 = mesh.indices[3 * t], i1 = mesh.indices[3 * t + 1], i2 = mesh.indices[3 * t + 2];
    PROLIT_CHECK(i0 < uv.size() && i1 < uv.size() && i2 < uv.size());
    const Vec2d a = uv[i0], b = uv[i1], c = uv[i2];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (!(area > 0.0)) continue;  // the one facing the triangle fill draws
    for (int k = 0; k < 3; ++k) {
      const uint32_t side = edges.sides[3 * t + k];
      net[side >> 1] += (side & 1) ? -1 : 1;
    }
  }
  struct Crossing {
    double x;
    int winding;
  };
  struct Span {
    double x, y, dx, dy;  // from (x, y) by (dx, dy), dy > 0
    int row0, row1, winding;
  };
  thread_local std::vector<Span> spans;
  spans.clear();
  const double maxCoord = 1e6 + 4.0 * std::max(width, height);
  const auto clampCoord = [&](double v) { return std::clamp(v, -maxCoord, maxCoord); };
  PixelBounds drawn{width, height, -1, -1};
  double minX = maxCoord, maxX = -maxCoord;
  for (size_t e = 0; e < net.size(); ++e) {
    if (net[e] == 0) continue;
    Vec2d p = uv[edges.vertices[2 * e]], q = uv[edges.vertices[2 * e + 1]];
    if (!p.allFinite() || !q.allFinite()) continue;  // nothing sensible to draw (and NaN would break the sort)
    int winding = net[e];
    if (p.y() > q.y()) {
      std::swap(p, q);
      winding = -winding;
    }
    minX = std::min({minX, p.x(), q.x()});
    maxX = std::max({maxX, p.x(), q.x()});
    // rows whose centre y satisfies p.y <= y < q.y (half open: a shared vertex is crossed once)
    const int row0 = std::max(0, int(std::ceil(clampCoord(p.y()))));
    const int row1 = std::min(height - 1, int(std::ceil(clampCoord(q.y()))) - 1);
    if (row1 < row0) continue;
    spans.push_back({p.x(), p.y(), q.x() - p.x(), q.y() - p.y(), row0, row1, winding});
    drawn.y0 = std::min(drawn.y0, row0);
    drawn.y1 = std::max(drawn.y1, row1);
  }
  if (spans.empty()) return PixelBounds{width, height, -1, -1};
  drawn.x0 = std::max(0, int(std::ceil(clampCoord(minX))));
  drawn.x1 = std::min(width - 1, int(std::floor(clampCoord(maxX))));
  if (drawn.x1 < drawn.x0) return PixelBounds{width, height, -1, -1};
  // crossings bucketed by row (counting sort), then each row sorted by x
  const int rows = drawn.y1 - drawn.y0 + 1;
  thread_local std::vector<int> start;
  thread_local std::vector<Crossing> crossings;
  start.assign(size_t(rows) + 1, 0);
  for (const Span& s : spans) {
    ++start[size_t(s.row0 - drawn.y0)];
    --start[size_t(s.row1 - drawn.y0) + 1];
  }
  for (int r = 1; r <= rows; ++r) start[r] += start[r - 1];  // crossings per row
  int total = 0;
  for (int r = 0; r <= rows; ++r) {
    const int n = r < rows ? start[r] : 0;
    start[r] = total;
    total += n;
  }
  crossings.resize(size_t(total));
  thread_local std::vector<int> fillAt;
  fillAt.assign(start.begin(), start.end());
  for (const Span& s : spans)
    for (int y = s.row0; y <= s.row1; ++y) crossings[size_t(fillAt[y - drawn.y0]++)] = {s.x + (double(y) - s.y) / s.dy * s.dx, s.winding};  // (y - s.y) / dy in [0, 1]: finite
  for (int r = 0; r < rows; ++r) {
    Crossing* first = crossings.data() + start[r];
    Crossing* last = crossings.data() + start[r + 1];
    std::sort(first, last, [](const Crossing& a, const Crossing& b) { return a.x < b.x; });
    uint8_t* row = mask + size_t(drawn.y0 + r) * width;
    int winding = 0;
    double enter = 0.0;
    for (Crossing* c = first; c != last; ++c) {
      const int before = winding;
      winding += c->winding;
      if (before == 0 && winding != 0) enter = c->x;
      if (before != 0 && winding == 0) {  // covered: enter <= x <= c->x
        const int x0 = std::max(drawn.x0, int(std::ceil(clampCoord(enter))));
        const int x1 = std::min(drawn.x1, int(std::floor(clampCoord(c->x))));
        if (x0 <= x1) std::fill(row + x0, row + x1 + 1, value);
      }
    }
  }
  return drawn;
}

}  // namespace

PixelBounds rasteriseSilhouette(const RasterMesh& mesh, const Mat4d& cameraFromObject, const Mat3d& K, int width, int height, uint8_t* mask,
                                uint8_t value) {
  const Mat3d r = cameraFromObject.topLeftCorner<3, 3>();
  const Vec3d t = cameraFromObject.topRightCorner<3, 1>();
  const size_t nv = mesh.vertices.size();
  thread_local std::vector<Vec2d> uv;
  thread_local std::vector<uint8_t> front;
  uv.resize(nv);
  front.resize(nv);
  for (size_t i = 0; i < nv; ++i) {
    const Vec3d p = r * mesh.vertices[i].cast<double>() + t;
    front[i] = p.z() > 1e-3;
    uv[i] = front[i] ? Vec2d(K(0, 0) * p.x() / p.z() + K(0, 2), K(1, 1) * p.y() / p.z() + K(1, 2)) : Vec2d::Zero();
  }
  if (mesh.closed && mesh.edges && std::all_of(front.begin(), front.end(), [](uint8_t f) { return f != 0; }))
    return fillOutline(mesh, uv, width, height, mask, value);
  PixelBounds drawn{width, height, -1, -1};
  const double maxCoord = 1e6 + 4.0 * std::max(width, height);
  for (size_t f = 0; f + 2 < mesh.indices.size(); f += 3) {
    const uint32_t i0 = mesh.indices[f], i1 = mesh.indices[f + 1], i2 = mesh.indices[f + 2];
    PROLIT_CHECK(i0 < nv && i1 < nv && i2 < nv);
    if (!front[i0] || !front[i1] || !front[i2]) continue;
    const Vec2d a = uv[i0], b = uv[i1], c = uv[i2];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0.0 || (mesh.closed && area < 0.0)) continue;
    // A vertex far outside the image (an object grazing the camera): its triangle is clipped to the
    // image by the box below; coordinates beyond maxCoord are clamped before any int conversion.
    const auto clampCoord = [&](double v) { return std::clamp(v, -maxCoord, maxCoord); };
    const int x0 = std::max(0, int(std::ceil(clampCoord(std::min({a.x(), b.x(), c.x()})))));
    const int x1 = std::min(width - 1, int(std::floor(clampCoord(std::max({a.x(), b.x(), c.x()})))));
    const int y0 = std::max(0, int(std::ceil(clampCoord(std::min({a.y(), b.y(), c.y()})))));
    const int y1 = std::min(height - 1, int(std::floor(clampCoord(std::max({a.y(), b.y(), c.y()})))));
    if (x1 < x0 || y1 < y0) continue;
    const double s = area > 0 ? 1.0 : -1.0;  // either winding: the silhouette is orientation-free
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x, py = y;
        const double w0 = s * ((b.x() - a.x()) * (py - a.y()) - (b.y() - a.y()) * (px - a.x()));
        const double w1 = s * ((c.x() - b.x()) * (py - b.y()) - (c.y() - b.y()) * (px - b.x()));
        const double w2 = s * ((a.x() - c.x()) * (py - c.y()) - (a.y() - c.y()) * (px - c.x()));
        if (w0 >= 0 && w1 >= 0 && w2 >= 0) mask[size_t(y) * width + x] = value;
      }
    drawn.x0 = std::min(drawn.x0, x0);
    drawn.y0 = std::min(drawn.y0, y0);
    drawn.x1 = std::max(drawn.x1, x1);
    drawn.y1 = std::max(drawn.y1, y1);
  }
  return drawn;
}

}  // namespace prolit
