#pragma once
// Stage 1's reading of one light field's centre view (from the network, prolit::estimator_net):
// per pixel the class, the voted 2D centre and its confidence (estimator-spec 3.5). Plain data,
// no libtorch, so that detection (detection.h) and stage 2 need none. Units: centre-view pixels
// (OpenCV: integer u is the centre of pixel column u).
#include <prolit/estimator/votes.h>

#include <cstdint>
#include <vector>

namespace prolit::lit {

inline constexpr int kSegClasses = 3;  ///< background, transparent, boundary (prolit's label values)
inline constexpr uint8_t kLabelBackground = 0, kLabelTransparent = 1, kLabelBoundary = 2;

struct Segmentation {
  int width = 0, height = 0;
  std::vector<uint8_t> labels;    ///< [y][x] class (0 background, 1 transparent, 2 boundary)
  std::vector<float> centres;     ///< [y][x][2] voted centre g = c + S * h (px)
  std::vector<float> confidence;  ///< [y][x] b in (0, 1)
  /// With a class head (objectClasses > 0): [y][x][K] softmax over the model's object classes,
  /// meaningful at glass pixels; empty otherwise.
  int objectClasses = 0;
  std::vector<float> classProbability;
  /// Votes of the pixels labelled transparent for which keep(x, y) is true.
  template <typename Keep>
  std::vector<CentreVote> votes(Keep keep) const {
    std::vector<CentreVote> v;
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const size_t i = size_t(y) * width + x;
        if (labels[i] == kLabelTransparent && keep(x, y)) v.push_back({Vec2d(centres[2 * i], centres[2 * i + 1]), double(confidence[i])});
      }
    return v;
  }
};

}  // namespace prolit::lit
