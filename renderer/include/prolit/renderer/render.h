#pragma once
// Light-field rendering: every view of a LightFieldRig, every pixel, `spp` stratified samples,
// with the chosen integrator; labels come from one extra ray through each pixel centre.
//
// Determinism: each sample's random numbers are a pure function of (seed, view, pixel, sample),
// and each pixel is accumulated by one task in sample order, so the output is bit-identical for
// any thread count.
#include <prolit/core/rig.h>
#include <prolit/renderer/compiled_scene.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace prolit {

enum class IntegratorType {
  /// Unbiased path tracer: next-event estimation for all lights, MIS for rect lights and the
  /// environment, stochastic Fresnel choice at dielectrics. Physically complete apart from
  /// caustics from point/spot/directional lights, which no unidirectional tracer can sample.
  Path,
  /// Dataset integrator: splits reflection and refraction deterministically at dielectric hits
  /// (up to `splitDepth` splits per path, stochastic after), direct lighting only at diffuse
  /// surfaces unless `indirect` is Cache (then the light field's irradiance cache, see
  /// IndirectLight), one GGX-sampled continuation at glossy metal. Shadow rays are blocked by glass unless
  /// `transparentShadows`, which lets them pass straight through attenuated by Fresnel
  /// transmittance and absorption (no refraction of the shadow ray): a cheap stand-in for the
  /// caustic light this integrator leaves out. Not allowed with Path (validateRenderSettings).
  Specular,
};

/// What the specular integrator does about light that is not direct from a light or the sky.
enum class IndirectLight {
  /// Direct lighting only at opaque surfaces, sampled per camera sample (the integrator as above).
  None,
  /// A per-light-field irradiance cache (renderer/src/irradiance_cache.h): records on every
  /// `cacheSpacing`-th pixel of the centre view, each the path-traced irradiance of `cacheSamples`
  /// samples (sky, rect lights and all interreflections), interpolated by every view; delta lights
  /// stay per camera sample. Specular integrator only.
  Cache,
};

/// How camera paths look up textures (baseColor textures of diffuse and metal surfaces).
enum class TextureFilter {
  /// Bilinear lookup of the full-resolution texture at the sample's hit point (Cycles' way).
  Point,
  /// Trilinear mip-map lookup over the sample's ray-cone footprint (see MipTexture): each of a
  /// pixel's spp samples stands for 1/spp of its area, so the footprint is 1/sqrt(spp) pixel wide
  /// and the prefiltering vanishes as spp grows. Removes the aliasing of textures finer than a
  /// pixel at low spp. Camera paths through mirrors and glass keep their cone (curvature ignored);
  /// past a diffuse or glossy bounce lookups are point lookups.
  Cone,
};

struct RenderSettings {
  IntegratorType integrator = IntegratorType::Specular;
  TextureFilter textureFilter = TextureFilter::Cone;
  IndirectLight indirect = IndirectLight::None;
  int cacheSpacing = 4;    ///< px of the centre view between irradiance records (indirect = Cache)
  int cacheSamples = 128;  ///< path-traced samples per irradiance record
  int spp = 2;
  /// Samples of a pixel that sees glass: max(spp, glassSpp) (0 = spp everywhere). A pixel sees glass
  /// when one of its spp primary samples, or one of the rays through its four corners, first hits
  /// a dielectric; with glassSpp > spp it is then rendered exactly as a render at spp = glassSpp renders it
  /// (the same samples, cone footprints 1/sqrt(glassSpp) pixel wide), its spp first samples traced
  /// again rather than reused. Glass pixels are a few percent of an image and carry most of its
  /// error at low spp (refraction of textures, thin walls: docs/performance.md), so this buys their
  /// noise down at a fraction of the cost of raising spp. Deterministic like the rest.
  int glassSpp = 0;
  /// Adaptive glass sampling: with glassMaxSpp > max(spp, glassSpp), a glass pixel's samples double
  /// (glassSpp, 2 glassSpp, 4 glassSpp, ... up to glassMaxSpp; the base is max(spp, glassSpp)) while the
  /// standard error of its mean, estimated from its samples' variance and taken through the sRGB
  /// curve at its mean (the largest of the three channels), is above glassNoise (units of the 8-bit
  /// sRGB range [0, 1]: 0.01 = 2.55 codes). The added samples continue the pixel's own sample
  /// sequence, so a pixel that stops at n samples is the pixel of a render at glassSpp = n, except
  /// that its texture cones keep the base count's width. Each pixel decides from its own samples
  /// only: deterministic for any thread count. 0 = off (glassSpp samples for every glass pixel).
  int glassMaxSpp = 0;
  float glassNoise = 0.01f;  ///< adaptive glass sampling's target, see glassMaxSpp; in (0, 1]
  /// Share the camera samples of view-independent surfaces between the views (renderer/src/view_sharing.h):
  /// a pixel whose samples all saw one Lambertian surface, emitter or the environment, and in which no
  /// other view's sample of anything else lands, becomes the mean of its own samples and of every other
  /// view's samples that land in it (about spp x views of them). Textures and delta-light shadows are
  /// then anti-aliased as by views x spp samples, at the cost of one pass over the samples; glass, metal
  /// and silhouettes keep their own. With it, the texture footprints of first-pass samples that start
  /// on a diffuse surface or emitter are 1/sqrt(spp x views) pixel wide (the samples a shared pixel
  /// averages), also in pixels that end up keeping their own samples; those that start on glass or
  /// metal keep 1/sqrt(spp). Biased only where a hidden part of the same object lies within 5 % of the
  /// visible one's depth (docs/rendering.md). Keeps every first-pass sample in memory (28 bytes each),
  /// in a buffer that the calling thread keeps for its next render (up to 512 MB). Does nothing for a
  /// rig of one view.
  bool viewSharing = false;
  int maxDepth = 16;     ///< maximum scattering events per path (>= 16 recommended for glass)
  /// path: diffuse/glossy scatterings whose continuation gathers indirect light (Cycles' "diffuse
  /// bounces"); direct light is complete at every one of them, 0 = direct light only.
  int maxDiffuseBounces = 1 << 20;
  int splitDepth = 2;    ///< specular integrator: deterministic R/T splits per camera sample
  bool transparentShadows = false;
  int threads = 0;  ///< 0 = all cores
  uint64_t seed = 0;
  bool labels = true;
  bool labelsAllViews = false;  ///< labels for all views (default: centre view only)
  int boundaryWidth = 2;        ///< px, see segmentation rule in labels.h
};

/// Per-view label images (pixel-centre ray; never averaged). Row-major, row 0 = top.
struct ViewLabels {
  int view = -1;
  std::vector<float> depthFirst;   ///< z-depth (camera frame, m) of the first surface incl. glass; +inf = none
  std::vector<float> depthOpaque;  ///< z-depth of the first opaque surface, glass ignored
  std::vector<uint16_t> instanceId;  ///< 0 = background
  std::vector<uint16_t> classId;
  std::vector<float> normal;        ///< 3 per pixel, unit, view camera frame (OpenCV); 0 = none
  std::vector<uint8_t> segmentation;  ///< 0 background, 1 transparent, 2 boundary
};

struct RenderStats {
  uint64_t cameraSamples = 0;
  uint64_t rays = 0;             ///< all rays traced (camera, secondary, shadow, label)
  uint64_t truncatedPaths = 0;   ///< paths that hit maxDepth while still carrying energy
  uint64_t invalidSamples = 0;   ///< NaN/Inf samples dropped (never reach the image)
  uint64_t mediumOverflows = 0;  ///< paths ended inside more than MediumStack::kMax (16) nested media
  uint64_t cacheRecords = 0;     ///< irradiance records of the light field (indirect = Cache)
  uint64_t sharedPixels = 0;     ///< pixels (all views) that took other views' samples (viewSharing)
  uint64_t glassPixels = 0;      ///< pixels (all views) rendered by the glass pass (glassSpp, glassMaxSpp)
  uint64_t glassSamples = 0;     ///< the samples those pixels' values average (not the first pass's)
  double seconds = 0.0;
};

struct LightFieldImage {
  int width = 0, height = 0;
  std::vector<std::vector<float>> views;  ///< per view: width*height*3 linear RGB
  std::vector<ViewLabels> labels;         ///< centre view first when present
  RenderStats stats;
};

/// Throws prolit::Error naming `where` (a file, "command line") for settings that cannot be
/// rendered as asked: transparent shadows with the path integrator (light through glass would be
/// counted twice), the irradiance cache with the path integrator (which is complete without it),
/// spp or max depth below 1, glass spp or glass max spp outside 0..65536, glass noise outside (0, 1], split depth outside 0..8, cache spacing
/// outside 1..64 or cache samples outside 1..65536.
void validateRenderSettings(const RenderSettings& settings, const std::string& where);

/// Renders the light field (validateRenderSettings first). `scene` must be committed. Thread-safe with respect to other renders
/// of the same scene.
LightFieldImage renderLightField(const CompiledScene& scene, const LightFieldRig& rig, const RenderSettings& settings);

/// Radiance of a single camera sample, for tests and --debug-pixel: view, pixel (x, y), sample index.
Rgb renderSample(const CompiledScene& scene, const LightFieldRig& rig, const RenderSettings& settings, int view, int x, int y,
                 int sample);

}  // namespace prolit
