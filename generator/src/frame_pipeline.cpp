#include <prolit/generator/frame_pipeline.h>
#include <prolit/core/error.h>
#include <prolit/renderer/compiled_scene.h>

#include <tbb/global_control.h>

#include <chrono>
#include <optional>

namespace prolit {

std::vector<std::string> RenderSettingsOverride::keys() const {
  std::vector<std::string> k;
  if (quality) k.push_back("quality");
  if (integrator) k.push_back("integrator");
  if (spp) k.push_back("spp");
  if (glassSpp) k.push_back("glass_spp");
  if (glassMaxSpp) k.push_back("glass_max_spp");
  if (glassNoise) k.push_back("glass_noise");
  if (maxDepth) k.push_back("max_depth");
  if (maxDiffuseBounces) k.push_back("max_diffuse_bounces");
  if (splitDepth) k.push_back("split_depth");
  if (boundaryWidth) k.push_back("boundary_width");
  if (transparentShadows) k.push_back("transparent_shadows");
  if (indirect) k.push_back("indirect");
  if (cacheSpacing) k.push_back("cache_spacing");
  if (cacheSamples) k.push_back("cache_samples");
  if (textureFilter) k.push_back("texture_filter");
  if (viewSharing) k.push_back("view_sharing");
  return k;
}

void RenderSettingsOverride::applyTo(RenderSettings& s) const {
  if (integrator) s.integrator = *integrator;
  if (spp) s.spp = *spp;
  if (glassSpp) s.glassSpp = *glassSpp;
  if (glassMaxSpp) s.glassMaxSpp = *glassMaxSpp;
  if (glassNoise) s.glassNoise = *glassNoise;
  if (maxDepth) s.maxDepth = *maxDepth;
  if (maxDiffuseBounces) s.maxDiffuseBounces = *maxDiffuseBounces;
  if (splitDepth) s.splitDepth = *splitDepth;
  if (boundaryWidth) s.boundaryWidth = *boundaryWidth;
  if (transparentShadows) s.transparentShadows = *transparentShadows;
  if (indirect) s.indirect = *indirect;
  if (cacheSpacing) s.cacheSpacing = *cacheSpacing;
  if (cacheSamples) s.cacheSamples = *cacheSamples;
  if (textureFilter) s.textureFilter = *textureFilter;
  if (viewSharing) s.viewSharing = *viewSharing;
}

RenderSettingsOverride RenderSettingsOverride::over(const RenderSettingsOverride& base) const {
  RenderSettingsOverride r = base;
  auto take = [](auto& into, const auto& from) {
    if (from) into = from;
  };
  take(r.quality, quality);
  take(r.integrator, integrator);
  take(r.spp, spp);
  take(r.glassSpp, glassSpp);
  take(r.glassMaxSpp, glassMaxSpp);
  take(r.glassNoise, glassNoise);
  take(r.maxDepth, maxDepth);
  take(r.maxDiffuseBounces, maxDiffuseBounces);
  take(r.splitDepth, splitDepth);
  take(r.boundaryWidth, boundaryWidth);
  take(r.transparentShadows, transparentShadows);
  take(r.indirect, indirect);
  take(r.cacheSpacing, cacheSpacing);
  take(r.cacheSamples, cacheSamples);
  take(r.textureFilter, textureFilter);
  take(r.viewSharing, viewSharing);
  return r;
}

void RenderSettingsOverride::refuseInapplicable(const RenderSettings& final, const std::string& where) const {
  if (splitDepth && !quality && final.integrator == IntegratorType::Path)
    fail(where, "split_depth (--split-depth) {}", kSplitDepthNeedsSpecular);
  if (maxDiffuseBounces && final.integrator == IntegratorType::Specular && final.indirect != IndirectLight::Cache)
    fail(where, "max_diffuse_bounces (--max-diffuse-bounces) applies to the path integrator and to the irradiance cache's paths; this render has neither "
                "(the specular integrator without the cache traces no diffuse bounce)");
}

const std::vector<std::string>& qualityPresetNames() {
  static const std::vector<std::string> names{"draft", "default", "high"};
  return names;
}

RenderSettingsOverride qualityPreset(const std::string& name, const std::string& where) {
  RenderSettingsOverride p;
  p.quality = name;
  p.integrator = IntegratorType::Specular;
  p.textureFilter = TextureFilter::Cone;
  p.transparentShadows = false;
  p.glassSpp = 0;
  p.viewSharing = name != "draft";
  if (name == "draft") {
    p.indirect = IndirectLight::None;
    p.spp = 1;
    p.splitDepth = 1;
  } else if (name == "default") {
    p.indirect = IndirectLight::Cache;
    p.cacheSpacing = 4;
    p.cacheSamples = 128;
    p.spp = 2;
    p.splitDepth = 2;
  } else if (name == "high") {
    p.indirect = IndirectLight::Cache;
    p.cacheSpacing = 3;
    p.cacheSamples = 256;
    p.spp = 4;  // with view sharing, 4 x 25 samples a pixel: 8 gains 0.1-1.8 dB for 20 % more time
    p.glassSpp = 32;
    p.splitDepth = 2;
  } else {
    fail(where, "unknown quality '{}' (draft, default or high)", name);
  }
  return p;
}

RenderedFrame renderFrame(const FrameSampler& sampler, uint64_t seed, int64_t frame, const FrameRenderOptions& options) {
  RenderedFrame r;
  r.sample = sampler.sample(seed, frame);
  r.sample.settings.threads = options.threads;
  r.sample.settings.labels = options.labels;
  r.sample.settings.labelsAllViews = options.labelsAllViews;
  if (const std::vector<std::string> keys = options.settings.keys(); !keys.empty()) {
    options.settings.applyTo(r.sample.settings);
    validateRenderSettings(r.sample.settings, "command line");
    options.settings.refuseInapplicable(r.sample.settings, "command line");
    // A preset's own cache values are not the user's to be blamed for (the command line checks
    // what the user gave itself); without a preset they were given.
    if (!options.settings.quality && (options.settings.cacheSpacing || options.settings.cacheSamples) &&
        r.sample.settings.indirect != IndirectLight::Cache)
      fail("command line", "--cache-spacing/--cache-samples need the irradiance cache (--indirect cache, or a scenario with it)");
    r.sample.record["render_overrides"] = keys;
  }
  if (options.centreViewOnly) {
    RigSpec one = r.sample.rig.spec();
    one.rows = one.cols = 1;
    r.sample.rig = LightFieldRig(one, r.sample.rig.worldFromCamera());
  }
  const auto t0 = std::chrono::steady_clock::now();
  const CompiledScene compiled(r.sample.scene, options.threads);
  r.compileSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.image = renderLightField(compiled, r.sample.rig, r.sample.settings);
  if (r.sample.sensor) {
    const auto t1 = std::chrono::steady_clock::now();
    std::optional<tbb::global_control> threadCap;  // the render's worker count holds for the sensor too
    if (options.threads > 0) threadCap.emplace(tbb::global_control::max_allowed_parallelism, size_t(options.threads));
    applyCameraSensor(r.image.views, r.image.width, r.image.height, *r.sample.sensor, r.sample.sensorNoiseKey);
    r.sensorSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  return r;
}

}  // namespace prolit
