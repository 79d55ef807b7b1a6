#pragma once
// The depth likelihood volume D(x, y, d) of LIT (estimator-spec section 5) evaluated at sparse
// pixels of the centre view: for K disparity hypotheses (uniform in disparity, i.e. inverse depth)
// every other view is sampled where a point at that depth would appear (Catmull-Rom, replicated
// borders, instead of Jeon's FFT shift: spec 5.3 proposes bilinear, which biases sub-pixel peaks) and compared with the centre view by
// Jeon et al.'s cost T = (1 - alpha) min(|dI|, tau1) + alpha (psi min(|dGx|, tau2) + (1 - psi)
// min(|dGy|, tau2)), alpha 0.5, tau 0.5, psi = |dcol| / (|drow| + |dcol|); averaged over the views
// (the paper's 1/N) and a 5 x 5 window, then turned into probabilities over the hypotheses by a
// softmin with sigma_L = 0.02 (spec 5.5). Disparities come from the one rig definition
// (LightFieldRig::disparityFromDepth): the rig is never re-derived here.
// Thread safety: LightFieldImages is immutable after loading; evaluation is pure.
#include <prolit/core/rig.h>
#include <prolit/io/frame_record.h>
#include <prolit/scenes/silhouette_raster.h>

#include <filesystem>
#include <vector>

namespace prolit::lit {

/// The views of one light field as linear-in-file [0, 1] RGB (PNG values / 255, as the spec's
/// network input) with per-channel Sobel gradients, ready for the cost.
struct LightFieldImages {
  LightFieldRig rig;
  int width = 0, height = 0;
  std::vector<std::vector<float>> rgb, gradX, gradY;  ///< per view, width * height * 3
};

/// Reads every view of a frame or capture (FrameRecord::viewImage) through prolit::io.
LightFieldImages loadLightField(const io::FrameRecord& frame);
/// Builds the gradients of images already in memory (each width * height * 3, [0, 1]).
LightFieldImages makeLightField(const LightFieldRig& rig, std::vector<std::vector<float>> rgb);

struct DlvOptions {
  double minDepth = 0.2, maxDepth = 1.5;  ///< metres (spec 5.4 synthetic defaults)
  int hypotheses = 128;
  int windowRadius = 2;                   ///< 5 x 5
  double sigma = 0.02;                    ///< softmin temperature
  /// Per pixel sigma = max(0.005, (median_k S - min_k S) / 3) instead (spec 5.5's adaptive
  /// alternative): a contrast-normalised likelihood; the dense volume only.
  bool adaptiveSigma = false;
  double alpha = 0.5, tau1 = 0.5, tau2 = 0.5;
};

struct DepthDistribution {
  std::vector<double> depth;  ///< metres, one per hypothesis (descending disparity order)
  std::vector<double> prob;   ///< sums to 1
  std::vector<double> cost;   ///< the averaged cost S per hypothesis
  double mode() const;        ///< depth of the most likely hypothesis
};

/// D at centre-view pixel (u, v).
DepthDistribution depthLikelihood(const LightFieldImages& lf, int u, int v, const DlvOptions& options = {});

/// The dense volume over a region of the centre view and given depth planes (PMCL's input, spec
/// 5.6): the same cost, window and softmin as depthLikelihood at every pixel (or the adaptive
/// softmin), each pixel's distribution divided by its largest value (1 at its most likely depth).
struct DepthLikelihoodVolume {
  PixelBounds roi;                 ///< inclusive pixel bounds, inside the image
  std::vector<double> depth;       ///< metres, ascending, uniform steps
  std::vector<float> peak;         ///< ((y - y0) * width + (x - x0)) * planes + k
  /// At the nearest plane; 0 outside the region or beyond the planes by more than half a step.
  float at(int x, int y, double z) const;
};

/// Largest volume (pixels x planes) built: two float arrays of this many cells, 256 MB each.
inline constexpr int64_t kMaxVolumeCells = int64_t(1) << 26;

/// Builds it with one TBB task per plane (the result does not depend on the thread count). Depths
/// must be positive, ascending and uniformly spaced; a region and planes beyond kMaxVolumeCells are
/// refused.
DepthLikelihoodVolume depthLikelihoodVolume(const LightFieldImages& lf, const PixelBounds& region, std::vector<double> depths,
                                            const DlvOptions& options = {});

}  // namespace prolit::lit
