// Overfit checks (label slow): on 4 rendered frames LIT-XS learns the labels (mIoU > 0.9) in about
// two minutes on one core. It proves that inputs, targets, losses and labels line up: a transposed view
// grid, a wrong label map or a broken loss would leave it far below. The class head's check does the
// same for the per-pixel class targets, on 4 frames of 4 scenes (3 classes).
#include <prolit/estimator/net/model.h>
#include <prolit/estimator/net/seg_eval.h>
#include <prolit/estimator/net/train.h>
#include <prolit/generator/dataset.h>
#include <prolit/io/files.h>
#include <prolit/testing/temp_dir.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include <gtest/gtest.h>

namespace prolit::lit {
namespace {

namespace fs = std::filesystem;

TEST(Overfit, FourFramesReachMiouAboveNinety) {
  const testing::TempDir scratch("overfit_test");
  const fs::path& root = scratch.path();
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
}

// Every frame a new scene: the 4 frames of seed 21 hold a wine cup, a jar, a bottle and a wine cup.
// Batch 4 (the whole set per step): with batch 1 the BatchNorm statistics of one scene differ from
// the running mean over four, and eval-mode scores stay low (measured mIoU 0.42 after 150 epochs).
// Measured: class loss 0.0001 by epoch 51, pixel accuracy 1.0, mIoU 0.995 after 300 epochs.
TEST(Overfit, ClassHeadNamesTheObjectsOfFourScenes) {
  const testing::TempDir scratch("overfit_class_test");
  const fs::path& root = scratch.path();
  auto scenario = nlohmann::json::parse(io::readFile(std::string(PROLIT_SOURCE_DIR) + "/tests/generator/data/small.json"));
  scenario["sequence"]["frames"] = 1;
  std::ofstream(root / "scenario.json") << scenario.dump(2);
  GenerateOptions g;
  g.scenarioPath = (root / "scenario.json").string();
  g.out = (root / "ds").string();
  g.frames = 4;
  g.seed = 21;
  generateDataset(g);
  TrainOptions t;
  t.datasets = {root / "ds"};
  t.out = root / "model";
  t.net.arch = "lit-xs";
  t.epochs = 300;
  t.classWeighting = "authors";
  t.batch = 4;
  t.crop = 0;
  t.valFraction = 0;
  t.augment = false;
  t.learningRate = 3e-3;
  t.threads = 1;
  t.classHead = true;
  t.quiet = true;
  trainModel(t);
  LoadedModel m = loadModel(t.out);
  ASSERT_GE(m.info.objectClasses.size(), 2u) << "the test needs frames of more than one class";
  SegmentationScores s;
  const io::DatasetRecord ds = io::readDatasetRecord(root / "ds");
  for (int64_t k : ds.frames) {
    const LightFieldExample ex = readExample(io::readFrameRecord(ds.frameDir(k)));
    s.add(segment(m, ex), ex, m.info.objectClasses);
  }
  EXPECT_GT(s.objectClassAccuracy(), 0.9) << s.table();
  EXPECT_GT(s.confusion().meanIou(), 0.9) << s.table();
}

}  // namespace
}  // namespace prolit::lit
