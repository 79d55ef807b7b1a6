// Uses an installed prolit as a library: samples frame 0 of the bundled scenario (from the
// package's PROLIT_DATA_DIR), renders it through the one frame pipeline, and checks the result
// the views it returns: one per view of the rig, every labelled object in front of the rig, and the
// ADD-S of a pose against itself zero. Exit 0 on success.
#include <prolit/estimator/metrics.h>
#include <prolit/generator/frame_pipeline.h>
#include <prolit/generator/scenario.h>

#include <cstdio>
#include <exception>

int main() {
  try {
    const prolit::FrameSampler sampler(prolit::loadScenario(PROLIT_DATA_DIR "/scenes/scenarios/prolit.json"));
    prolit::FrameRenderOptions options;
    options.threads = 2;
    const prolit::RenderedFrame frame = prolit::renderFrame(sampler, 1, 0, options);
    const prolit::LightFieldRig& rig = frame.sample.rig;
    if (int(frame.image.views.size()) != rig.viewCount() || frame.sample.targets.empty()) {
      std::fprintf(stderr, "consumer: %zu views for a rig of %d, %zu targets\n", frame.image.views.size(), rig.viewCount(), frame.sample.targets.size());
      return 1;
    }
    const prolit::Mat4d cameraFromWorld = rig.worldFromCamera().inverse();
    for (int t : frame.sample.targets) {
      const prolit::Mat4d pose = cameraFromWorld * frame.sample.scene.objects[size_t(t)].worldFromObject.cast<double>();
      const prolit::Vec2d uv = rig.project(rig.centreView(), pose.topRightCorner<3, 1>());
      const double addS = prolit::lit::addSError({prolit::Vec3d(0, 0, 0), prolit::Vec3d(0.01, 0.02, 0.0)}, pose, pose);
      std::printf("consumer: target %d at (%.1f, %.1f) px, ADD-S to itself %.3g m\n", t, uv.x(), uv.y(), addS);
      if (addS != 0.0 || !(pose(2, 3) > 0.0)) return 1;
    }
    std::printf("consumer: %d views of %dx%d rendered through the installed prolit\n", rig.viewCount(), rig.spec().width, rig.spec().height);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
