// Detection from a segmentation and centre votes (estimator-spec 4.2), on synthetic inputs whose
// right answer is known: two touching discs voting for their own centres split into two parts at
// those centres; one disc whose votes form two bumps with a shallow saddle between them stays whole
// (and splits under the spec's plain mode rule); a speck below the area limit and a 1-px line
// vanish; a hole is filled.
#include <prolit/estimator/detection.h>

#include <gtest/gtest.h>

#include <cmath>

namespace prolit::lit {
namespace {

Segmentation blank(int w, int h) {
  Segmentation s;
  s.width = w;
  s.height = h;
  s.labels.assign(size_t(w) * h, kLabelBackground);
  s.centres.assign(size_t(w) * h * 2, 0.0f);
  s.confidence.assign(size_t(w) * h, 0.0f);
  return s;
}

void disc(Segmentation& s, Vec2d c, double r, Vec2d vote) {
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      const double d = std::hypot(x - c.x(), y - c.y());
      if (d > r) continue;
      const size_t i = size_t(y) * s.width + x;
      s.labels[i] = d > r - 2 ? kLabelBoundary : kLabelTransparent;
      s.centres[2 * i] = float(vote.x() + 0.3 * std::sin(x * 1.7));  // a little scatter
      s.centres[2 * i + 1] = float(vote.y() + 0.3 * std::cos(y * 1.3));
      s.confidence[i] = 0.8f;
    }
}

TEST(Detection, TouchingObjectsSplitAtTheirVotedCentres) {
  Segmentation s = blank(120, 80);
  disc(s, {40, 40}, 20, {40, 40});
  disc(s, {75, 40}, 18, {75, 40});  // overlaps the first: one connected component
  const auto d = findDetections(s);
  ASSERT_EQ(d.size(), 2u);
  const bool firstLeft = d[0].centre.x() < d[1].centre.x();
  const MaskComponent& left = d[firstLeft ? 0 : 1];
  const MaskComponent& right = d[firstLeft ? 1 : 0];
  EXPECT_NEAR(left.centre.x(), 40, 0.5);
  EXPECT_NEAR(left.centre.y(), 40, 0.5);
  EXPECT_NEAR(right.centre.x(), 75, 0.5);
  // The parts cover the component (less the few tip pixels the 3x3 opening removes) and do not
  // overlap; the split lies between the two centres.
  for (size_t i = 0; i < left.mask.pixels.size(); ++i) ASSERT_FALSE(left.mask.pixels[i] && right.mask.pixels[i]);
  EXPECT_NEAR(double(left.mask.count() + right.mask.count()), [&] {
    int64_t n = 0;
    for (uint8_t l : s.labels) n += l != kLabelBackground;
    return double(n);
  }(), 8.0);
  EXPECT_LT(left.box.x1, 70);
  EXPECT_GT(right.box.x0, 45);
  EXPECT_NEAR(left.confidence, 0.8, 1e-6);
  EXPECT_GT(left.boundary.count(), 0);
}

TEST(Detection, OneObjectWhoseVotesFormTwoBumpsIsNotSplit) {
  // Left half votes 6 px left of the centre, right half 6 px right: at the 4 px bandwidth the vote
  // density has two peaks of 1 + exp(-144 / 32) = 1.01 (per unit mass) and 2 exp(-36 / 32) = 0.65
  // midway, a saddle at 0.64 of the peaks: above the default valley ratio of 0.4.
  Segmentation s = blank(224, 224);  // the bandwidth is 4 px at this width
  disc(s, {112, 112}, 25, {112, 112});
  for (int y = 0; y < 224; ++y)
    for (int x = 0; x < 224; ++x) s.centres[2 * (size_t(y) * 224 + x)] += x < 112 ? -6.0f : 6.0f;
  const auto merged = findDetections(s);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_NEAR(std::abs(merged[0].centre.x() - 112), 6, 0.5);  // the denser bump's mode
  DetectionOptions specRule;
  specRule.valleyRatio = 0;  // every mode with enough votes is an object
  EXPECT_EQ(findDetections(s, specRule).size(), 2u);
  DetectionOptions strict;
  strict.valleyRatio = 0.7;  // a saddle at 0.64 of the peaks is a valley at this ratio
  EXPECT_EQ(findDetections(s, strict).size(), 2u);
}

TEST(Detection, SpecksAndThinLinesVanishAndHolesAreFilled) {
  Segmentation s = blank(100, 100);
  disc(s, {50, 50}, 15, {50, 50});
  for (int y = 48; y <= 52; ++y)
    for (int x = 48; x <= 52; ++x) s.labels[size_t(y) * 100 + x] = kLabelBackground;  // a hole
  s.labels[size_t(5) * 100 + 5] = kLabelTransparent;                                   // a speck
  for (int x = 70; x < 99; ++x) s.labels[size_t(90) * 100 + x] = kLabelTransparent;    // a 1-px line
  const auto d = findDetections(s);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].mask.at(50, 50), 1);  // filled
  EXPECT_EQ(d[0].mask.at(5, 5), 0);
  EXPECT_NEAR(d[0].centre.x(), 50, 0.5);
}

TEST(Detection, MorphologyKeepsTheBorderAndFillsOnlyEnclosedHoles) {
  Mask m(10, 10);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 4; ++x) m.at(x, y) = 1;  // touches the left border
  EXPECT_EQ(erode3x3(m).at(0, 5), 1);            // no erosion from outside the image
  EXPECT_EQ(erode3x3(m).at(3, 5), 0);
  EXPECT_EQ(dilate3x3(m).at(4, 5), 1);
  Mask ring(10, 10);
  for (int y = 2; y <= 7; ++y)
    for (int x = 2; x <= 7; ++x) ring.at(x, y) = (x == 2 || x == 7 || y == 2 || y == 7);
  const Mask filled = fillHoles(ring);
  EXPECT_EQ(filled.at(4, 4), 1);
  EXPECT_EQ(filled.at(0, 0), 0);
}

}  // namespace
}  // namespace prolit::lit
