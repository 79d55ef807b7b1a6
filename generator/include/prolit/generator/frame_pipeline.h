#pragma once
// The one frame pipeline: (scenario sampler, seed, frame) -> sample -> compiled scene -> rendered
// light field. `prolit generate`, `prolit render --scenario` (one frame or a contact sheet) and
// `prolit bench` all render samples through renderFrame, so what a benchmark times is what a dataset
// holds.
//
// Thread safety: renderFrame may be called from several threads on one FrameSampler (its sample()
// is thread-safe); each call compiles its own scene. The render itself uses `threads` workers.
#include <prolit/core/rig.h>
#include <prolit/generator/frame_sampler.h>
#include <prolit/renderer/render.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace prolit {

/// Render settings a user gave on the command line over the scenario's render block (unset =
/// the scenario's value). Applied ones are named in the frame's sample record
/// ("render_overrides"), so a frame rendered at other settings says so.
struct RenderSettingsOverride {
  std::optional<std::string> quality;  ///< the preset the fields below came from, for the record (see qualityPreset)
  std::optional<IntegratorType> integrator;
  std::optional<int> spp, glassSpp, glassMaxSpp, maxDepth, maxDiffuseBounces, splitDepth, boundaryWidth;
  std::optional<float> glassNoise;
  std::optional<bool> transparentShadows, viewSharing;
  std::optional<IndirectLight> indirect;
  std::optional<int> cacheSpacing, cacheSamples;
  std::optional<TextureFilter> textureFilter;

  /// Scenario keys (render block names) of the set fields, in a fixed order.
  std::vector<std::string> keys() const;
  void applyTo(RenderSettings& settings) const;
  /// These fields over `base`'s: a set field here wins, an unset one keeps base's.
  RenderSettingsOverride over(const RenderSettingsOverride& base) const;
  /// Throws prolit::Error naming `where` if a field the user set cannot change `final` (these
  /// overrides applied to the scenario's settings), so that no option is silently ignored:
  /// split_depth under the path integrator (it chooses reflection or refraction by Fresnel per
  /// sample), max_diffuse_bounces under the specular integrator without the irradiance cache (it
  /// traces no diffuse bounce). A preset's own split_depth is not the user's: with `quality` set it is
  /// not checked here (the command line refuses `--split-depth` given with `--integrator path`).
  void refuseInapplicable(const RenderSettings& final, const std::string& where) const;
};

/// Why split_depth is refused with the path integrator, as each refusal says it after naming the key
/// or option: the scenario reader, RenderSettingsOverride::refuseInapplicable and the command line.
inline constexpr const char* kSplitDepthNeedsSpecular =
    "applies to the specular integrator; the path integrator chooses reflection or refraction by Fresnel per sample";

/// Quality presets of the dataset integrator (docs/rendering.md, figures in docs/performance.md):
///   draft    specular, direct light only (no cache), 1 spp, 1 split, no view sharing: the fastest
///   default  specular, irradiance cache (4 px, 128 samples), 2 spp, 2 splits, view sharing: the bundled scenarios
///   high     specular, irradiance cache (3 px, 256 samples), 4 spp (32 at pixels that see glass), 2 splits,
///            view sharing
/// Each sets the integrator, spp, glass spp, splits, indirect light (and the cache's settings with it),
/// texture filter, view sharing and transparent shadows (off); max_depth, max_diffuse_bounces and
/// boundary_width keep their values. Throws prolit::Error naming `where` for an unknown name.
RenderSettingsOverride qualityPreset(const std::string& name, const std::string& where);
const std::vector<std::string>& qualityPresetNames();

/// What a caller may change about a sample's rendering. threads never change the pixels, labels
/// are computed after shading; `settings` does change them, and is recorded.
struct FrameRenderOptions {
  int threads = 0;              ///< worker threads (0 = all cores); output identical for any count
  bool labels = true;           ///< segmentation/depth/normal/instance labels
  bool labelsAllViews = false;  ///< labels of every view, not only the centre view
  bool centreViewOnly = false;  ///< render the centre view alone (same intrinsics, no offset): contact sheets
  RenderSettingsOverride settings;
};

struct RenderedFrame {
  FrameSample sample;  ///< settings carry the options above; rig is the centre view alone with centreViewOnly
  LightFieldImage image;
  double compileSeconds = 0.0;  ///< BVH and material compilation (the renderer's set-up), wall clock
  double sensorSeconds = 0.0;   ///< the camera sensor applied to the views (sample.sensor), wall clock
};

/// Samples frame `frame` of `seed`, renders it and applies the sample's camera sensor to its views
/// (labels are the renderer's, untouched). Throws prolit::Error when the sample cannot be
/// drawn (the sampler's message) or the overridden settings cannot be rendered
/// (validateRenderSettings, naming "command line").
RenderedFrame renderFrame(const FrameSampler& sampler, uint64_t seed, int64_t frame, const FrameRenderOptions& options);

}  // namespace prolit
