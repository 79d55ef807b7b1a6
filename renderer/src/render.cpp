#include "integrators.h"
#include "irradiance_cache.h"
#include "view_sharing.h"

#include <prolit/core/error.h>
#include <prolit/renderer/labels.h>
#include <prolit/renderer/render.h>
#include <prolit/renderer/shading.h>

#include <tbb/blocked_range3d.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

namespace prolit {
namespace {

constexpr int kTile = 8;
constexpr int64_t kMaxViewSharingBytes = int64_t(4) << 30;  // the first-pass samples view sharing keeps

// Per-view camera constants hoisted out of the pixel loop.
struct ViewCamera {
  Mat3f worldFromCameraRot;
  Vec3f origin;
  Vec3f forward;  // world direction of the camera z axis (for z-depth)
  float fx, fy, cx, cy;

  ViewCamera(const LightFieldRig& rig, int view) {
    const Mat4d w = rig.worldFromView(view);
    const Mat3d k = rig.intrinsics(view);
    worldFromCameraRot = w.topLeftCorner<3, 3>().cast<float>();
    origin = w.topRightCorner<3, 1>().cast<float>();
    forward = worldFromCameraRot.col(2);
    fx = float(k(0, 0));
    fy = float(k(1, 1));
    cx = float(k(0, 2));
    cy = float(k(1, 2));
  }
  /// Spread of one camera sample's ray cone (TextureFilter::Cone), in radians: the pixel's angle (1/f)
  /// shared among its spp samples, 1/(f sqrt(spp)) wide each, so that their footprints tile the pixel
  /// instead of each covering all of it (at 1,024 spp a footprint is 1/32 pixel).
  float coneSpread(int spp) const { return 1.0f / (std::sqrt(fx * fy) * std::sqrt(float(spp))); }
  /// Direction through OpenCV pixel coordinate (u, v).
  Vec3f direction(float u, float v) const {
    return (worldFromCameraRot * Vec3f((u - cx) / fx, (v - cy) / fy, 1.0f)).normalized();
  }
};

// One pixel's samples so far in the glass pass: their sum (in sample order, as a pixel of a
// non-adaptive render sums them) and, for the error estimate only, their sum of squares.
struct PixelSum {
  Rgb sum = Rgb::Zero();
  std::array<double, 3> sumSquares{0.0, 0.0, 0.0};
  int samples = 0;
};

// The standard error of a glass pixel's mean in sRGB-encoded units of [0, 1], the largest over its
// channels: each channel's sample variance over n, through the slope of the sRGB curve at its mean
// (12.92 in the linear toe, 0 above 1 where the display clips). The sample variance of stratified
// samples overstates the error of their mean, so the estimate errs on the side of more samples.
float srgbStandardError(const PixelSum& p) {
  if (p.samples < 2) return std::numeric_limits<float>::infinity();
  const double n = p.samples;
  double worst = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double mean = double(p.sum[c]) / n;
    const double variance = std::max(0.0, (p.sumSquares[size_t(c)] - n * mean * mean) / (n - 1.0));
    const double slope = mean >= 1.0 ? 0.0 : mean <= 0.0031308 ? 12.92 : 1.055 / 2.4 * std::pow(mean, 1.0 / 2.4 - 1.0);
    worst = std::max(worst, slope * std::sqrt(variance / n));
  }
  return float(worst);
}

struct Scratch {
  std::vector<Vec3f> origins, dirs;
  std::vector<Vec2f> positions;  // each sample's pixel coordinates (kept for view sharing)
  std::vector<SurfaceHit> hits;
  std::vector<SobolSampler> samplers;  // each sample's sampler, past its sub-pixel dimension
  std::vector<std::pair<int, int>> pixels, glassPixels;  // a tile's pixels; those left for the glass pass
  std::vector<std::pair<int, int>> roundPixels;  // the glass pixels still being sampled
  std::vector<PixelSum> roundSums;               // their samples so far (parallel to roundPixels)
};

// The first-pass samples of one render with view sharing. A light field's samples are tens of MB and
// fresh pages for them cost about a third as much as the sharing pass itself (page faults), so the
// calling thread's buffer (up to 512 MB; a larger one is freed) is kept for its next render. A render
// that starts on a thread whose buffer is in use (a render nested in another's task by TBB's work
// stealing) gets a buffer of its own.
// Each render writes every sample before it reads it, so the buffer's old contents never matter.
class SharedSampleBuffer {
 public:
  explicit SharedSampleBuffer(size_t count) {
    if (count == 0) return;
    if (!inUse_) {
      if (kept_.size() < count) kept_.resize(count);  // may throw: nothing is marked in use yet
      inUse_ = owner_ = true;
      data_ = kept_.data();
    } else {
      own_.resize(count);
      data_ = own_.data();
    }
  }
  ~SharedSampleBuffer() {
    if (!owner_) return;
    inUse_ = false;
    if (kept_.size() * sizeof(detail::SharedSample) > kKeepAtMost) std::vector<detail::SharedSample>().swap(kept_);
  }
  SharedSampleBuffer(const SharedSampleBuffer&) = delete;
  SharedSampleBuffer& operator=(const SharedSampleBuffer&) = delete;
  detail::SharedSample* data() const { return data_; }

 private:
  static constexpr size_t kKeepAtMost = size_t(512) << 20;  // bytes a thread keeps between renders
  static thread_local std::vector<detail::SharedSample> kept_;
  static thread_local bool inUse_;
  std::vector<detail::SharedSample> own_;
  detail::SharedSample* data_ = nullptr;
  bool owner_ = false;
};
thread_local std::vector<detail::SharedSample> SharedSampleBuffer::kept_;
thread_local bool SharedSampleBuffer::inUse_ = false;

struct ScopedFlushDenormals {
  unsigned int ftz = _MM_GET_FLUSH_ZERO_MODE(), daz = _MM_GET_DENORMALS_ZERO_MODE();
  ScopedFlushDenormals() {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~ScopedFlushDenormals() {
    _MM_SET_FLUSH_ZERO_MODE(ftz);
    _MM_SET_DENORMALS_ZERO_MODE(daz);
  }
};

bool seesDielectric(const CompiledScene& scene, const SurfaceHit& hit) {
  return hit.object >= 0 && scene.materialOf(hit.object).type == MaterialType::Dielectric;
}

// Whether a camera sample whose primary hit is `first` may be shared with other views (view sharing):
// its first surface is Lambertian or an emitter, or it sees the environment; glass and metal are not.
bool startsViewIndependent(const CompiledScene& scene, const SurfaceHit& first) {
  if (first.object < 0) return true;
  const MaterialType type = scene.materialOf(first.object).type;
  return type == MaterialType::Diffuse || type == MaterialType::Emitter;
}

// With view sharing a pixel that is shared averages about spp x views samples, so a first-pass sample
// that starts view-independent is prefiltered over that share of the pixel (texture cone spread), the
// others over their pixel's 1/spp. Also what --debug-pixel uses, so it re-traces the rendered sample.
float firstPassConeSpread(const CompiledScene& scene, const SurfaceHit& first, float ownSpread, float sharedSpread) {
  return startsViewIndependent(scene, first) ? sharedSpread : ownSpread;
}

void renderLabels(const CompiledScene& scene, const LightFieldRig& rig, const RenderSettings& settings, ViewLabels& out,
                  std::atomic<uint64_t>& rays) {
  const int w = rig.spec().width, h = rig.spec().height;
  const size_t n = size_t(w) * h;
  const ViewCamera cam(rig, out.view);
  const float inf = std::numeric_limits<float>::infinity();
  out.depthFirst.assign(n, inf);
  out.depthOpaque.assign(n, inf);
  out.instanceId.assign(n, 0);
  out.classId.assign(n, 0);
  out.normal.assign(3 * n, 0.0f);
  std::vector<uint8_t> dielectric(n, 0);
  const Mat3f cameraFromWorld = cam.worldFromCameraRot.transpose();
  tbb::parallel_for(0, h, [&](int y) {
    ScopedFlushDenormals ftz;
    std::vector<Vec3f> origins(w, cam.origin), dirs(w);
    std::vector<SurfaceHit> first(w), opaque(w);
    for (int x = 0; x < w; ++x) dirs[x] = cam.direction(float(x), float(y));
    scene.intersectCoherent(origins.data(), dirs.data(), w, kMaskAll, first.data());
    scene.intersectCoherent(origins.data(), dirs.data(), w, kMaskOpaque, opaque.data());
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (first[x].object >= 0) {
        const SurfaceHit& hit = first[x];
        out.depthFirst[i] = hit.t * dirs[x].dot(cam.forward);
        out.instanceId[i] = uint16_t(scene.instanceIdOf(hit.object));
        out.classId[i] = uint16_t(scene.classIdOf(hit.object));
        dielectric[i] = seesDielectric(scene, hit);
        // The shading normal on the side the ray arrived from, in the view's OpenCV frame. The
        // geometric normal decides the side: near a silhouette the interpolated normal can lean
        // away from the camera, and flipping it by its own sign would turn it by up to 180 degrees.
        Vec3f nCam = cameraFromWorld * (hit.ng.dot(dirs[x]) > 0.0f ? Vec3f(-hit.ns) : hit.ns);
        out.normal[3 * i] = nCam.x();
        out.normal[3 * i + 1] = nCam.y();
        out.normal[3 * i + 2] = nCam.z();
      }
      if (opaque[x].object >= 0) out.depthOpaque[i] = opaque[x].t * dirs[x].dot(cam.forward);
    }
    rays += 2 * uint64_t(w);
  });
  out.segmentation = segmentationFromIds(out.instanceId, dielectric, w, h, settings.boundaryWidth);
}

// Whether the ray through each pixel corner of a view first hits a dielectric: (w + 1) x (h + 1)
// corners, row-major, corner (i, j) at pixel coordinate (i - 0.5, j - 0.5), the corner shared by
// pixels (i-1, j-1) .. (i, j). Together with a pixel's own samples this decides whether the pixel
// sees glass (RenderSettings::glassSpp): the corners catch a glass edge that the few samples missed.
std::vector<uint8_t> glassCorners(const CompiledScene& scene, const ViewCamera& cam, int w, int h, std::atomic<uint64_t>& rays) {
  std::vector<uint8_t> corners(size_t(w + 1) * (h + 1), 0);
  tbb::parallel_for(0, h + 1, [&](int j) {
    ScopedFlushDenormals ftz;
    std::vector<Vec3f> origins(size_t(w) + 1, cam.origin), dirs(size_t(w) + 1);
    std::vector<SurfaceHit> hits(size_t(w) + 1);
    for (int i = 0; i <= w; ++i) dirs[size_t(i)] = cam.direction(float(i) - 0.5f, float(j) - 0.5f);
    scene.intersectCoherent(origins.data(), dirs.data(), w + 1, kMaskAll, hits.data());
    for (int i = 0; i <= w; ++i) corners[size_t(j) * (w + 1) + i] = seesDielectric(scene, hits[size_t(i)]) ? 1 : 0;
  });
  rays += uint64_t(w + 1) * (h + 1);
  return corners;
}

}  // namespace

void validateRenderSettings(const RenderSettings& settings, const std::string& where) {
  if (settings.transparentShadows && settings.integrator == IntegratorType::Path)
    fail(where,
         "transparent shadows do not combine with the path integrator: its refracted paths already carry the light that "
         "passes through glass, and straight-through shadow rays would count it twice (use the specular integrator, or drop "
         "transparent shadows)");
  if (settings.indirect == IndirectLight::Cache && settings.integrator == IntegratorType::Path)
    fail(where, "the irradiance cache is for the specular integrator; the path integrator computes indirect light itself");
  if (settings.cacheSpacing < 1 || settings.cacheSpacing > 64) fail(where, "cache spacing must be in 1..64 px (got {})", settings.cacheSpacing);
  if (settings.cacheSamples < 1 || settings.cacheSamples > 65536)
    fail(where, "cache samples must be in 1..65536 (got {})", settings.cacheSamples);
  if (settings.spp < 1) fail(where, "spp must be at least 1 (got {})", settings.spp);
  if (settings.glassSpp < 0 || settings.glassSpp > 65536) fail(where, "glass_spp must be in 0..65536 (got {})", settings.glassSpp);
  if (settings.glassMaxSpp < 0 || settings.glassMaxSpp > 65536) fail(where, "glass_max_spp must be in 0..65536 (got {})", settings.glassMaxSpp);
  if (!(settings.glassNoise > 0.0f) || !(settings.glassNoise <= 1.0f))  // NaN fails both
    fail(where, "glass_noise must be in (0, 1] (sRGB units; got {})", settings.glassNoise);
  if (settings.maxDepth < 1) fail(where, "max_depth must be at least 1 (got {})", settings.maxDepth);
  if (settings.splitDepth < 0 || settings.splitDepth > 8) fail(where, "split_depth must be in 0..8 (got {})", settings.splitDepth);
}

LightFieldImage renderLightField(const CompiledScene& scene, const LightFieldRig& rig, const RenderSettings& settings) {
  validateRenderSettings(settings, "render settings");
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<tbb::global_control> threadCap;
  if (settings.threads > 0) threadCap.emplace(tbb::global_control::max_allowed_parallelism, size_t(settings.threads));
  ScopedFlushDenormals ftz;

  const int w = rig.spec().width, h = rig.spec().height, views = rig.viewCount();
  const int spp = std::max(1, settings.spp);
  const bool sharing = settings.viewSharing && views > 1;  // a view rendered alone has nothing to share
  if (sharing) {  // before anything is allocated
    const double bytes = double(views) * w * h * spp * sizeof(detail::SharedSample);
    if (bytes > double(kMaxViewSharingBytes))
      fail("render settings", "view sharing keeps every camera sample: {:.1f} GiB for {} views of {}x{} at {} spp, more than the {} GiB allowed "
           "(lower spp, or turn view sharing off)", bytes / double(1 << 30), views, w, h, spp, kMaxViewSharingBytes >> 30);
  }
  LightFieldImage out;
  out.width = w;
  out.height = h;
  out.views.assign(views, std::vector<float>(size_t(w) * h * 3, 0.0f));
  std::vector<ViewCamera> cams;
  for (int v = 0; v < views; ++v) cams.emplace_back(rig, v);

  std::atomic<uint64_t> rays{0}, truncated{0}, invalid{0}, mediumOverflows{0};
  detail::IrradianceCache cache;
  if (settings.indirect == IndirectLight::Cache) {
    uint64_t cacheRays = 0;
    cache = detail::IrradianceCache::build(scene, rig, settings, cacheRays);
    rays += cacheRays;
    out.stats.cacheRecords = cache.records().size();
  }
  const detail::IrradianceCache* cachePtr = settings.indirect == IndirectLight::Cache ? &cache : nullptr;
  // View sharing keeps every first-pass sample (renderer/src/view_sharing.h).
  const size_t samplesPerView = size_t(w) * h * spp;
  SharedSampleBuffer sharedBuffer(sharing ? samplesPerView * views : 0);
  detail::SharedSample* const shared = sharedBuffer.data();
  const bool hasRectLights = std::any_of(scene.lights().begin(), scene.lights().end(), [](const RenderLight& l) { return l.type == LightType::Rect; });
  // The glass pass: glass pixels start at glassSpp samples and, adaptive, double them until their
  // error estimate meets the noise target or glassMaxSpp is reached (RenderSettings::glassMaxSpp).
  const int glassBase = std::max(spp, settings.glassSpp);
  const bool adaptive = settings.glassMaxSpp > glassBase;
  const int glassSpp = settings.glassSpp > spp || adaptive ? glassBase : 0;
  const int glassCap = adaptive ? settings.glassMaxSpp : glassBase;
  std::atomic<uint64_t> glassPixelCount{0}, glassSampleCount{0};
  std::vector<std::vector<uint8_t>> corners(static_cast<size_t>(views));
  if (glassSpp > 0)
    for (int v = 0; v < views; ++v) corners[size_t(v)] = glassCorners(scene, cams[size_t(v)], w, h, rays);
  std::atomic<uint64_t> cameraSamples{0};
  tbb::enumerable_thread_specific<Scratch> scratch;
  const int tilesX = (w + kTile - 1) / kTile, tilesY = (h + kTile - 1) / kTile;
  // Work item: one 8x8 tile of one view; primaries of a tile are traced as one coherent stream.
  tbb::parallel_for(tbb::blocked_range3d<int>(0, views, 1, 0, tilesY, 1, 0, tilesX, 1), [&](const tbb::blocked_range3d<int>& r) {
    ScopedFlushDenormals ftzTask;
    Scratch& s = scratch.local();
    detail::PathCounters counters;
    uint64_t invalidLocal = 0, samplesLocal = 0, glassPixelsLocal = 0, glassSamplesLocal = 0;
    // Traces and shades `n` samples of each pixel in `pixels` (pixel coordinates of view v) into the image:
    // the primaries as one coherent stream, then each sample's path. With `keepGlass`, a pixel one
    // of whose primaries (or whose corner rays, see glassCorners) sees glass is left unshaded and
    // appended to s.glassPixels, for the second pass at glassSpp.
    // With `record` (the first pass with view sharing), every sample is also kept in shared[v].
    // Samples firstSample .. firstSample + n - 1 of each pixel are traced; texture cones are those of a pixel of
    // `footprint` samples. With `sums` (the glass pass; parallel to `pixels`) they are added to the
    // pixel's sums and the image is left alone.
    auto renderPixels = [&](int v, const std::vector<std::pair<int, int>>& pixels, int firstSample, int n, int footprint, bool keepGlass, bool record,
                            PixelSum* sums) {
      const ViewCamera& cam = cams[size_t(v)];
      const bool cone = settings.textureFilter == TextureFilter::Cone;
      const float spread = cone ? cam.coneSpread(footprint) : 0.0f;
      const float sharedSpread = cone && record ? cam.coneSpread(n * views) : spread;  // see firstPassConeSpread
      const size_t count = pixels.size() * size_t(n);
      s.origins.assign(count, cam.origin);
      s.dirs.resize(count);
      s.positions.resize(count);
      s.hits.resize(count);
      s.samplers.clear();  // keeps its capacity: no allocation after the first tiles
      size_t k = 0;
      for (const auto& [x, y] : pixels)
        for (int i = 0; i < n; ++i, ++k) {
          // Dimension 0 of every sample is its sub-pixel position (stratified by the sampler).
          SobolSampler& rng = s.samplers.emplace_back(settings.seed, v, x, y, uint32_t(firstSample + i));
          const Vec2f sub = rng.next2D();
          s.positions[k] = Vec2f(float(x) - 0.5f + sub.x(), float(y) - 0.5f + sub.y());
          s.dirs[k] = cam.direction(s.positions[k].x(), s.positions[k].y());
        }
      scene.intersectCoherent(s.origins.data(), s.dirs.data(), int(count), kMaskAll, s.hits.data());
      counters.rays += count;
      k = 0;
      float* img = out.views[size_t(v)].data();
      const uint8_t* corner = keepGlass ? corners[size_t(v)].data() : nullptr;
      // Keeps sample k of pixel (x, y) for view sharing, shareable or not (it may still mark an edge).
      auto keep = [&](int x, int y, int i, size_t k, const Rgb* L) {
        detail::SharedSample& rec = shared[size_t(v) * samplesPerView + (size_t(y) * w + x) * size_t(n) + size_t(i)];
        const SurfaceHit& hit = s.hits[k];
        rec.u = s.positions[k].x();
        rec.v = s.positions[k].y();
        const float depthScale = s.dirs[k].dot(cam.forward);  // z-depth per unit of ray distance
        rec.inverseDepth = hit.object >= 0 ? 1.0f / (hit.t * depthScale) : 0.0f;
        rec.object = hit.object >= 0 ? hit.object : detail::kEnvironment;
        bool shareable = L != nullptr && startsViewIndependent(scene, hit);
        Rgb Le;
        float tRect, pdfRect;
        if (hasRectLights && detail::hitRectLight(scene, cam.origin, s.dirs[k], hit.object >= 0 ? hit.t : detail::kInf, Le, tRect, pdfRect)) {
          shareable = false;  // a rect light seen directly: not what the hit behind it records
          rec.inverseDepth = 1.0f / (tRect * depthScale);  // it marks the pixels where the light lands, not the background's
        }
        if (!shareable) rec.object = detail::kNotShareable;
        for (int c = 0; c < 3; ++c) rec.radiance[c] = shareable ? (*L)[c] : 0.0f;
      };
      for (size_t p = 0; p < pixels.size(); ++p) {
        const auto [x, y] = pixels[p];
        if (corner) {
          const size_t c = size_t(y) * (w + 1) + x;
          bool glass = corner[c] || corner[c + 1] || corner[c + w + 1] || corner[c + w + 2];
          for (int i = 0; i < n && !glass; ++i) glass = seesDielectric(scene, s.hits[k + size_t(i)]);
          if (glass) {
            s.glassPixels.emplace_back(x, y);
            if (record)
              for (int i = 0; i < n; ++i) keep(x, y, i, k + size_t(i), nullptr);
            k += size_t(n);
            continue;
          }
        }
        Rgb sum = sums ? sums[p].sum : Rgb::Zero();
        for (int i = 0; i < n; ++i, ++k) {
          const SurfaceHit& first = s.hits[k];
          const Rgb L = detail::traceRadiance(scene, settings, cachePtr, cam.origin, s.dirs[k], &first,
                                              record ? firstPassConeSpread(scene, first, spread, sharedSpread) : spread, s.samplers[k],
                                              counters);
          const bool valid = allFinite(L) && (L >= 0.0f).all();
          if (valid) {
            sum += L;
            if (sums)
              for (int c = 0; c < 3; ++c) sums[p].sumSquares[size_t(c)] += double(L[c]) * double(L[c]);
          } else {
            ++invalidLocal;
          }
          if (record) keep(x, y, i, k, valid ? &L : nullptr);
        }
        samplesLocal += uint64_t(n);
        if (sums) {
          sums[p].sum = sum;
          sums[p].samples += n;
          continue;
        }
        const Rgb mean = sum / float(n);
        float* px = img + (size_t(y) * w + x) * 3;
        px[0] = mean.x();
        px[1] = mean.y();
        px[2] = mean.z();
      }
    };
    // The glass pass over s.glassPixels of view v: glassSpp samples each (samples 0..glassSpp - 1, as
    // a render at spp = glassSpp traces them), then, adaptive, rounds that double a pixel's samples
    // while its error estimate is above the noise target and it has fewer than glassCap. Each
    // pixel's decisions depend on its own samples only, so the result is the same for any tiling
    // and thread count. Every round's texture cones are those of glassSpp samples.
    auto renderGlass = [&](int v) {
      // The pixels still being sampled and their sums, compacted after each round.
      s.roundPixels = s.glassPixels;
      s.roundSums.assign(s.roundPixels.size(), PixelSum{});
      glassPixelsLocal += s.roundPixels.size();
      int done = 0;
      while (!s.roundPixels.empty()) {
        const int batch = std::min(done == 0 ? glassSpp : done, glassCap - done);
        renderPixels(v, s.roundPixels, done, batch, glassSpp, false, false, s.roundSums.data());
        done += batch;
        size_t kept = 0;
        for (size_t j = 0; j < s.roundPixels.size(); ++j) {
          const PixelSum& sum = s.roundSums[j];
          if (done < glassCap && !(srgbStandardError(sum) <= settings.glassNoise)) {
            s.roundPixels[kept] = s.roundPixels[j];
            s.roundSums[kept++] = sum;
            continue;
          }
          const Rgb mean = sum.sum / float(sum.samples);
          const auto [x, y] = s.roundPixels[j];
          float* px = out.views[size_t(v)].data() + (size_t(y) * w + x) * 3;
          px[0] = mean.x();
          px[1] = mean.y();
          px[2] = mean.z();
          glassSamplesLocal += uint64_t(sum.samples);
        }
        s.roundPixels.resize(kept);
        s.roundSums.resize(kept);
      }
    };
    for (int v = r.pages().begin(); v < r.pages().end(); ++v)
      for (int ty = r.rows().begin(); ty < r.rows().end(); ++ty)
        for (int tx = r.cols().begin(); tx < r.cols().end(); ++tx) {
          const int x0 = tx * kTile, y0 = ty * kTile;
          const int x1 = std::min(w, x0 + kTile), y1 = std::min(h, y0 + kTile);
          s.pixels.clear();  // both keep their capacity: no allocation after the first tiles
          s.glassPixels.clear();
          for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) s.pixels.emplace_back(x, y);
          renderPixels(v, s.pixels, 0, spp, spp, glassSpp > 0, sharing, nullptr);
          if (!s.glassPixels.empty()) renderGlass(v);
        }
    cameraSamples += samplesLocal;
    glassPixelCount += glassPixelsLocal;
    glassSampleCount += glassSamplesLocal;
    rays += counters.rays;
    truncated += counters.truncated;
    mediumOverflows += counters.mediumOverflows;
    invalid += invalidLocal;
  });

  if (sharing) {
    out.stats.sharedPixels = detail::shareAcrossViews(rig, spp, shared, out.views);
  }

  if (settings.labels) {
    std::vector<int> labelViews{rig.centreView()};
    if (settings.labelsAllViews)
      for (int v = 0; v < views; ++v)
        if (v != rig.centreView()) labelViews.push_back(v);
    for (int v : labelViews) {
      ViewLabels lab;
      lab.view = v;
      renderLabels(scene, rig, settings, lab, rays);
      out.labels.push_back(std::move(lab));
    }
  }
  out.stats.cameraSamples = cameraSamples;
  out.stats.glassPixels = glassPixelCount;
  out.stats.glassSamples = glassSampleCount;
  out.stats.rays = rays;
  out.stats.truncatedPaths = truncated;
  out.stats.invalidSamples = invalid;
  out.stats.mediumOverflows = mediumOverflows;
  out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

Rgb renderSample(const CompiledScene& scene, const LightFieldRig& rig, const RenderSettings& settings, int view, int x, int y,
                 int sample) {
  validateRenderSettings(settings, "render settings");
  ScopedFlushDenormals ftz;
  detail::IrradianceCache cache;
  if (settings.indirect == IndirectLight::Cache) {
    uint64_t cacheRays = 0;
    cache = detail::IrradianceCache::build(scene, rig, settings, cacheRays);
  }
  const ViewCamera cam(rig, view);
  SobolSampler rng(settings.seed, view, x, y, uint32_t(sample));
  const Vec2f sub = rng.next2D();
  detail::PathCounters counters;
  const Vec3f d = cam.direction(float(x) - 0.5f + sub.x(), float(y) - 0.5f + sub.y());
  const int spp = std::max(1, settings.spp);
  float spread = settings.textureFilter == TextureFilter::Cone ? cam.coneSpread(spp) : 0.0f;
  if (spread > 0.0f && settings.viewSharing && rig.viewCount() > 1) {  // as the render's first pass spreads it
    SurfaceHit first;
    if (!scene.intersect(cam.origin, d, detail::kInf, kMaskAll, first)) first.object = -1;
    spread = firstPassConeSpread(scene, first, spread, cam.coneSpread(spp * rig.viewCount()));
  }
  return detail::traceRadiance(scene, settings, settings.indirect == IndirectLight::Cache ? &cache : nullptr, cam.origin, d, nullptr, spread,
                               rng, counters);
}

}  // namespace prolit
