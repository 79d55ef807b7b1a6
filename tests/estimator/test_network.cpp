// The stage-1 network (estimator-spec 2-3): the view grouping of the light-field filters, the
// light-field-consistent augmentation, the losses, the model folder and training reproducibility.
// Built and run with libtorch only (the Release build; Debian's libtorch has no sanitizer build).
#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/estimator/net/lit_network.h>
#include <prolit/estimator/net/mask_classifier.h>
#include <prolit/estimator/net/model.h>
#include <prolit/estimator/net/network_stage1.h>
#include <prolit/estimator/net/seg_eval.h>
#include <prolit/estimator/net/train.h>
#include <prolit/generator/dataset.h>
#include <prolit/io/files.h>
#include <prolit/io/image_io.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <set>

namespace prolit::lit {
namespace {

namespace fs = std::filesystem;

// Slices of a [1, F, D, H, W] bank output that differ from the bank's output for a zero input
// (the banks have no bias, so a zero input gives zero).
std::vector<int> activeSlices(const torch::Tensor& t) {
  std::vector<int> r;
  for (int d = 0; d < t.size(2); ++d)
    if (t.select(2, d).abs().max().item<float>() > 0) r.push_back(d);
  return r;
}

TEST(FrontEnd, EachViewReachesExactlyItsRowInSepiAndItsColumnInTepi) {
  torch::manual_seed(3);
  for (auto [rows, cols] : {std::pair{5, 5}, std::pair{3, 4}}) {
    NetworkConfig c;
    c.arch = "lit-xs";
    c.rigRows = rows;
    c.rigCols = cols;
    LightFieldFrontEnd fe(c);
    torch::NoGradGuard g;
    for (int k = 0; k < rows * cols; ++k) {
      torch::Tensor x = torch::zeros({1, 3, rows * cols, 8, 8});
      x.select(2, k).copy_(torch::rand({1, 3, 8, 8}) + 0.1);
      const FilterBankOutputs b = fe->filterBanks(x);
      ASSERT_EQ(b.af.size(2), 1);
      ASSERT_EQ(b.sepi.size(2), rows);  // one output slice per angular row
      ASSERT_EQ(b.tepi.size(2), cols);  // one per angular column (dilation = cols)
      EXPECT_EQ(activeSlices(b.af), std::vector<int>{0});
      EXPECT_EQ(activeSlices(b.sepi), std::vector<int>{k / cols}) << rows << "x" << cols << " view " << k;
      EXPECT_EQ(activeSlices(b.tepi), std::vector<int>{k % cols}) << rows << "x" << cols << " view " << k;
    }
    // Fused width: AF + sEPI * rows + tEPI * cols (LIT-XS: 8 + 4 rows + 4 cols).
    EXPECT_EQ(fe->outChannels(), 8 + 4 * rows + 4 * cols);
  }
}

TEST(FrontEnd, TwoDUsesOnlyTheCentreView) {
  NetworkConfig c;
  c.arch = "lit-xs";
  c.frontEnd = "2d";
  LightFieldFrontEnd fe(c);
  torch::Tensor x = torch::rand({1, 3, 25, 8, 8});
  EXPECT_TRUE(torch::equal(fe->forward(x), x.select(2, 12)));
}

TEST(Network, ShapesAndRefusedInputs) {
  torch::manual_seed(1);
  for (const char* fe : {"lf", "af", "2d"}) {
    NetworkConfig c;
    c.arch = "lit-xs";
    c.frontEnd = fe;
    LitNetwork net(c);
    net->eval();
    torch::NoGradGuard g;
    const NetworkOutput o = net->forward(torch::rand({2, 3, 25, 37, 45}));  // odd sizes unpool back exactly
    EXPECT_EQ(o.seg.sizes().vec(), (std::vector<int64_t>{2, 3, 37, 45})) << fe;
    EXPECT_EQ(o.offset.sizes().vec(), (std::vector<int64_t>{2, 2, 37, 45}));
    EXPECT_EQ(o.conf.sizes().vec(), (std::vector<int64_t>{2, 1, 37, 45}));
    EXPECT_GT(o.conf.min().item<float>(), 0.0f);
    EXPECT_LT(o.conf.max().item<float>(), 1.0f);
    EXPECT_THROW(net->forward(torch::rand({1, 3, 24, 32, 32})), Error);  // 24 views for a 5x5 model
  }
  NetworkConfig bad;
  bad.arch = "vgg";
  EXPECT_THROW(bad.check("test"), Error);
  bad.arch = "lit-s";
  bad.frontEnd = "epi";
  EXPECT_THROW(bad.check("test"), Error);
  // A class head of K classes: K more logits per pixel from the vote decoder, the rest unchanged.
  NetworkConfig head;
  head.arch = "lit-xs";
  head.objectClasses = 4;
  LitNetwork withHead(head);
  withHead->eval();
  {
    torch::NoGradGuard g;
    const NetworkOutput o = withHead->forward(torch::rand({2, 3, 25, 37, 45}));
    EXPECT_EQ(o.classLogits.sizes().vec(), (std::vector<int64_t>{2, 4, 37, 45}));
    EXPECT_EQ(o.offset.sizes().vec(), (std::vector<int64_t>{2, 2, 37, 45}));
  }
  head.objectClasses = 1001;
  EXPECT_THROW(head.check("test"), Error);
  head.objectClasses = -1;
  EXPECT_THROW(head.check("test"), Error);
  // LIT-S has the spec's ~1.8 M parameters (spec 3.6 table).
  NetworkConfig s;
  LitNetwork litS(s);
  EXPECT_GT(litS->parameterCount(), 1'500'000);
  EXPECT_LT(litS->parameterCount(), 2'100'000);
}

// A synthetic Lambertian plane with disparity d px per view step: view (r, c) sees the texture
// shifted by -d * (c - 2) in x and -d * (r - 2) in y (the rig's sign: +1 col moves a point by -d).
LightFieldExample texturedPlane(int size, int d) {
  LightFieldExample ex;
  ex.rows = ex.cols = 5;
  ex.width = ex.height = size;
  ex.rgb.resize(size_t(size) * size * 3 * 25);
  auto texture = [](int x, int y) { return uint8_t((x * 37 + y * 91 + (x * y) % 13 * 17) % 251); };
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c)
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
          const uint8_t v = texture(x + d * (c - 2) + 40, y + d * (r - 2) + 40);
          for (int ch = 0; ch < 3; ++ch) ex.rgb[((size_t(r * 5 + c) * size + y) * size + x) * 3 + ch] = uint8_t(v + 50 * ch);
        }
  return ex;
}

// The integer shift s in [-4, 4] for which view b(x) best matches view a(x + s) along `axis`
// (3 = x, 2 = y) of a [3, V, H, W] tensor.
int bestShift(const torch::Tensor& t, int a, int b, int axis) {
  int best = 0;
  double bestCost = 1e300;
  const int64_t n = t.size(axis);
  for (int s = -4; s <= 4; ++s) {
    const torch::Tensor va = t.select(1, a).narrow(axis - 1, 4 + s, n - 8), vb = t.select(1, b).narrow(axis - 1, 4, n - 8);
    const double cost = (va - vb).pow(2).mean().item<double>();
    if (cost < bestCost) {
      bestCost = cost;
      best = s;
    }
  }
  return best;
}

TEST(Augmentation, FlipsAndTransposeRemapTheViewGridSoEpiSlopesKeepTheirSign) {
  const LightFieldExample ex = texturedPlane(40, 2);
  const torch::Tensor plain = augmentedInput(ex, Augmentation::identity(ex));
  // In the original, the next column's view is the centre view shifted by the disparity.
  const int dx = bestShift(plain, 12, 13, 3), dy = bestShift(plain, 12, 17, 2);
  ASSERT_EQ(dx, 2);
  ASSERT_EQ(dy, 2);
  for (int mode = 1; mode < 8; ++mode) {
    Augmentation a = Augmentation::identity(ex);
    a.flipX = mode & 1;
    a.flipY = mode & 2;
    a.transpose = mode & 4;
    const torch::Tensor t = augmentedInput(ex, a);
    EXPECT_EQ(bestShift(t, 12, 13, 3), dx) << "mode " << mode;
    EXPECT_EQ(bestShift(t, 12, 17, 2), dy) << "mode " << mode;
  }
  // The check can fail: flipping the pixels without remapping the views reverses the slope.
  const torch::Tensor wrong = plain.flip({3});
  EXPECT_EQ(bestShift(wrong, 12, 13, 3), -dx);
}

TEST(Augmentation, CentreTargetsMoveWithThePixels) {
  LightFieldExample ex = texturedPlane(40, 0);
  ex.seg.assign(40 * 40, 0);
  ex.centre.assign(40 * 40 * 2, std::nanf(""));
  const Vec2d g(17.25, 9.5);  // the object's true centre (source image px)
  for (int y = 5; y < 15; ++y)
    for (int x = 12; x < 22; ++x) {
      ex.seg[size_t(y * 40 + x)] = kLabelTransparent;
      ex.centre[size_t(y * 40 + x) * 2] = float(g.x());
      ex.centre[size_t(y * 40 + x) * 2 + 1] = float(g.y());
    }
  for (int mode = 0; mode < 8; ++mode) {
    Augmentation a = Augmentation::identity(ex);
    a.cropX = 3;
    a.cropY = 1;
    a.cropWidth = a.cropHeight = 32;
    a.flipX = mode & 1;
    a.flipY = mode & 2;
    a.transpose = mode & 4;
    const Targets t = augmentedTargets(ex, a, 40, 40);
    // Where the true centre lands in the output: crop, transpose, then flips.
    double ox = g.x() - a.cropX, oy = g.y() - a.cropY;
    if (a.transpose) std::swap(ox, oy);
    if (a.flipX) ox = 31 - ox;
    if (a.flipY) oy = 31 - oy;
    int masked = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        if (!t.mask[y][x].item<bool>()) continue;
        ++masked;
        EXPECT_NEAR(x + 40 * t.offset[0][y][x].item<float>(), ox, 1e-4) << mode;
        EXPECT_NEAR(y + 40 * t.offset[1][y][x].item<float>(), oy, 1e-4) << mode;
        EXPECT_EQ(t.seg[y][x].item<int64_t>(), kLabelTransparent);
      }
    EXPECT_EQ(masked, 100) << mode;
  }
}

TEST(Augmentation, ClassTargetsFollowThePixelsAndUnlistedClassesHaveNone) {
  LightFieldExample ex = texturedPlane(40, 0);
  ex.seg.assign(40 * 40, 0);
  ex.centre.assign(40 * 40 * 2, std::nanf(""));
  ex.classId.assign(40 * 40, 0);
  // Two objects: class id 7 on the left block (one boundary row), class id 9 (not in the list) on the right.
  for (int y = 5; y < 15; ++y)
    for (int x = 4; x < 10; ++x) {
      ex.seg[size_t(y * 40 + x)] = y == 5 ? kLabelBoundary : kLabelTransparent;
      ex.classId[size_t(y * 40 + x)] = 7;
      ex.seg[size_t(y * 40 + x + 20)] = kLabelTransparent;
      ex.classId[size_t(y * 40 + x + 20)] = 9;
    }
  const std::vector<ObjectClass> classes{{"jar", 3}, {"cup", 7}};
  for (int mode = 0; mode < 8; ++mode) {
    Augmentation a = Augmentation::identity(ex);
    a.cropX = 2;
    a.cropY = 1;
    a.cropWidth = a.cropHeight = 36;
    a.flipX = mode & 1;
    a.flipY = mode & 2;
    a.transpose = mode & 4;
    const Targets t = augmentedTargets(ex, a, 40, 40, classes);
    ASSERT_TRUE(t.objectClass.defined());
    int cup = 0;
    for (int y = 0; y < 36; ++y)
      for (int x = 0; x < 36; ++x) {
        // The source pixel of output (x, y): undo the flips, the transpose, then the crop.
        const int xf = a.flipX ? 35 - x : x, yf = a.flipY ? 35 - y : y;
        const int sx = 2 + (a.transpose ? yf : xf), sy = 1 + (a.transpose ? xf : yf);
        const int64_t want = ex.classId[size_t(sy * 40 + sx)] == 7 ? 1 : kNoClassTarget;
        EXPECT_EQ(t.objectClass[y][x].item<int64_t>(), want) << mode << " " << x << " " << y;
        cup += want == 1;
      }
    EXPECT_EQ(cup, 60) << mode;  // the whole left block, boundary row included
  }
  EXPECT_FALSE(augmentedTargets(ex, Augmentation::identity(ex), 40, 40).objectClass.defined());
}

TEST(Loss, MatchesTheSpecFormulasOnAHandCase) {
  // One image of 1x2 pixels: pixel 0 masked with offset error (0.1, -0.2), pixel 1 unmasked.
  NetworkOutput out;
  out.seg = torch::tensor({0.0f, 0.0f, 2.0f, 0.0f, 0.0f, 0.0f}).reshape({1, 3, 1, 2});
  out.offset = torch::tensor({0.1f, 5.0f, -0.2f, 5.0f}).reshape({1, 2, 1, 2});
  out.conf = torch::tensor({0.5f, 0.9f}).reshape({1, 1, 1, 2});
  Targets t;
  t.seg = torch::tensor({int64_t(1), int64_t(0)}).reshape({1, 1, 2});
  t.offset = torch::zeros({1, 2, 1, 2});
  t.mask = torch::tensor({true, false}).reshape({1, 1, 2});
  LossWeights w;
  const LossTerms l = litLoss(out, t, w);
  // CE: pixel 0 logits (0, 2, 0) true class 1 -> -log(e^2 / (2 + e^2)); pixel 1 logits (0, 0, 0)
  // true class 0 -> log 3; equal weights: the mean.
  const double ce = 0.5 * (-std::log(std::exp(2.0) / (2 + std::exp(2.0))) + std::log(3.0));
  EXPECT_NEAR(l.seg.item<double>(), ce, 1e-6);
  EXPECT_NEAR(l.pos.item<double>(), (0.1 + 0.2) / 2, 1e-6);
  EXPECT_NEAR(l.conf.item<double>(), std::abs(0.5 - std::exp(-std::hypot(0.1, 0.2))), 1e-6);
  EXPECT_NEAR(l.total.item<double>(), ce + 8 * 0.15 + 2 * std::abs(0.5 - std::exp(-std::hypot(0.1, 0.2))), 1e-5);
  EXPECT_EQ(l.objectClass.item<double>(), 0.0);  // no class head
  // A class head of 2 classes: pixel 0 logits (1, 0) with target class 0, pixel 1 without a target.
  out.classLogits = torch::tensor({1.0f, 7.0f, 0.0f, -7.0f}).reshape({1, 2, 1, 2});
  t.objectClass = torch::tensor({int64_t(0), kNoClassTarget}).reshape({1, 1, 2});
  w.objectClass = 0.5;
  const LossTerms lc = litLoss(out, t, w);
  const double cls = -std::log(std::exp(1.0) / (std::exp(1.0) + 1));
  EXPECT_NEAR(lc.objectClass.item<double>(), cls, 1e-6);
  EXPECT_NEAR(lc.total.item<double>(), l.total.item<double>() + 0.5 * cls, 1e-5);
  // No pixel with a class target: the term is 0, not NaN.
  t.objectClass = torch::full({1, 1, 2}, kNoClassTarget, torch::kInt64);
  EXPECT_EQ(litLoss(out, t, w).objectClass.item<double>(), 0.0);
}

TEST(ClassHead, MaskProbabilitiesAreThePixelMeanAndTheSourceIsChosenOrRefused) {
  Segmentation seg;
  seg.width = 3;
  seg.height = 1;
  seg.labels = {1, 1, 0};
  seg.objectClasses = 2;
  seg.classProbability = {0.2f, 0.8f, 0.6f, 0.4f, 1.0f, 0.0f};
  Mask m(3, 1);
  m.pixels = {1, 1, 0};
  const std::vector<double> p = maskClassProbabilities(seg, m);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NEAR(p[0], 0.4, 1e-7);
  EXPECT_NEAR(p[1], 0.6, 1e-7);
  EXPECT_THROW(maskClassProbabilities(seg, Mask(3, 1)), Error);   // empty mask
  EXPECT_THROW(maskClassProbabilities(seg, Mask(2, 1)), Error);   // another size
  seg.objectClasses = 0;
  EXPECT_THROW(maskClassProbabilities(seg, m), Error);            // no head
  EXPECT_EQ(parseClassSource("auto", true, "x"), ClassSource::Head);
  EXPECT_EQ(parseClassSource("auto", false, "x"), ClassSource::Classifier);
  EXPECT_EQ(parseClassSource("classifier", true, "x"), ClassSource::Classifier);
  EXPECT_THROW(parseClassSource("head", false, "x"), Error);
  EXPECT_THROW(parseClassSource("net", true, "x"), Error);
}

// The classifier's input: the mask in channel 0 and, with the colour, the centre view's RGB / 255
// of the same crop pixels in channels 1-3 (a wrong-sized view is refused); the sidecar's "input"
// picks the channels, an unknown one is refused naming classifier.json, a missing one means mask.
TEST(MaskClassifier, ColourChannelsAreTheCropsPixelsAndTheSidecarNamesTheInput) {
  const int w = 40, h = 30;
  Mask mask(w, h);
  for (int y = 10; y < 20; ++y)
    for (int x = 12; x < 22; ++x) mask.at(x, y) = 1;
  std::vector<uint8_t> rgb(size_t(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) rgb[(size_t(y) * w + x) * 3 + c] = uint8_t((x * 7 + y * 3 + c * 50) % 256);
  const CentreViewRgb view{rgb.data(), w, h};
  const Box box = mask.bounds();
  const auto [plain, ps] = maskNetInput(mask, box);
  const auto [coloured, cs] = maskNetInput(mask, box, &view);
  ASSERT_EQ(plain.size(0), 1);
  ASSERT_EQ(coloured.size(0), 4);
  EXPECT_TRUE(torch::equal(plain[0], coloured[0]));
  EXPECT_TRUE(torch::equal(ps, cs));
  // The crop is the 10 x 10 box padded to 12 x 12 around its centre: input pixel (i, j) samples
  // image pixel floor(16.5 + 0.5 - 6 + (i + 0.5) * 12 / 64) (x; y likewise about 14.5), the same for the mask and the colour.
  for (int j : {0, 20, 63})
    for (int i : {0, 31, 63}) {
      const int x = int(std::floor(16.5 + 0.5 - 6.0 + (i + 0.5) * 12.0 / 64)), y = int(std::floor(14.5 + 0.5 - 6.0 + (j + 0.5) * 12.0 / 64));
      EXPECT_EQ(coloured[0][j][i].item<float>(), float(mask.at(x, y)));
      for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(coloured[1 + c][j][i].item<float>(), float(rgb[(size_t(y) * w + x) * 3 + c]) / 255.0f);
    }
  std::vector<uint8_t> small(size_t(w - 1) * h * 3);
  const CentreViewRgb wrong{small.data(), w - 1, h};
  EXPECT_THROW(maskNetInput(mask, box, &wrong), Error);

  // Sidecar round trip through a folder: "input" read back; unknown refused; absent = mask.
  const testing::TempDir scratch("classifier_input");
  const fs::path& dir = scratch.path();
  MaskNet net(3, 4);
  const std::string bytes = moduleBytes(*net);
  io::writeFileAtomic(dir / "classifier.pt", bytes);
  Sha256 hash;
  hash.update(bytes);
  auto writeSidecar = [&](const nlohmann::json& input) {
    nlohmann::json j{{"format", "prolit-mask-classifier"}, {"format_version", 1},
                     {"classes", {{{"name", "a"}, {"class_id", 1}}, {{"name", "b"}, {"class_id", 2}}, {{"name", "c"}, {"class_id", 3}}}},
                     {"weights", {{"file", "classifier.pt"}, {"sha256", hash.hexDigest()}}}};
    if (!input.is_null()) j["input"] = input;
    io::writeFileAtomic(dir / "classifier.json", j.dump());
  };
  writeSidecar("mask+colour");
  MaskClassifier c = loadMaskClassifier(dir);
  EXPECT_EQ(c.input, ClassifierInput::MaskAndColour);
  EXPECT_EQ(c.classify(mask, box, 0.0, &view).probability.size(), 4u);
  EXPECT_THROW(c.classify(mask, box, 0.0), Error);  // no colour for a colour classifier
  writeSidecar("depth");
  try {
    loadMaskClassifier(dir);
    ADD_FAILURE() << "an unknown input was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("classifier.json"), std::string::npos) << e.what();
  }
  writeSidecar(nullptr);  // an older classifier: mask only, so 4-channel weights do not load
  EXPECT_THROW(loadMaskClassifier(dir), Error);
}

TEST(ClassWeights, AuthorsRuleAndNoTransparentPixels) {
  const auto w = classWeights({9000, 900, 100});
  // boundary count := background / 50 = 180; w_c = total / n_c, total = 9000 + 900 + 180.
  EXPECT_NEAR(w[2] / w[0], 50.0, 1e-4);
  EXPECT_NEAR(w[1] / w[0], 10.0, 1e-4);
  EXPECT_NEAR((w[0] + w[1] + w[2]) / 3, 1.0, 1e-5);
  EXPECT_THROW(classWeights({1000, 0, 0}), Error);
}

// A 4 x 4 image whose prediction gets `wrong` of its 8 transparent pixels wrong (called background).
std::pair<Segmentation, LightFieldExample> scoredImage(int wrong) {
  LightFieldExample t;
  t.rows = t.cols = 1;
  t.width = t.height = 4;
  t.seg.assign(16, kLabelBackground);
  for (int i = 0; i < 8; ++i) t.seg[size_t(i)] = kLabelTransparent;
  t.centre.assign(32, std::nanf(""));
  Segmentation p;
  p.width = p.height = 4;
  p.labels = t.seg;
  for (int i = 0; i < wrong; ++i) p.labels[size_t(i)] = kLabelBackground;
  p.centres.assign(32, 0.0f);
  p.confidence.assign(16, 0.5f);
  return {p, t};
}

TEST(SegmentationScores, TheMiouIntervalResamplesClustersOfImages) {
  // Two clusters, A (perfect: mIoU 1) and B (2 of 8 glass pixels missed: IoU 6/8 and 8/10, mIoU
  // 0.775). A resample is AA, AB, BA or BB, each with probability 1/4, so the 2.5 % and 97.5 %
  // quantiles are the figures of BB and AA themselves.
  const auto [pa, ta] = scoredImage(0);
  const auto [pb, tb] = scoredImage(2);
  SegmentationScores two;
  two.add(pa, ta, {}, 10);
  two.add(pb, tb, {}, 11);
  EXPECT_EQ(two.clusters(), 2u);
  const BootstrapInterval ci = two.meanIouInterval();
  EXPECT_DOUBLE_EQ(ci.low, (6.0 / 8.0 + 8.0 / 10.0) / 2.0);
  EXPECT_DOUBLE_EQ(ci.high, 1.0);
  // The same two images as one sequence: one cluster has no spread to resample, so there is no
  // interval (NaN; the report writes null), never a zero-width one.
  SegmentationScores one;
  one.add(pa, ta, {}, 4);
  one.add(pb, tb, {}, 4);
  const BootstrapInterval point = one.meanIouInterval();
  EXPECT_TRUE(std::isnan(point.low) && std::isnan(point.high));
  EXPECT_TRUE(one.report()["miou_ci95"].is_null());
  // Without a cluster each image is its own; the report carries the interval.
  SegmentationScores own;
  own.add(pa, ta);
  own.add(pb, tb);
  EXPECT_EQ(own.clusters(), 2u);
  EXPECT_EQ(own.report()["miou_ci95"][0].get<double>(), ci.low);
  EXPECT_TRUE(SegmentationScores().report()["miou_ci95"].is_null());
}

// tests/generator/data/small.json with every frame a new scene (sequence of 1), so that 4 frames
// hold objects of several classes (the class head needs more than one); written to `path`.
std::string oneFrameSequences(const fs::path& path) {
  auto j = nlohmann::json::parse(io::readFile(std::string(PROLIT_SOURCE_DIR) + "/tests/generator/data/small.json"));
  j["sequence"]["frames"] = 1;
  fs::create_directories(path.parent_path());
  std::ofstream(path) << j.dump(2);
  return path.string();
}

class NetworkOnFrames : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("prolit_network_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    GenerateOptions o;
    o.scenarioPath = oneFrameSequences(root_ / "scenario.json");
    o.out = (root_ / "ds").string();
    o.frames = 4;
    o.seed = 21;
    generateDataset(o);
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static TrainOptions options(const std::string& name) {
    TrainOptions t;
    t.datasets = {root_ / "ds"};
    t.out = root_ / name;
    t.net.arch = "lit-xs";
    t.epochs = 2;
    t.batch = 2;
    t.crop = 32;
    t.valFraction = 0.25;
    t.threads = 1;
    t.seed = 5;
    t.quiet = true;
    return t;
  }
  static fs::path root_;
};
fs::path NetworkOnFrames::root_;

std::string bytesOf(const fs::path& p) { return io::readFile(p); }

TEST_F(NetworkOnFrames, TrainingIsReproducibleAndResumeContinuesExactly) {
  trainModel(options("a"));
  trainModel(options("b"));
  EXPECT_EQ(bytesOf(root_ / "a" / "model.pt"), bytesOf(root_ / "b" / "model.pt"));
  TrainOptions c = options("c");
  c.stopAfterEpochs = 1;
  EXPECT_EQ(trainModel(c).size(), 1u);
  c.stopAfterEpochs = 0;
  c.resume = true;
  EXPECT_EQ(trainModel(c).size(), 2u);
  EXPECT_EQ(bytesOf(root_ / "a" / "model.pt"), bytesOf(root_ / "c" / "model.pt"));
  // Another seed gives other weights; resuming with other options is refused.
  TrainOptions d = options("d");
  d.seed = 6;
  trainModel(d);
  EXPECT_NE(bytesOf(root_ / "a" / "model.pt"), bytesOf(root_ / "d" / "model.pt"));
  TrainOptions e = options("c");
  e.resume = true;
  e.crop = 16;
  EXPECT_THROW(trainModel(e), Error);
  // An existing folder, or one inside the dataset, is refused before anything is written.
  EXPECT_THROW(trainModel(options("a")), Error);
  TrainOptions inside = options("ds/model");
  EXPECT_THROW(trainModel(inside), Error);
  EXPECT_FALSE(fs::exists(root_ / "ds" / "model"));
}

TEST_F(NetworkOnFrames, ModelFolderRoundTripAndBadFiles) {
  trainModel(options("m"));
  const fs::path m = root_ / "m";
  LoadedModel a = loadModel(m), b = loadModel(m);
  const LightFieldExample ex = readExample(io::readFrameRecord(root_ / "ds" / "frames" / "000000"));
  const Segmentation sa = segment(a, ex), sb = segment(b, ex);
  EXPECT_EQ(sa.labels, sb.labels);
  EXPECT_EQ(sa.centres, sb.centres);
  EXPECT_EQ(a.info.net.arch, "lit-xs");
  EXPECT_EQ(a.info.imageWidth, 48);
  // A 3x3 light field into a 5x5 model.
  EXPECT_THROW(a.info.checkInput(3, 3, "x"), Error);
  LightFieldExample small = ex;
  small.rows = small.cols = 3;
  small.rgb.resize(small.rgb.size() * 9 / 25);
  EXPECT_THROW(segment(a, small), Error);
  // Truncated weights: the hash check names the file.
  const fs::path t = root_ / "truncated";
  fs::create_directories(t);
  fs::copy_file(m / "model.json", t / "model.json");
  const std::string w = bytesOf(m / "model.pt");
  std::ofstream(t / "model.pt", std::ios::binary) << w.substr(0, w.size() / 2);
  try {
    loadModel(t);
    ADD_FAILURE() << "truncated weights loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("model.pt"), std::string::npos) << e.what();
  }
  // A sidecar that claims another architecture for these weights: torch refuses the shapes.
  const fs::path other = root_ / "other";
  fs::create_directories(other);
  fs::copy_file(m / "model.pt", other / "model.pt");
  auto j = nlohmann::json::parse(bytesOf(m / "model.json"));
  j["arch"] = "lit-s";
  std::ofstream(other / "model.json") << j.dump();
  EXPECT_THROW(loadModel(other), Error);
  j["arch"] = "lit-xs";
  j["rig"]["rows"] = 3;
  std::ofstream(other / "model.json", std::ios::trunc) << j.dump();
  EXPECT_THROW(loadModel(other), Error);
  // Not a model folder at all.
  EXPECT_THROW(loadModel(root_ / "ds"), Error);
}

// --init copies a model's weights into a network with a class head: before training it gives the
// source's segmentation, offsets and confidence bit for bit. Training with --class-head records
// the datasets' labelled classes, whose per-pixel targets are the instance label's object class.
TEST_F(NetworkOnFrames, ClassHeadStartsFromAModelAndNamesTheDatasetsClasses) {
  trainModel(options("plain"));
  LoadedModel plain = loadModel(root_ / "plain");
  const io::FrameRecord rec = io::readFrameRecord(root_ / "ds" / "frames" / "000000");
  const LightFieldExample ex = readExample(rec);
  // The class targets: the labelled object's class at its glass pixels, from the label images.
  const io::Image<uint16_t> inst = io::readImage<uint16_t>(rec.labelImage(rec.rig.centreView(), "instance"), 1);
  int64_t glass = 0;
  for (size_t i = 0; i < ex.seg.size(); ++i) {
    int want = 0;
    for (const io::FrameObject& o : rec.objects)
      if (ex.seg[i] != kLabelBackground && o.instanceId == inst.pixels[i]) want = o.classId;
    EXPECT_EQ(int(ex.classId[i]), want) << i;
    glass += want != 0;
  }
  EXPECT_GT(glass, 0);

  NetworkConfig c = plain.info.net;
  c.objectClasses = 3;
  torch::manual_seed(9);
  LitNetwork net(c);
  initialiseFrom(net, plain, "test");
  net->eval();
  {
    torch::NoGradGuard g;
    const torch::Tensor x = augmentedInput(ex, Augmentation::identity(ex)).unsqueeze(0);
    const NetworkOutput a = plain.net->forward(x), b = net->forward(x);
    EXPECT_TRUE(torch::equal(a.seg, b.seg));
    EXPECT_TRUE(torch::equal(a.offset, b.offset));
    EXPECT_TRUE(torch::equal(a.conf, b.conf));
    EXPECT_EQ(b.classLogits.size(1), 3);
  }
  NetworkConfig other = c;
  other.arch = "lit-s";
  LitNetwork wrong(other);
  EXPECT_THROW(initialiseFrom(wrong, plain, "test"), Error);

  TrainOptions o = options("head");
  o.classHead = true;
  o.init = root_ / "plain";
  o.epochs = 1;
  const auto h = trainModel(o);
  ASSERT_EQ(h.size(), 1u);
  EXPECT_TRUE(std::isfinite(h[0].valClassAccuracy));
  EXPECT_GT(h[0].classLoss, 0.0);
  LoadedModel m = loadModel(root_ / "head");
  std::set<std::pair<int, std::string>> truth, named;
  const io::DatasetRecord ds = io::readDatasetRecord(root_ / "ds");
  for (int64_t k : ds.frames)
    for (const io::FrameObject& ob : io::readFrameRecord(ds.frameDir(k)).objects) truth.insert({ob.classId, ob.className});
  for (const ObjectClass& oc : m.info.objectClasses) named.insert({oc.classId, oc.name});
  EXPECT_EQ(named, truth);
  EXPECT_EQ(m.info.net.objectClasses, int(truth.size()));
  const Segmentation seg = segment(m, ex);
  ASSERT_EQ(seg.objectClasses, int(truth.size()));
  for (size_t i = 0; i < seg.labels.size(); i += 97) {
    double sum = 0;
    for (int k = 0; k < seg.objectClasses; ++k) sum += seg.classProbability[i * size_t(seg.objectClasses) + size_t(k)];
    EXPECT_NEAR(sum, 1.0, 1e-5);
  }
  SegmentationScores scores;
  scores.add(seg, ex, m.info.objectClasses);
  EXPECT_EQ(scores.report()["object_class"]["pixels"].get<int64_t>(), glass);
  // The training record names the start model; resuming with another start is refused.
  const auto sidecar = nlohmann::json::parse(bytesOf(root_ / "head" / "model.json"));
  EXPECT_EQ(sidecar["training"]["init"]["weights_sha256"], plain.info.weightsSha256);
  TrainOptions again = o;
  again.resume = true;
  again.epochs = 2;
  again.init.clear();
  EXPECT_THROW(trainModel(again), Error);
  // A sidecar whose class list repeats a class, or has an id below 1, is refused naming model.json.
  for (int variant = 0; variant < 2; ++variant) {
    const fs::path bad = root_ / ("badclasses" + std::to_string(variant));
    fs::create_directories(bad);
    fs::copy_file(root_ / "head" / "model.pt", bad / "model.pt", fs::copy_options::overwrite_existing);
    auto j = sidecar;
    if (variant == 0)
      j["object_classes"].push_back(j["object_classes"][0]);
    else
      j["object_classes"][0]["class_id"] = 0;
    std::ofstream(bad / "model.json", std::ios::trunc) << j.dump();
    try {
      loadModel(bad);
      ADD_FAILURE() << "bad object_classes loaded (variant " << variant << ")";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("model.json"), std::string::npos) << e.what();
    }
  }
}

// The light field under one light-field-consistent flip or transpose, built here from the
// definition rather than with training_data.cpp's map: a flip mirrors every view and reverses the
// view grid along that axis; a transpose swaps x with y and rows with columns.
LightFieldExample mirrored(const LightFieldExample& ex, bool flipX, bool transpose) {
  LightFieldExample out = ex;
  const int w = ex.width, h = ex.height;
  for (int r = 0; r < ex.rows; ++r)
    for (int c = 0; c < ex.cols; ++c)
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const int sr = transpose ? c : r, sc = transpose ? r : (flipX ? ex.cols - 1 - c : c);
          const int sx = transpose ? y : (flipX ? w - 1 - x : x), sy = transpose ? x : y;
          for (int k = 0; k < 3; ++k)
            out.rgb[((size_t(r * ex.cols + c) * h + y) * w + x) * 3 + k] = ex.rgb[((size_t(sr * ex.cols + sc) * h + sy) * w + sx) * 3 + k];
        }
  out.seg.clear();
  out.centre.clear();
  out.classId.clear();
  return out;
}

TEST_F(NetworkOnFrames, TestTimeAugmentationAveragesOverTheFlipGroupSoItsOutputsMoveWithTheLightField) {
  TrainOptions o = options("tta");
  o.classHead = true;
  o.epochs = 1;
  trainModel(o);
  LoadedModel m = loadModel(root_ / "tta");
  const LightFieldExample ex = readExample(io::readFrameRecord(root_ / "ds" / "frames" / "000000"), false);
  const int w = ex.width, h = ex.height, k = m.info.net.objectClasses;
  ASSERT_EQ(w, h);
  // Off is one plain pass; dihedral is 8 passes over a group, so mirroring the input mirrors the
  // output: labels move with the pixels, a voted centre's x becomes w - 1 - x (a wrong sign of the
  // mapped-back offsets breaks this), a transpose swaps x and y.
  struct Case {
    bool flipX, transpose;
  };
  for (const Case cs : {Case{true, false}, Case{false, true}}) {
    const LightFieldExample mx = mirrored(ex, cs.flipX, cs.transpose);
    auto source = [&](int x, int y) { return cs.transpose ? size_t(x) * w + y : size_t(y) * w + (w - 1 - x); };
    auto maxCentreError = [&](const Segmentation& a, const Segmentation& b) {
      double e = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const size_t i = size_t(y) * w + x, j = source(x, y);
          const double tx = cs.transpose ? a.centres[2 * j + 1] : w - 1 - a.centres[2 * j], ty = cs.transpose ? a.centres[2 * j] : a.centres[2 * j + 1];
          e = std::max({e, std::abs(b.centres[2 * i] - tx), std::abs(b.centres[2 * i + 1] - ty)});
        }
      return e;
    };
    const Segmentation a = segment(m, ex, torch::kCPU, TestTimeAugmentation::Dihedral), b = segment(m, mx, torch::kCPU, TestTimeAugmentation::Dihedral);
    int64_t sameLabel = 0;
    double classError = 0, confidenceError = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * w + x, j = source(x, y);
        sameLabel += a.labels[j] == b.labels[i];
        confidenceError = std::max(confidenceError, double(std::abs(a.confidence[j] - b.confidence[i])));
        for (int c = 0; c < k; ++c)
          classError = std::max(classError, double(std::abs(a.classProbability[j * k + c] - b.classProbability[i * k + c])));
      }
    EXPECT_GE(double(sameLabel), 0.999 * w * h) << "flipX " << cs.flipX;
    EXPECT_LT(maxCentreError(a, b), 1e-3) << "flipX " << cs.flipX;
    EXPECT_LT(confidenceError, 1e-5);
    EXPECT_LT(classError, 1e-5);
    // The check has teeth: one pass of this one-epoch network is not itself equivariant.
    EXPECT_GT(maxCentreError(segment(m, ex), segment(m, mx)), 1e-2) << "flipX " << cs.flipX;
  }
  // --tta-votes identity: the labels and class probabilities of the 8-pass mean, the centre votes
  // and confidence of the one unaugmented pass, bit for bit.
  const Segmentation one = segment(m, ex), mean = segment(m, ex, torch::kCPU, TestTimeAugmentation::Dihedral),
                     labelsOnly = segment(m, ex, torch::kCPU, TestTimeAugmentation::Dihedral, TtaVotes::Identity);
  EXPECT_EQ(labelsOnly.labels, mean.labels);
  EXPECT_EQ(labelsOnly.classProbability, mean.classProbability);
  EXPECT_EQ(labelsOnly.centres, one.centres);
  EXPECT_EQ(labelsOnly.confidence, one.confidence);
  EXPECT_NE(labelsOnly.centres, mean.centres);
  EXPECT_NE(labelsOnly.labels, one.labels);
  EXPECT_EQ(parseTtaVotes("identity", "--tta-votes"), TtaVotes::Identity);
  EXPECT_THROW(parseTtaVotes("median", "--tta-votes"), Error);
  // Flips work on any grid; dihedral needs a square one.
  EXPECT_EQ(testTimeAugmentations(ex, TestTimeAugmentation::Flips).size(), 4u);
  LightFieldExample wide = ex;
  wide.width = ex.width / 2;
  EXPECT_THROW(testTimeAugmentations(wide, TestTimeAugmentation::Dihedral), Error);
  EXPECT_EQ(parseTestTimeAugmentation("flips", "--tta"), TestTimeAugmentation::Flips);
  EXPECT_THROW(parseTestTimeAugmentation("rotate", "--tta"), Error);
}

TEST_F(NetworkOnFrames, EpochRecordsAndFilesOfTheModelFolder) {
  TrainOptions o = options("f");
  const auto h = trainModel(o);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_TRUE(std::isfinite(h[1].loss));
  EXPECT_TRUE(std::isfinite(h[1].valMiou));
  for (const char* f : {"model.pt", "model.json", "train.csv", "train.png", "train.json", "checkpoint/state.json"})
    EXPECT_TRUE(fs::is_regular_file(root_ / "f" / f)) << f;
  const std::string csv = bytesOf(root_ / "f" / "train.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
}

}  // namespace
}  // namespace prolit::lit
