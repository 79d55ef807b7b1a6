#pragma once
// SobolSampler: the random numbers of one camera sample, as a pure function of (seed, view, pixel,
// sample index, dimension). Points are Owen-scrambled Sobol (0,2)-sequences (Burley 2020,
// "Practical Hash-based Owen Scrambling"): each 2D request takes the next dimension pair, whose
// sample index is shuffled and whose points are scrambled with hashes of the pixel key and the
// dimension, so the `spp` samples of a pixel are stratified in every pair of dimensions while
// different pixels and dimensions stay decorrelated. Nothing depends on thread scheduling.
// Not thread-safe; one instance per camera sample, created on the stack.
#include <prolit/core/math.h>
#include <prolit/core/rng.h>

#include <cstdint>

namespace prolit {
namespace detail {

constexpr uint32_t sobolSecondSlow(uint32_t i) {
  uint32_t r = 0;
  for (uint32_t v = 1u << 31; i; i >>= 1, v ^= v >> 1)
    if (i & 1u) r ^= v;
  return r;
}
struct SobolTable {
  uint32_t t[4][256];
  constexpr const uint32_t* operator[](int b) const { return t[b]; }
};
constexpr SobolTable makeSobolTable() {
  SobolTable table{};
  for (int b = 0; b < 4; ++b)
    for (uint32_t v = 0; v < 256; ++v) table.t[b][v] = sobolSecondSlow(v << (8 * b));
  return table;
}
inline constexpr SobolTable kSobolTable = makeSobolTable();

}  // namespace detail

class SobolSampler {
 public:
  SobolSampler(uint64_t seed, int view, int x, int y, uint32_t sampleIndex)
      : key_(hashCombine(hashCombine(hashCombine(mix64(seed), uint64_t(view)), uint64_t(x)), uint64_t(y))), index_(sampleIndex) {}

  /// Next 2D point in [0,1)^2.
  Vec2f next2D() {
    const uint64_t h = hashCombine(key_, dimension_++);
    const uint32_t i = nestedUniformScramble(index_, uint32_t(h));
    const uint32_t a = nestedUniformScramble(reverseBits(i), uint32_t(h >> 32));
    const uint32_t b = nestedUniformScramble(sobolSecond(i), uint32_t(mix64(h) >> 32));
    return Vec2f(toFloat(a), toFloat(b));
  }
  /// Next 1D value in [0,1).
  float next1D() {
    const uint64_t h = hashCombine(key_, dimension_++);
    const uint32_t i = nestedUniformScramble(index_, uint32_t(h));
    return toFloat(nestedUniformScramble(reverseBits(i), uint32_t(h >> 32)));
  }

  static uint32_t reverseBits(uint32_t v) {
    v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
    v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
    v = ((v >> 4) & 0x0F0F0F0Fu) | ((v & 0x0F0F0F0Fu) << 4);
    v = ((v >> 8) & 0x00FF00FFu) | ((v & 0x00FF00FFu) << 8);
    return (v >> 16) | (v << 16);
  }
  /// Second Sobol dimension (generator matrix of v_k ^= v_k >> 1), as a 0.32 fixed-point value.
  /// Evaluated bytewise from tables: the shuffled index uses all 32 bits.
  static uint32_t sobolSecond(uint32_t i) {
    return detail::kSobolTable[0][i & 0xFF] ^ detail::kSobolTable[1][(i >> 8) & 0xFF] ^ detail::kSobolTable[2][(i >> 16) & 0xFF] ^
           detail::kSobolTable[3][i >> 24];
  }

  /// Owen scrambling of a 0.32 fixed-point value by a hash permutation (Laine-Karras form,
  /// constants from Burley 2020), applied in bit-reversed order.
  static uint32_t nestedUniformScramble(uint32_t x, uint32_t seed) {
    x = reverseBits(x);
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return reverseBits(x);
  }

 private:
  static float toFloat(uint32_t v) { return float(v >> 8) * 0x1p-24f; }


  uint64_t key_;
  uint32_t index_;
  uint64_t dimension_ = 0;
};

}  // namespace prolit
