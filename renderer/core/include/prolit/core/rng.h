#pragma once
// Counter-based randomness. Every random number prolit draws is a pure function of a key
// (frame seed, view, pixel, sample, dimension), so results never depend on thread scheduling.
#include <cstdint>

namespace prolit {

/// 64-bit finaliser (splitmix64 / Stafford variant 13): a bijective avalanche mix.
constexpr uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Combines a running hash with one more key component.
constexpr uint64_t hashCombine(uint64_t h, uint64_t v) { return mix64(h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2))); }

/// PCG32 (O'Neill 2014) seeded from a hashed key; one instance per (pixel, sample) path.
/// Not thread-safe; cheap to create (two words), so create one where it is needed.
class Pcg32 {
 public:
  explicit Pcg32(uint64_t key, uint64_t stream = 0x853c49e6748fea9bULL) {
    inc_ = (stream << 1u) | 1u;
    state_ = 0;
    nextU32();
    state_ += mix64(key);
    nextU32();
  }
  uint32_t nextU32() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + inc_;
    const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
  }
  /// Uniform in [0, 1), never 1 (24 random mantissa bits).
  float uniform() { return static_cast<float>(nextU32() >> 8) * 0x1p-24f; }

 private:
  uint64_t state_;
  uint64_t inc_;
};

}  // namespace prolit
