#pragma once
// Internal: the light field's irradiance cache (RenderSettings::indirect = Cache), shared by the
// 25 views of one render.
//
// Why: views 1 mm apart see the same diffuse surfaces, and the irradiance arriving at a diffuse
// point does not depend on the view. So it is computed once per light field, at records placed on a
// grid of the centre view's pixels (through glass too: the record sits at the first diffuse surface
// behind the dominant refraction), by the unbiased path tracer with many samples (sky, area lights
// and every interreflection: what the specular integrator leaves out), and every view interpolates
// it (Ward et al. 1988, with the record radius set by the grid's footprint: level of detail by
// distance to the rig). Delta lights (point, spot, directional) stay per pixel, so their sharp
// shadows are not blurred.
//
// Units: irradiance E in the renderer's radiance units times pi (a white Lambertian surface under E
// has outgoing radiance E / pi). Frames: world.
//
// Determinism: record placement is a pure function of the scene and the centre view, each record's
// value of (seed, record index); lookups are read-only. Output is bit-identical for any thread count.
// Thread safety: immutable after build(); lookup() may be called from any thread.
#include <prolit/core/rig.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/render.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace prolit::detail {

struct IrradianceRecord {
  Vec3f p;       ///< world position on the surface
  Vec3f n;       ///< unit shading normal on the side the camera path arrived from
  float radius;  ///< metres: the record applies within this distance
  Rgb E;         ///< irradiance (see the units above)
};

class IrradianceCache {
 public:
  IrradianceCache();
  ~IrradianceCache();
  IrradianceCache(IrradianceCache&&) noexcept;
  IrradianceCache& operator=(IrradianceCache&&) noexcept;

  /// Places records on every `settings.cacheSpacing`-th pixel of the rig's centre view and
  /// computes them with `settings.cacheSamples` path-traced samples each; `rays` counts the rays.
  static IrradianceCache build(const CompiledScene& scene, const LightFieldRig& rig, const RenderSettings& settings, uint64_t& rays);

  /// Weighted mean of the records whose sphere holds p, whose normal is within ~37 degrees of n and
  /// whose tangent plane passes near p. False when none applies (the caller falls back to direct
  /// light computed at the point).
  bool lookup(const Vec3f& p, const Vec3f& n, Rgb& E) const;

  const std::vector<IrradianceRecord>& records() const { return records_; }

 private:
  struct Index;
  std::vector<IrradianceRecord> records_;
  std::unique_ptr<Index> index_;      // records by their own radius
  std::unique_ptr<Index> wideIndex_;  // by kReach radii, for points no record's sphere holds
};

}  // namespace prolit::detail
