#pragma once
// Procedural textures for the built-in environments: deterministic functions of (kind, seed), so an
// environment is reproducible from the repository without image files. Value-noise fBm
// (Perlin 1985 / Ebert et al., "Texturing & Modeling") shapes wood grain, stone, bark, grass,
// plaster and fabric; the result is linear RGB in TextureData (row 0 = top), tileable in u and v.
#include <prolit/scenes/scene_desc.h>

#include <cstdint>
#include <string>

namespace prolit {

enum class TextureKind { Wood, StoneTiles, Stone, Bark, Grass, Plaster, Fabric, Leaves };

/// A `size` x `size` texture of the given kind, base colour `tint` (linear RGB, the texture's mean
/// is close to it), pattern seeded by `seed`. Tileable: texel (x, y) continues into (x+size, y).
TextureData makeProceduralTexture(TextureKind kind, const Rgb& tint, uint64_t seed, int size = 256);

/// Equirectangular sky (width = 2 * height, linear radiance): zenith colour fading to `horizon`,
/// a darker ground below the horizon, and fBm clouds covering about `cloudCover` (0-1) of the sky.
TextureData makeSkyTexture(const Rgb& zenith, const Rgb& horizon, const Rgb& ground, float cloudCover, uint64_t seed,
                           int height = 128);

/// Tileable value-noise fBm in [0, 1] at (u, v) in texture periods; `period` lattice cells per tile.
float tileableFbm(float u, float v, int period, int octaves, uint64_t seed);

}  // namespace prolit
