#include "irradiance_cache.h"

#include "integrators.h"

#include <prolit/renderer/detail/bsdf.h>
#include <prolit/renderer/detail/medium_stack.h>
#include <prolit/renderer/shading.h>
#include <prolit/renderer/sobol_sampler.h>

#include <prolit/core/rng.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

namespace prolit::detail {
namespace {

// A record covers kRadiusScale grid spacings, so a point is covered by about 7 records.
constexpr float kRadiusScale = 1.5f;
// Records whose normal is further than acos(kMinNormalDot) from the query's are not used.
constexpr float kMinNormalDot = 0.8f;
// A record applies only near its tangent plane (corners, steps): |(p - p_i) . n_i| <= this * radius.
constexpr float kMaxPlaneDistance = 0.25f;
// How far (in record radii) a lookup reaches when no record's own sphere holds the point.
constexpr float kReach = 4.0f;
// Per-sample radiance clamp of a record's estimate: a rare caustic path must not become a bright
// blotch over the seven records' area (a bias towards darker caustics, stated in docs/rendering.md).
constexpr float kSampleClamp = 16.0f;
// SobolSampler view index of cache samples: no camera view has it.
constexpr int kCacheSamplerView = -2;

struct PlacedRecord {
  IrradianceRecord record;
  Vec3f ng;  // geometric normal on the record's side, for ray offsets
};

// Records along the centre view's ray through one pixel: at the first diffuse surface, found by
// following glass both ways (refraction and reflection, up to kPlacementSplits splits, so that what
// the glass shows has records too) and mirrors; none behind emitters, rough conductors and the sky.
constexpr int kPlacementSplits = 2;

void placeRecords(const CompiledScene& scene, const RenderSettings& settings, Vec3f o, Vec3f d, MediumStack media, float travelled,
                  int splits, float fx, int spacing, std::vector<PlacedRecord>& out, uint64_t& rays) {
  for (int depth = 0, falseHits = 0; depth < settings.maxDepth; ++depth) {
    SurfaceHit hit;
    ++rays;
    if (!scene.intersect(o, d, kInf, kMaskAll, hit)) return;
    travelled += hit.t;
    const RenderMaterial& m = scene.materialOf(hit.object);
    switch (m.type) {
      case MaterialType::Emitter:
        return;
      case MaterialType::Dielectric: {
        const Interface f = dielectricInterface(scene, media, hit, d);
        Rgb beta = Rgb::Ones();  // unused: placement follows geometry, not light
        if (f.passThrough) {
          if (!transmit(scene, hit, f, o, d, media, beta) || ++falseHits > settings.maxDepth) return;
          --depth;
          break;
        }
        if (splits > 0 && f.fresnel < 1.0f) {
          Vec3f ro = o, rd = d;
          reflectAt(scene, hit, f, ro, rd);
          placeRecords(scene, settings, ro, rd, media, travelled, splits - 1, fx, spacing, out, rays);
          if (!transmit(scene, hit, f, o, d, media, beta)) return;
          --splits;
        } else if (f.fresnel >= 0.5f) {
          reflectAt(scene, hit, f, o, d);
        } else if (!transmit(scene, hit, f, o, d, media, beta)) {
          return;
        }
        break;
      }
      case MaterialType::Conductor: {
        const OpaqueBsdf bsdf = opaqueBsdfAt(scene, hit, -d, 0.0f);
        d = reflect(d, bsdf.n).normalized();  // the mirror direction, also for glossy metal
        o = offsetRayOrigin(hit.p, hit.ng, d);
        break;
      }
      case MaterialType::Diffuse: {
        const OpaqueBsdf bsdf = opaqueBsdfAt(scene, hit, -d, 0.0f);
        const float cosView = std::max(0.3f, std::abs(d.dot(bsdf.n)));
        PlacedRecord r;
        r.record.p = hit.p;
        r.record.n = bsdf.n;
        r.record.radius = kRadiusScale * float(spacing) * travelled / (fx * cosView);
        r.record.E = Rgb::Zero();
        r.ng = hit.ng.dot(-d) >= 0.0f ? hit.ng : Vec3f(-hit.ng);
        out.push_back(r);
        return;
      }
    }
  }
}

}  // namespace

// Records by cell of a multi-level hash grid (level of detail by record size, and so by distance
// from the rig): a record of reach r = reachScale * radius lives on the level whose cells are the first
// at least r wide, in every cell its reach box overlaps (at most 8), so a lookup visits one cell per
// level. Each level keeps the bounds of its records' reach boxes: a lookup skips a level whose bounds
// do not hold the point without hashing (a scene's levels span near and far surfaces, about 9 of them
// in the bundled scenario, and a point is inside the bounds of a few). Cell widths are 1 / invCell on
// both sides (insertion and lookup compute the same floor). Narrower cells (half or a quarter of the
// reach) test fewer records per lookup but were no faster (docs/performance.md). Cell lists keep record
// order, so sums run in a fixed order (determinism).
struct IrradianceCache::Index {
  struct Slot {
    uint64_t key = 0;  // 0 = empty
    uint32_t begin = 0, end = 0;
  };
  struct Level {
    int level;
    float invCell;  // 1 / cell width, metres^-1: insertion and lookup both use it (the same floor)
    Vec3f lo, hi;   // bounds of its records' reach boxes: a point outside has no record of this level
  };
  float baseCell = 1.0f;
  std::vector<Level> levels;        // the levels that hold records, ascending
  std::vector<Slot> table;          // open addressing, linear probing, power-of-two size
  std::vector<uint32_t> recordIds;  // cell lists, concatenated

  static uint64_t cellKey(int level, int64_t x, int64_t y, int64_t z) {
    uint64_t h = mix64(uint64_t(level) * 0x9E3779B97F4A7C15ULL ^ uint64_t(x));
    h = mix64(h ^ uint64_t(y) * 0xC2B2AE3D27D4EB4FULL);
    h = mix64(h ^ uint64_t(z) * 0x165667B19E3779F9ULL);
    return h | 1;  // never 0 (the empty mark)
  }
  int levelOf(float reach) const { return std::max(0, int(std::ceil(std::log2(reach / baseCell)))); }
  float invCellSize(int level) const { return 1.0f / std::ldexp(baseCell, level); }
  const Slot* find(uint64_t key) const {
    const size_t mask = table.size() - 1;
    for (size_t i = key & mask;; i = (i + 1) & mask) {
      if (table[i].key == key) return &table[i];
      if (table[i].key == 0) return nullptr;
    }
  }

  Index(const std::vector<IrradianceRecord>& records, float reachScale) {
    float smallest = std::numeric_limits<float>::infinity();
    for (const IrradianceRecord& r : records) smallest = std::min(smallest, reachScale * r.radius);
    baseCell = std::max(smallest, 1e-6f);
    std::map<int, Level> byLevel;  // ascending level; each level's bounds grow with its records
    std::vector<std::pair<uint64_t, uint32_t>> entries;
    for (uint32_t i = 0; i < records.size(); ++i) {
      const IrradianceRecord& r = records[i];
      const float reach = reachScale * r.radius;
      const int level = levelOf(reach);
      const float inv = invCellSize(level);
      Level& lv = byLevel.try_emplace(level, Level{level, inv, Vec3f::Constant(std::numeric_limits<float>::infinity()),
                                                   Vec3f::Constant(-std::numeric_limits<float>::infinity())})
                      .first->second;
      lv.lo = lv.lo.cwiseMin((r.p.array() - reach).matrix());
      lv.hi = lv.hi.cwiseMax((r.p.array() + reach).matrix());
      const Vec3f lo = (r.p.array() - reach) * inv, hi = (r.p.array() + reach) * inv;
      for (int64_t x = int64_t(std::floor(lo.x())); x <= int64_t(std::floor(hi.x())); ++x)
        for (int64_t y = int64_t(std::floor(lo.y())); y <= int64_t(std::floor(hi.y())); ++y)
          for (int64_t z = int64_t(std::floor(lo.z())); z <= int64_t(std::floor(hi.z())); ++z) entries.emplace_back(cellKey(level, x, y, z), i);
    }
    for (const auto& [level, lv] : byLevel) levels.push_back(lv);
    std::sort(entries.begin(), entries.end());
    size_t cells = 0;
    for (size_t i = 0; i < entries.size(); ++i) cells += i == 0 || entries[i].first != entries[i - 1].first;
    size_t size = 16;
    while (size < 2 * cells) size *= 2;
    table.assign(size, Slot{});
    recordIds.reserve(entries.size());
    for (size_t i = 0; i < entries.size();) {
      size_t j = i;
      while (j < entries.size() && entries[j].first == entries[i].first) recordIds.push_back(entries[j++].second);
      const size_t mask = size - 1;
      size_t at = entries[i].first & mask;
      while (table[at].key != 0) at = (at + 1) & mask;
      table[at] = Slot{entries[i].first, uint32_t(recordIds.size() - (j - i)), uint32_t(recordIds.size())};
      i = j;
    }
  }
};

IrradianceCache::IrradianceCache() = default;
IrradianceCache::~IrradianceCache() = default;
IrradianceCache::IrradianceCache(IrradianceCache&&) noexcept = default;
IrradianceCache& IrradianceCache::operator=(IrradianceCache&&) noexcept = default;

IrradianceCache IrradianceCache::build(const CompiledScene& scene, const LightFieldRig& rig, const RenderSettings& settings, uint64_t& rays) {
  const int view = rig.centreView();
  const Mat4d worldFromView = rig.worldFromView(view);
  const Mat3d k = rig.intrinsics(view);
  const Mat3f rot = worldFromView.topLeftCorner<3, 3>().cast<float>();
  const Vec3f origin = worldFromView.topRightCorner<3, 1>().cast<float>();
  const float fx = float(k(0, 0)), fy = float(k(1, 1)), cx = float(k(0, 2)), cy = float(k(1, 2));
  const int spacing = std::max(1, settings.cacheSpacing);
  const int w = rig.spec().width, h = rig.spec().height;
  const int gw = (w + spacing - 1) / spacing, gh = (h + spacing - 1) / spacing;

  // Placement, one slot per grid pixel, then compacted in grid order (independent of threads).
  std::vector<std::vector<PlacedRecord>> slots(size_t(gw) * gh);
  std::vector<uint64_t> rowRays(gh, 0);
  tbb::parallel_for(0, gh, [&](int gy) {
    for (int gx = 0; gx < gw; ++gx) {
      const float u = float(std::min(w - 1, gx * spacing + spacing / 2)), v = float(std::min(h - 1, gy * spacing + spacing / 2));
      const Vec3f d = (rot * Vec3f((u - cx) / fx, (v - cy) / fy, 1.0f)).normalized();
      placeRecords(scene, settings, origin, d, MediumStack{}, 0.0f, kPlacementSplits, fx, spacing, slots[size_t(gy) * gw + gx], rowRays[gy]);
    }
  });
  std::vector<PlacedRecord> placed;
  for (const auto& s : slots) placed.insert(placed.end(), s.begin(), s.end());

  // Irradiance of each record: cosine-weighted directions, each traced by the unbiased path tracer.
  RenderSettings pathSettings = settings;
  pathSettings.integrator = IntegratorType::Path;
  pathSettings.transparentShadows = false;
  pathSettings.indirect = IndirectLight::None;
  const int samples = std::max(1, settings.cacheSamples);
  std::vector<uint64_t> recordRays(placed.size(), 0);
  tbb::parallel_for(size_t(0), placed.size(), [&](size_t i) {
    PlacedRecord& r = placed[i];
    const ShadingFrame frame(r.record.n);
    PathCounters counters;
    Rgb sum = Rgb::Zero();
    for (int s = 0; s < samples; ++s) {
      SobolSampler rng(settings.seed, kCacheSamplerView, int(i & 0xFFFF), int(i >> 16), uint32_t(s));
      const Vec2f u = rng.next2D();
      const Vec3f wi = frame.toWorld(sampleCosineHemisphere(u.x(), u.y()));
      const Rgb L = traceRadiance(scene, pathSettings, nullptr, offsetRayOrigin(r.record.p, r.ng, wi), wi, nullptr, /*coneSpread=*/0.0f, rng, counters);
      if (allFinite(L) && (L >= 0.0f).all()) sum += L.cwiseMin(kSampleClamp);
    }
    r.record.E = sum * (kPi / float(samples));
    recordRays[i] = counters.rays;
  });
  for (uint64_t r : rowRays) rays += r;
  for (uint64_t r : recordRays) rays += r;

  IrradianceCache cache;
  cache.records_.reserve(placed.size());
  for (const PlacedRecord& p : placed) cache.records_.push_back(p.record);
  if (!cache.records_.empty()) {
    cache.index_ = std::make_unique<Index>(cache.records_, 1.0f);
    cache.wideIndex_ = std::make_unique<Index>(cache.records_, kReach);
  }
  return cache;
}

bool IrradianceCache::lookup(const Vec3f& p, const Vec3f& n, Rgb& E) const {
  // Far beyond any record (and beyond what a cell index can hold as an integer): nothing applies.
  if (!index_ || !(p.cwiseAbs().maxCoeff() < 1e6f)) return false;
  // First the records whose sphere holds p; where none does (surfaces the centre view sees only
  // sparsely, e.g. in a curved glass's reflection), records up to kReach radii away.
  for (const float reach : {1.0f, kReach}) {
    const Index& index = reach == 1.0f ? *index_ : *wideIndex_;
    Rgb sum = Rgb::Zero();
    float wsum = 0.0f;
    for (const Index::Level& lv : index.levels) {
      if ((p.array() < lv.lo.array()).any() || (p.array() > lv.hi.array()).any()) continue;
      const Vec3f q = p * lv.invCell;
      const Index::Slot* cell =
          index.find(Index::cellKey(lv.level, int64_t(std::floor(q.x())), int64_t(std::floor(q.y())), int64_t(std::floor(q.z()))));
      if (!cell) continue;
      for (uint32_t k = cell->begin; k < cell->end; ++k) {
        const IrradianceRecord& r = records_[index.recordIds[k]];
        const float radius = reach * r.radius;
        const float d2 = (p - r.p).squaredNorm();
        if (d2 >= radius * radius) continue;
        const float cosN = n.dot(r.n);
        if (cosN <= kMinNormalDot) continue;
        if (std::abs((p - r.p).dot(r.n)) > kMaxPlaneDistance * radius) continue;
        const float w = (1.0f - std::sqrt(d2) / radius) * ((cosN - kMinNormalDot) / (1.0f - kMinNormalDot));
        sum += w * r.E;
        wsum += w;
      }
    }
    if (wsum > 1e-3f) {
      E = sum / wsum;
      return true;
    }
  }
  return false;
}

}  // namespace prolit::detail
