#include <prolit/estimator/net/training_plot.h>

#include <prolit/estimator/plot.h>

#include <algorithm>

namespace prolit::lit {

void writeTrainingPlot(const std::filesystem::path& path, const std::vector<EpochRecord>& history) {
  const int n = std::max<int>(1, int(history.size()));
  std::vector<double> epoch, loss, seg, miou, bf;
  double hi = 0;
  for (const EpochRecord& e : history) {
    epoch.push_back(e.epoch);
    loss.push_back(e.loss);
    seg.push_back(e.segLoss);
    miou.push_back(e.valMiou);
    bf.push_back(e.valMeanBf);
    if (std::isfinite(e.loss)) hi = std::max(hi, e.loss);
  }
  // Epoch ticks on whole epochs: the largest interval count <= 6 that divides n - 1.
  int ticks = 1;
  for (int t = 1; t <= std::min(6, n - 1); ++t)
    if ((n - 1) % t == 0) ticks = t;
  PlotPanel losses{1, double(std::max(2, n)), 0.0, hi > 0 ? hi * 1.05 : 1.0, ticks, 4, 0, 2, {}};
  PlotPanel validation = losses;
  validation.yLo = 0.0;
  validation.yHi = 1.0;
  // Left: total loss (blue) and segmentation loss (orange); right: val mIoU (green), mean BF (purple).
  losses.series = {{epoch, loss, {31, 119, 180}, false, true}, {epoch, seg, {255, 127, 14}, false, true}};
  validation.series = {{epoch, miou, {44, 160, 44}, false, true}, {epoch, bf, {148, 103, 189}, false, true}};
  writeLinePlot(path, 720, 300, {losses, validation});
}

}  // namespace prolit::lit
