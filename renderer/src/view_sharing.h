#pragma once
// Internal: sharing the camera samples of view-independent surfaces between the views of one light
// field (RenderSettings::viewSharing).
//
// Why: the views of a light field are a few millimetres apart, so a point on a Lambertian surface
// (or the environment, or an emitter) has the same radiance in all of them; only where it lands in
// each view differs, by the disparity of its depth. A sample traced in view j through pixel q and
// landing on such a surface at depth z is therefore also a sample of view k at the position
// q + (principal point shift) + f * (offset_j - offset_k) / z, if nothing hides it there. Every
// pixel of an opaque diffuse region so gets spp samples from each of the 25 views instead of spp:
// the pixel integral (texture edges, shadow edges, the environment) is estimated from 25x as many
// samples (independent ones, not stratified within the pixel) at no extra ray. Glass, metal and silhouettes keep their own samples only: their radiance depends on
// the view, or what a sample of another view saw there is hidden in this one.
//
// Visibility (the one approximation): a pixel takes other views' samples only if all its own samples
// are shareable and saw the same object, and every other view's sample that lands in it saw that
// object too at a depth within kDepthTolerance of its own samples' depths; one sample of anything
// else landing in it (another object, glass, the environment behind an edge) and the pixel keeps its
// own samples alone, as without sharing (bit for bit with point texture lookups; the cone filter's
// footprints are chosen per sample before: render.h). A hidden part of the same object within that
// relative depth of the visible surface, and a thin occluder that no sample of any view hit, can
// leak in: the bias this leaves is stated in docs/rendering.md.
//
// Frames and units: pixel coordinates are OpenCV's (pixel x spans [x - 0.5, x + 0.5]); depth is the
// camera z (m; kept as its inverse), identical in all views of the rig (parallel axes, identical rotation, offsets in the
// camera's xy plane: prolit/core/rig.h).
// Determinism: each target view is accumulated by one task in a fixed order (source view, pixel,
// sample), so the output is bit-identical for any thread count.
#include <prolit/core/rig.h>

#include <cstdint>
#include <vector>

namespace prolit::detail {

/// One first-pass camera sample, as the sharing pass needs it (28 bytes). The render writes every
/// field of every sample before the pass reads it, so a reused buffer's old contents never matter.
struct SharedSample {
  float u, v;      ///< the sample's position in its own view (OpenCV pixel coordinates)
  float inverseDepth;  ///< 1 / camera z-depth of what it saw (1/m); 0 for the environment
  int32_t object;  ///< the object it saw, kEnvironment, or kNotShareable
  float radiance[3];  ///< set when shareable
};
/// SharedSample::object of a sample that saw the environment (its radiance depends on the direction only).
inline constexpr int32_t kEnvironment = -1;
/// SharedSample::object of a sample whose radiance depends on the view (glass, metal, a rect light seen
/// directly) or was dropped as invalid: it never joins another pixel, and marks the pixel it lands in.
inline constexpr int32_t kNotShareable = -2;

/// Relative depth band around a pixel's own samples within which another view's sample of the same
/// object counts as visible: wide enough for a pixel's own depth range on a plane seen at a grazing
/// angle, narrow against the far side of an object.
inline constexpr float kDepthTolerance = 0.05f;

/// `samples` holds every view's first-pass samples: view v's from samples + v * width * height * spp,
/// spp per pixel in pixel order (row-major). Replaces, in `images[v]` (width*height*3 linear RGB,
/// each pixel the mean of its own spp samples), every pixel that passes the visibility rule by the
/// mean of its own and all other views' samples landing in it. Returns the number of pixels replaced.
/// Reads `samples` from several threads; writes each image from one.
uint64_t shareAcrossViews(const LightFieldRig& rig, int spp, const SharedSample* samples,
                          std::vector<std::vector<float>>& images);

}  // namespace prolit::detail
