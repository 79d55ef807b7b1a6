#pragma once
// Goodness-of-fit helpers shared by the statistical tests of samplers.
#include <cmath>
#include <vector>

namespace prolit::testing {

// Chi-square statistic for observed vs expected counts; cells with expectation < 5 are pooled.
inline double chiSquare(const std::vector<double>& observed, const std::vector<double>& expected, int& dof) {
  double chi = 0, pooledO = 0, pooledE = 0;
  dof = -1;
  for (size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] < 5) {
      pooledO += observed[i];
      pooledE += expected[i];
      continue;
    }
    chi += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
    ++dof;
  }
  if (pooledE >= 5) {
    chi += (pooledO - pooledE) * (pooledO - pooledE) / pooledE;
    ++dof;
  }
  return chi;
}

// Upper critical value of chi-square at significance 1e-4 (Wilson-Hilferty approximation).
inline double chiSquareCritical(int dof) {
  const double z = 3.719;  // one-sided normal quantile for 1e-4
  const double k = dof;
  const double a = 1.0 - 2.0 / (9 * k) + z * std::sqrt(2.0 / (9 * k));
  return k * a * a * a;
}

}  // namespace prolit::testing
