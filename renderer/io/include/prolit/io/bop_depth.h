#pragma once
// BOP's depth images (bop_toolkit inout.load_depth, docs/formats): uint16 PNGs whose values times
// the camera's depth_scale are millimetres, 0 meaning "no measurement". prolit's BOP export writes
// depth_scale 0.1 (0.1 mm steps, up to 6.5535 m), and the estimator's VSD reads the test depth
// through the same rule, so its figures are those bop_toolkit computes on the export.
// Thread safety: pure functions.
#include <cmath>
#include <cstdint>

namespace prolit::io {

inline constexpr double kBopDepthScaleMm = 0.1;  ///< millimetres per unit of a BOP depth PNG written by prolit

/// A depth in metres (camera z) as the BOP depth PNG stores it: the nearest 0.1 mm step, or 0 where
/// it does not fit (no surface: infinite or NaN; beyond 6.5535 m; negative).
inline uint16_t bopDepthUnits(double metres) {
  const double units = metres * 1000.0 / kBopDepthScaleMm;
  return std::isfinite(units) && units >= 0.0 && units < 65535.0 ? uint16_t(std::lround(units)) : 0;
}

/// The depth in metres that bop_toolkit reads back from bopDepthUnits' value (0: no measurement).
inline double bopDepthMetres(uint16_t units) { return double(units) * kBopDepthScaleMm * 1e-3; }

}  // namespace prolit::io
