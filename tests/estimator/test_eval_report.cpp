// The readable side of `prolit eval`: the accuracy-threshold plot is checked against where its
// step must fall for a known error (pixel geometry of the panel), the worst-case order against a
// hand-made list, and report.html against the report it renders (numbers shown, input escaped).
#include <prolit/estimator/eval_report.h>
#include <prolit/io/image_io.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>

#include <filesystem>

namespace prolit::lit {
namespace {

namespace fs = std::filesystem;

InstanceResult result(int64_t frame, int id, const std::string& cls, double adds) {
  InstanceResult r;
  r.frame = frame;
  r.instanceId = id;
  r.className = cls;
  r.addS = adds;
  return r;
}

TEST(EvalReport, AccuracyPlotStepsUpAtTheInstancesError) {
  const testing::TempDir scratch("accuracy_plot");
  const fs::path png = scratch / "accuracy_threshold.png";
  writeAccuracyThresholdPlot(png, {result(0, 1, "wine_cup", 0.05)}, {"wine_cup"});
  const io::Image<uint8_t> img = io::readImage<uint8_t>(png, 3);
  ASSERT_EQ(img.width, 560);
  ASSERT_EQ(img.height, 400);
  // One panel: left margin 64 px, right 24, top 20, bottom 40, so x = 64 + 472 * t / 0.1 and
  // y = 360 - 340 * accuracy. The pooled curve (black, drawn last) is 0 below 5 cm and 1 above.
  auto isBlack = [&](int x, int y) { return img.at(x, y, 0) == 0 && img.at(x, y, 1) == 0 && img.at(x, y, 2) == 0; };
  EXPECT_TRUE(isBlack(300, 190)) << "the step at 0.05 m";
  EXPECT_TRUE(isBlack(424, 20)) << "accuracy 1 beyond the error";
  EXPECT_TRUE(isBlack(200, 360)) << "accuracy 0 below it";
  EXPECT_FALSE(isBlack(200, 20)) << "nothing at accuracy 1 below the error";
  EXPECT_FALSE(isBlack(424, 190));
}

TEST(EvalReport, WorstInstancesPutTheUndetectedFirstThenTheLargestError) {
  const auto worst = worstInstances({result(0, 1, "a", 0.01), result(1, 2, "a", kMissing), result(2, 1, "b", 0.30),
                                     result(0, 3, "b", kMissing), result(3, 1, "a", 0.02)},
                                    3);
  ASSERT_EQ(worst.size(), 3u);
  EXPECT_EQ(worst[0].frame, 0);  // undetected, earlier frame first
  EXPECT_EQ(worst[0].instanceId, 3);
  EXPECT_EQ(worst[1].frame, 1);
  EXPECT_DOUBLE_EQ(worst[2].addS, 0.30);
}

TEST(EvalReport, HtmlShowsTheReportsNumbersAndEscapesWhatItQuotes) {
  const nlohmann::json report = {
      {"method", "lit"},
      {"stage1", "oracle"},
      {"prolit_version", "test"},
      {"input", {{"dataset", "<script>alert(1)</script>"}}},
      {"pose",
       {{"per_class", {{"wine_cup", {{"instances", 4}, {"estimated", 3}, {"adds_auc", 0.8126}, {"adds_below_2cm", 0.75}, {"seconds_per_object", 1.5}}}}},
        {"all", {{"instances", 4}, {"estimated", 3}, {"adds_auc", 0.8126}, {"adds_below_2cm", 0.75}, {"seconds_per_object", 1.5}}}}},
      {"detection", {{"estimates", 5}, {"matched", 3}, {"recall", 0.75}, {"precision", 0.6}}}};
  const std::string html = reportHtml(report, "accuracy_threshold.png", {{result(7, 2, "wine_cup", kMissing), "worst/000007_instance2.png"}});
  EXPECT_EQ(html.find("<script>"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;"), std::string::npos);
  EXPECT_NE(html.find("<td>0.813</td>"), std::string::npos);  // the AUC, 3 decimals
  EXPECT_NE(html.find("recall 0.750, precision 0.600"), std::string::npos);
  EXPECT_NE(html.find("<img src=\"worst/000007_instance2.png\""), std::string::npos);
  EXPECT_NE(html.find("not detected"), std::string::npos);
  EXPECT_NE(html.find("<td>0.45</td>"), std::string::npos);  // the paper's pooled LIT AUC
}

}  // namespace
}  // namespace prolit::lit
