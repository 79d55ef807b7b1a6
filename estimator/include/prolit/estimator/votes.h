#pragma once
// Centre votes of the stage-1 network (estimator-spec 3.5): each transparent pixel p votes for its
// object's 2D centre g_p = c_p + S * h_p with a confidence b_p. A single centre per object is the
// confidence-weighted mean-shift mode of its votes (Gaussian kernel, bandwidth 4 px at 224 px,
// scaled with the image). Units: pixels of the centre view. Thread safety: pure functions.
#include <prolit/core/math.h>

#include <optional>
#include <vector>

namespace prolit::lit {

struct CentreVote {
  Vec2d centre = Vec2d::Zero();
  double confidence = 0.0;
};

/// Keeps the `topN` votes of highest confidence (ties by input order), in that order.
std::vector<CentreVote> strongestVotes(std::vector<CentreVote> votes, size_t topN);

/// Confidence-weighted Gaussian mean-shift of the votes started at `start`: the mode it converges to
/// (1e-3 px or 100 iterations); `start` when the kernel weights vanish.
Vec2d meanShiftFrom(const std::vector<CentreVote>& votes, Vec2d start, double bandwidthPx);

/// The mean-shift mode of the votes, started at the strongest vote; none for no votes or zero
/// total confidence. Converges to 1e-3 px or 100 iterations.
std::optional<Vec2d> meanShiftMode(const std::vector<CentreVote>& votes, double bandwidthPx);

/// The spec's bandwidth: 4 px at an image width of 224, proportional to the width.
inline double voteBandwidth(int imageWidth) { return 4.0 * imageWidth / 224.0; }

}  // namespace prolit::lit
