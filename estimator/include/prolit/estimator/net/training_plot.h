#pragma once
// One epoch of `prolit train` and the PNG of the training curves (no libtorch needed here).
#include <cmath>
#include <filesystem>
#include <vector>

namespace prolit::lit {

struct EpochRecord {
  int epoch = 0;  ///< 1-based
  double learningRate = 0, loss = 0, segLoss = 0, posLoss = 0, confLoss = 0;
  double samplesPerSecond = 0, seconds = 0;
  double valMiou = std::nan(""), valGacc = std::nan(""), valMeanBf = std::nan(""), valCentreErrorPx = std::nan("");
  double classLoss = 0;                  ///< the class head's term (0 without a head)
  double valClassAccuracy = std::nan(""); ///< the head's validation pixel accuracy (NaN without a head)
};

/// Draws the curves as an RGB PNG of two panels: training loss per epoch (left, linear, from 0)
/// and validation mIoU and mean BF (right, 0..1), with tick labels. Deterministic bytes.
void writeTrainingPlot(const std::filesystem::path& path, const std::vector<EpochRecord>& history);

}  // namespace prolit::lit
