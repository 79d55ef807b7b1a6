// Overfit check (label slow): on 4 rendered frames LIT-XS learns the labels (mIoU > 0.9) in about
// two minutes on one core. It proves that inputs, targets, losses and labels line up: a transposed view
// grid, a wrong label map or a broken loss would leave it far below.
#include <prolit/estimator/net/model.h>
#include <prolit/estimator/net/seg_eval.h>
#include <prolit/estimator/net/train.h>
#include <prolit/generator/dataset.h>

#include <gtest/gtest.h>
#include <unistd.h>

namespace prolit::lit {
namespace {

namespace fs = std::filesystem;

TEST(Overfit, FourFramesReachMiouAboveNinety) {
  const fs::path root = fs::temp_directory_path() / ("prolit_overfit_test_" + std::to_string(::getpid()));
  fs::remove_all(root);
  GenerateOptions g;
  g.scenarioPath = std::string(PROLIT_SOURCE_DIR) + "/tests/generator/data/small.json";
  g.out = (root / "ds").string();
  g.frames = 4;
  g.seed = 21;
  generateDataset(g);
  TrainOptions t;
  t.datasets = {root / "ds"};
  t.out = root / "model";
  t.net.arch = "lit-xs";
  t.epochs = 150;
  t.classWeighting = "authors";  // the spec's rule; measured 0.958 mIoU with these settings
  t.batch = 1;
  t.crop = 0;
  t.valFraction = 0;
  t.augment = false;
  t.learningRate = 3e-3;
  t.threads = 1;
  t.quiet = true;
  trainModel(t);
  LoadedModel m = loadModel(t.out);
  SegmentationScores s;
  const io::DatasetRecord ds = io::readDatasetRecord(root / "ds");
  for (int64_t k : ds.frames) {
    const LightFieldExample ex = readExample(io::readFrameRecord(ds.frameDir(k)));
    s.add(segment(m, ex), ex);
  }
  EXPECT_GT(s.confusion().meanIou(), 0.9) << s.table();
  EXPECT_LT(s.report()["centre_error_px"]["median"].get<double>(), 4.0) << s.table();
  fs::remove_all(root);
}

}  // namespace
}  // namespace prolit::lit
