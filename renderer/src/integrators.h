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
/// `coneSpread` (radians): the sample's ray cone widens by this per metre of path, through mirrors and
/// refractions (their curvature is ignored), and textures are prefiltered over its footprint; past a
/// diffuse or glossy bounce, lookups are point lookups. 0 turns prefiltering off (see cameraConeSpread).
Rgb traceRadiance(const CompiledScene& scene, const RenderSettings& settings, const IrradianceCache* cache, const Vec3f& o, const Vec3f& d,
                  const SurfaceHit* firstHit, float coneSpread, SobolSampler& rng, PathCounters& counters);

}  // namespace prolit::detail
