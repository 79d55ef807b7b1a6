#pragma once
// Line charts as RGB PNGs for people to look at: the training curves of `prolit train` and the
// accuracy-threshold curves of `prolit eval`. Panels side by side, each with its own axes, a light
// grid and numeric tick labels (a built-in 3 x 5 digit font: no font files, no text library).
// Deterministic: the same data give the same bytes. Thread safety: pure functions.
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace prolit::lit {

using Rgb = std::array<uint8_t, 3>;

struct PlotSeries {
  std::vector<double> x, y;  ///< same length; non-finite points are skipped (the line breaks there)
  Rgb colour{0, 0, 0};
  bool steps = false;        ///< draw as a right-continuous step function (an empirical CDF) instead of segments
  bool markers = false;      ///< short tick at every point
};

struct PlotPanel {
  double xLo = 0, xHi = 1, yLo = 0, yHi = 1;  ///< axis ranges; values outside are clamped to the frame
  int xTicks = 4, yTicks = 4;                 ///< intervals between labelled ticks
  int xDecimals = 2, yDecimals = 2;           ///< digits after the point in the tick labels
  std::vector<PlotSeries> series;
};

/// Writes `panels` side by side into a `width` x `height` PNG (white background).
void writeLinePlot(const std::filesystem::path& path, int width, int height, const std::vector<PlotPanel>& panels);

}  // namespace prolit::lit
