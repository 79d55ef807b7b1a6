#pragma once
// Detection from stage 1's outputs (estimator-spec 4.2, the CPU substitute of Faster R-CNN):
//  1. foreground = pixels labelled transparent or boundary; a 3x3 opening, then a 3x3 closing,
//     then holes filled; 8-connected components; those under minAreaFraction of the image dropped;
//  2. instance splitting by the centre votes: confidence-weighted mean-shift of the component's
//     votes (bandwidth bandwidthScale x 4 px at 224 px); modes joined by a ridge of vote density that stays above
//     valleyRatio of the lower peak are merged (one object's noisy votes: LIT-S's spread over
//     10-15 px and split a wine cup into up to six parts under the spec's rule alone); modes with
//     at least minModeVotes votes and minModeMass of the component's vote mass survive; with two or
//     more, each voting pixel goes to the nearest mode and every other pixel to the part of the
//     nearest voting pixel (breadth-first in the component).
// A part's centre is its mode, its confidence the mean confidence of its 50 strongest votes, its
// box the tight box of its pixels. The object label is not decided here (mask_classifier.h).
// Units: centre-view pixels. Deterministic; thread safety: pure functions.
#include <prolit/estimator/segmentation.h>
#include <prolit/estimator/silhouette.h>

#include <vector>

namespace prolit::lit {

struct DetectionOptions {
  double minAreaFraction = 0.001;
  int minModeVotes = 20;
  double minModeMass = 0.1;
  double bandwidthScale = 1.0;  ///< mean-shift bandwidth in units of voteBandwidth (4 px at 224 px)
  double valleyRatio = 0.4;     ///< > 0: merge modes across shallow valleys (detection.cpp); 0: the spec's split
};

struct MaskComponent {
  Mask mask;      ///< the part's pixels (transparent + boundary)
  Mask boundary;  ///< those labelled boundary
  Box box;
  Vec2d centre = Vec2d::Zero();
  double confidence = 0.0;
  int64_t votes = 0;  ///< voting pixels of the part
};

/// Morphology helpers on binary masks (3x3 structuring element; outside the image counts as
/// background for dilation and as foreground for erosion, so borders neither grow nor erode).
Mask dilate3x3(const Mask& m);
Mask erode3x3(const Mask& m);
/// Fills the background regions not connected (4-connected) to the image border.
Mask fillHoles(const Mask& m);

std::vector<MaskComponent> findDetections(const Segmentation& s, const DetectionOptions& options = {});

}  // namespace prolit::lit
