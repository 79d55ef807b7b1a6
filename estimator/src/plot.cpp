#include <prolit/estimator/plot.h>

#include <prolit/core/error.h>
#include <prolit/io/image_io.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace prolit::lit {

namespace {

// 3x5 bitmap glyphs for tick labels: rows top to bottom, 3 bits each (MSB left): 0-9, '.', '-'.
const std::array<std::array<uint8_t, 5>, 12> kGlyphs = {{
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1}, {7, 4, 7, 1, 7},
    {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}, {0, 0, 0, 0, 2}, {0, 0, 7, 0, 0},
}};

struct Canvas {
  int w, h;
  std::vector<uint8_t> px;
  Canvas(int width, int height) : w(width), h(height), px(size_t(width) * height * 3, 255) {}
  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::copy(c.begin(), c.end(), px.begin() + ptrdiff_t((size_t(y) * w + x) * 3));
  }
  void line(double x0, double y0, double x1, double y1, Rgb c) {
    const int n = int(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    for (int i = 0; i <= n; ++i) {
      const double t = double(i) / n;
      const int x = int(std::lround(x0 + t * (x1 - x0))), y = int(std::lround(y0 + t * (y1 - y0)));
      set(x, y, c);
      set(x + 1, y, c);
      set(x, y + 1, c);
    }
  }
  /// 2x scaled glyphs, 8 px advance; characters without a glyph leave a gap.
  void text(int x, int y, const std::string& s, Rgb c) {
    for (char ch : s) {
      const int g = ch == '.' ? 10 : ch == '-' ? 11 : (ch >= '0' && ch <= '9') ? ch - '0' : -1;
      if (g >= 0)
        for (int r = 0; r < 5; ++r)
          for (int b = 0; b < 3; ++b)
            if (kGlyphs[size_t(g)][size_t(r)] & (4 >> b))
              for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) set(x + 2 * b + dx, y + 2 * r + dy, c);
      x += 8;
    }
  }
};

void drawPanel(Canvas& cv, int x0, int y0, int pw, int ph, const PlotPanel& p) {
  const Rgb axis{60, 60, 60}, grid{225, 225, 225};
  const int yTicks = std::max(1, p.yTicks), xTicks = std::max(1, p.xTicks);
  for (int i = 0; i <= yTicks; ++i) {
    const int y = y0 + ph - ph * i / yTicks;
    cv.line(x0, y, x0 + pw, y, grid);
    const std::string label = fmt::format("{:.{}f}", p.yLo + (p.yHi - p.yLo) * i / yTicks, std::max(0, p.yDecimals));
    cv.text(x0 - 8 * int(label.size()) - 6, y - 5, label, axis);
  }
  for (int i = 0; i <= xTicks; ++i) {
    const int x = x0 + pw * i / xTicks;
    cv.line(x, y0, x, y0 + ph, grid);
    const std::string label = fmt::format("{:.{}f}", p.xLo + (p.xHi - p.xLo) * i / xTicks, std::max(0, p.xDecimals));
    cv.text(x - 4 * int(label.size()), y0 + ph + 8, label, axis);
  }
  cv.line(x0, y0, x0, y0 + ph, axis);
  cv.line(x0, y0 + ph, x0 + pw, y0 + ph, axis);
  auto X = [&](double v) { return x0 + double(pw) * (std::clamp(v, p.xLo, p.xHi) - p.xLo) / std::max(1e-300, p.xHi - p.xLo); };
  auto Y = [&](double v) { return y0 + ph - double(ph) * (std::clamp(v, p.yLo, p.yHi) - p.yLo) / std::max(1e-300, p.yHi - p.yLo); };
  for (const PlotSeries& s : p.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      if (i > 0 && std::isfinite(s.x[i - 1]) && std::isfinite(s.y[i - 1])) {
        if (s.steps) {
          cv.line(X(s.x[i - 1]), Y(s.y[i - 1]), X(s.x[i]), Y(s.y[i - 1]), s.colour);
          cv.line(X(s.x[i]), Y(s.y[i - 1]), X(s.x[i]), Y(s.y[i]), s.colour);
        } else {
          cv.line(X(s.x[i - 1]), Y(s.y[i - 1]), X(s.x[i]), Y(s.y[i]), s.colour);
        }
      }
      if (s.markers) cv.line(X(s.x[i]) - 2, Y(s.y[i]), X(s.x[i]) + 2, Y(s.y[i]), s.colour);
    }
  }
}

}  // namespace

void writeLinePlot(const std::filesystem::path& path, int width, int height, const std::vector<PlotPanel>& panels) {
  if (panels.empty() || width < 120 * int(panels.size()) || height < 80 || width > 8192 || height > 8192)
    fail(path.string(), "plot of {} panels cannot be {} x {} px", panels.size(), width, height);
  Canvas cv(width, height);
  const int n = int(panels.size()), cell = width / n;
  const int left = 64, right = 24, top = 20, bottom = 40;  // right: room for the last x label
  for (int i = 0; i < n; ++i) drawPanel(cv, i * cell + left, top, cell - left - right, height - top - bottom, panels[size_t(i)]);
  io::writeImage(path, cv.w, cv.h, 3, cv.px.data());
}

}  // namespace prolit::lit
