#pragma once
// Internal: the two integrators, shared by the tile loop (render.cpp) and renderSample.
// Static dispatch: materials are a closed set handled by a switch in the ray loop.
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/detail/light_sampling.h>
#include <prolit/renderer/render.h>

namespace prolit::detail {

class IrradianceCache;

/// Radiance along a camera ray o + t d. `firstHit` is the already traced primary hit (object -1
/// for a miss) or null to trace it here. `cache` (specular integrator with indirect = Cache; null
/// otherwise) gives the irradiance at diffuse surfaces, with delta lights added per point.
Rgb traceRadiance(const CompiledScene& scene, const RenderSettings& settings, const IrradianceCache* cache, const Vec3f& o, const Vec3f& d,
                  const SurfaceHit* firstHit, SobolSampler& rng, PathCounters& counters);

}  // namespace prolit::detail
