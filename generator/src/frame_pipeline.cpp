#include <prolit/generator/frame_pipeline.h>
#include <prolit/renderer/compiled_scene.h>

#include <chrono>

namespace prolit {

RenderedFrame renderFrame(const FrameSampler& sampler, uint64_t seed, int64_t frame, const FrameRenderOptions& options) {
  RenderedFrame r;
  r.sample = sampler.sample(seed, frame);
  r.sample.settings.threads = options.threads;
  r.sample.settings.labels = options.labels;
  r.sample.settings.labelsAllViews = options.labelsAllViews;
  if (options.centreViewOnly) {
    RigSpec one = r.sample.rig.spec();
    one.rows = one.cols = 1;
    r.sample.rig = LightFieldRig(one, r.sample.rig.worldFromCamera());
  }
  const auto t0 = std::chrono::steady_clock::now();
  const CompiledScene compiled(r.sample.scene, options.threads);
  r.compileSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.image = renderLightField(compiled, r.sample.rig, r.sample.settings);
  return r;
}

}  // namespace prolit
