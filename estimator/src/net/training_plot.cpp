#include <prolit/estimator/net/training_plot.h>

#include <prolit/io/image_io.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>

namespace prolit::lit {

namespace {

// 3x5 bitmap digits for tick labels: rows top to bottom, 3 bits each (MSB left).
const std::array<std::array<uint8_t, 5>, 12> kGlyphs = {{
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1}, {7, 4, 7, 1, 7},
    {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}, {0, 0, 0, 0, 2}, {0, 0, 7, 0, 0},  // '.', '-'
}};

struct Canvas {
  int w, h;
  std::vector<uint8_t> px;
  Canvas(int width, int height) : w(width), h(height), px(size_t(width) * height * 3, 255) {}
  void set(int x, int y, std::array<uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::copy(c.begin(), c.end(), px.begin() + ptrdiff_t((size_t(y) * w + x) * 3));
  }
  void line(double x0, double y0, double x1, double y1, std::array<uint8_t, 3> c) {
    const int n = int(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    for (int i = 0; i <= n; ++i) {
      const double t = double(i) / n;
      const int x = int(std::lround(x0 + t * (x1 - x0))), y = int(std::lround(y0 + t * (y1 - y0)));
      set(x, y, c);
      set(x + 1, y, c);
      set(x, y + 1, c);
    }
  }
  void text(int x, int y, const std::string& s, std::array<uint8_t, 3> c) {  // 2x scaled glyphs, 8 px advance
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

// One panel: axes box at (x0, y0) size (pw, ph), y range [lo, hi], epochs 1..n.
void panel(Canvas& cv, int x0, int y0, int pw, int ph, double lo, double hi, int n,
           const std::vector<std::pair<std::vector<double>, std::array<uint8_t, 3>>>& series) {
  const std::array<uint8_t, 3> axis{60, 60, 60}, grid{225, 225, 225};
  for (int i = 0; i <= 4; ++i) {
    const int y = y0 + ph - ph * i / 4;
    cv.line(x0, y, x0 + pw, y, grid);
    cv.text(x0 - 44, y - 5, fmt::format("{:.2f}", lo + (hi - lo) * i / 4), axis);
  }
  cv.line(x0, y0, x0, y0 + ph, axis);
  cv.line(x0, y0 + ph, x0 + pw, y0 + ph, axis);
  cv.text(x0 - 4, y0 + ph + 8, "1", axis);
  cv.text(x0 + pw - 8 * int(std::to_string(n).size()) + 4, y0 + ph + 8, std::to_string(n), axis);
  auto X = [&](int i) { return x0 + (n > 1 ? double(pw) * i / (n - 1) : pw / 2.0); };
  auto Y = [&](double v) { return y0 + ph - double(ph) * (std::clamp(v, lo, hi) - lo) / std::max(1e-12, hi - lo); };
  for (const auto& [values, colour] : series)
    for (int i = 0; i < int(values.size()); ++i) {
      if (!std::isfinite(values[size_t(i)])) continue;
      if (i > 0 && std::isfinite(values[size_t(i) - 1])) cv.line(X(i - 1), Y(values[size_t(i) - 1]), X(i), Y(values[size_t(i)]), colour);
      cv.line(X(i) - 2, Y(values[size_t(i)]), X(i) + 2, Y(values[size_t(i)]), colour);
    }
}

}  // namespace

void writeTrainingPlot(const std::filesystem::path& path, const std::vector<EpochRecord>& history) {
  Canvas cv(720, 300);
  const int n = std::max<int>(1, int(history.size()));
  std::vector<double> loss, seg, miou, bf;
  double hi = 0;
  for (const EpochRecord& e : history) {
    loss.push_back(e.loss);
    seg.push_back(e.segLoss);
    miou.push_back(e.valMiou);
    bf.push_back(e.valMeanBf);
    if (std::isfinite(e.loss)) hi = std::max(hi, e.loss);
  }
  // Left: total loss (blue) and segmentation loss (orange); right: val mIoU (green), mean BF (purple).
  panel(cv, 60, 20, 280, 240, 0.0, hi > 0 ? hi * 1.05 : 1.0, n, {{loss, {31, 119, 180}}, {seg, {255, 127, 14}}});
  panel(cv, 420, 20, 280, 240, 0.0, 1.0, n, {{miou, {44, 160, 44}}, {bf, {148, 103, 189}}});
  io::writeImage(path, cv.w, cv.h, 3, cv.px.data());
}

}  // namespace prolit::lit
