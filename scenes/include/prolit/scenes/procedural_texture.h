#pragma once
// Procedural textures for the built-in environments: deterministic functions of (kind, seed), so an
// environment is reproducible from the repository without image files. Value-noise fBm
// (Perlin 1985 / Ebert et al., "Texturing & Modeling") shapes wood grain, stone, bark, grass,
// plaster and fabric; the result is linear RGB in TextureData (row 0 = top), tileable in u and v.
#include <prolit/scenes/scene_desc.h>

#include <cstdint>
#include <string>
#include <vector>

namespace prolit {

enum class TextureKind { Wood, StoneTiles, Stone, Bark, Grass, Plaster, Fabric, Leaves };

/// A `size` x `size` texture of the given kind, base colour `tint` (linear RGB, the texture's mean
/// is close to it), pattern seeded by `seed`. Tileable: texel (x, y) continues into (x+size, y).
TextureData makeProceduralTexture(TextureKind kind, const Rgb& tint, uint64_t seed, int size = 256);

/// Equirectangular sky (width = 2 * height, linear radiance): zenith colour fading to `horizon`,
/// a darker ground below the horizon, and fBm clouds covering about `cloudCover` (0-1) of the sky.
TextureData makeSkyTexture(const Rgb& zenith, const Rgb& horizon, const Rgb& ground, float cloudCover, uint64_t seed,
                           int height = 128);

/// Busy textures for appearance randomisation (Scenario textures): high-frequency, saturated
/// patterns that a network must not take for glass. Tileable; linear RGB.
enum class BusyPattern { Checker, Stripes, ColourNoise };
inline constexpr int kBusyPatterns = 3;
/// `colours` (2 to 4, linear): a checker of `frequency` x `frequency` cells cycling through them,
/// stripes (`frequency` periods across the tile at `angleDeg`, snapped to a tileable direction), or
/// fBm noise of base period `frequency` mapped onto a ramp through the colours. Throws
/// prolit::Error for fewer than 2 colours or a frequency outside 1..256.
TextureData makeBusyTexture(BusyPattern pattern, const std::vector<Rgb>& colours, int frequency, double angleDeg, uint64_t seed,
                            int size = 256);

/// A `size` x `size` texture cut from a photograph: `repeats` copies of the photo (its longer side
/// spans 1 / repeats of the tile), rotated by `rotationDeg` about the tile centre and shifted by
/// (offsetU, offsetV) tiles, wrapping; saturation scaled about each texel's luminance (1 = as is,
/// 0 = grey, values above 1 clamped to [0, 1]). The photo is box-filtered to the output's texel size
/// first (no aliasing), then sampled bilinearly. Throws prolit::Error for an empty photo or repeats
/// outside (0, 64].
TextureData remixPhoto(const TextureData& photo, double repeats, double rotationDeg, double offsetU, double offsetV, double saturation,
                       int size = 256);

/// A copy whose longer side is at most `maxSide` texels (box filter by an integer factor).
TextureData downsampled(const TextureData& image, int maxSide);

/// Tileable value-noise fBm in [0, 1] at (u, v) in texture periods; `period` lattice cells per tile.
float tileableFbm(float u, float v, int period, int octaves, uint64_t seed);

}  // namespace prolit
