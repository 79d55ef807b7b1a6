#pragma once
// Internal: the two integrators, shared by the tile loop (render.cpp) and renderSample.
// Static dispatch: materials are a closed set handled by a switch in the ray loop.
#include <prolit/renderer/sampler.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/render.h>

namespace prolit::detail {

/// Per-task counters, merged into RenderStats by the caller (no atomics in the ray loop).
struct PathCounters {
  uint64_t rays = 0;
  uint64_t truncated = 0;
};


/// Radiance along a camera ray o + t d. `firstHit` is the already traced primary hit (object -1
/// for a miss) or null to trace it here.
Rgb traceRadiance(const CompiledScene& scene, const RenderSettings& settings, const Vec3f& o, const Vec3f& d,
                  const SurfaceHit* firstHit, Sampler& rng, PathCounters& counters);

}  // namespace prolit::detail
