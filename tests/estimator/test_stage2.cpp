// Stage 2 against independent truths: a rendered frame's instance mask (silhouettes), a textured
// plane at a known depth synthesised analytically (depth likelihood), the ground-truth pose of a
// rendered glass (particle filter), and the frame reader against the writer.
#include <prolit/core/error.h>
#include <prolit/estimator/depth_likelihood.h>
#include <prolit/estimator/metrics.h>
#include <prolit/estimator/pipeline.h>
#include <prolit/estimator/pmcl.h>
#include <prolit/estimator/pose_filter.h>
#include <prolit/estimator/silhouette.h>
#include <prolit/estimator/vsd.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/renderer/labels.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/scene_json.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace prolit::lit {
namespace {

namespace fs = std::filesystem;

// Renders `scene` (its own rig, 1 spp) into the frame folder `out`; returns `out`.
fs::path renderFrame(SceneDesc scene, const fs::path& out) {
  const CompiledScene compiled(scene);
  scene.rig.resolve("demo");
  const LightFieldRig rig(scene.rig, *scene.rigWorldFromCamera);
  RenderSettings settings;
  settings.spp = 1;
  const LightFieldImage image = renderLightField(compiled, rig, settings);
  writeFrame(out.string(), scene, rig, image, settings, FrameWriteOptions{});
  return out;
}

// The demo scene (a wine cup on a table, nothing in front of it) rendered once per test process.
const fs::path& demoFrame() {
  static const fs::path dir = [] {
    static const testing::TempDir d("estimator_demo");  // removed at exit
    SceneDesc scene = loadScene(PROLIT_SOURCE_DIR "/scenes/demo/wine_cup.json");
    return renderFrame(scene, d / "frame");
  }();
  return dir;
}

// What the filter fits for an oracle detection: its mask and boundary over the whole image.
Observation wholeImageObservation(const Detection& d, const io::FrameRecord& frame) {
  Observation obs;
  obs.mask = d.mask;
  obs.boundary = d.boundary;
  obs.roi = Box{0, 0, obs.mask.width - 1, obs.mask.height - 1};
  obs.K = frame.rig.intrinsics(frame.rig.centreView());
  return obs;
}

struct DemoFixture : ::testing::Test {
  static void TearDownTestSuite() {}
  io::FrameRecord frame = io::readFrameRecord(demoFrame());
  ModelSet models = ModelSet::builtin();
  EstimatorOptions options;
};

TEST_F(DemoFixture, ReaderRebuildsTheRigAndTheLabelledObject) {
  ASSERT_EQ(frame.objects.size(), 1u);  // the table, wall and ball are background (class 0)
  EXPECT_EQ(frame.objects[0].className, "wine_cup");
  EXPECT_EQ(frame.rig.viewCount(), 25);
  const Vec3d c = frame.objects[0].cameraFromObject().topLeftCorner<3, 3>() * frame.objects[0].centreObject +
                  frame.objects[0].cameraFromObjectT;
  const Vec2d uv = frame.rig.project(frame.rig.centreView(), c);
  EXPECT_NEAR((uv - *frame.objects[0].centrePerView[size_t(frame.rig.centreView())]).norm(), 0.0, 1e-6);
}

TEST_F(DemoFixture, SilhouetteAtTheTruePoseMatchesTheRenderedInstanceMask) {
  const auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  Mask sil(frame.rig.spec().width, frame.rig.spec().height);
  rasteriseSilhouette(models.get("wine_cup"), frame.objects[0].cameraFromObject(), frame.rig.intrinsics(frame.rig.centreView()), sil);
  EXPECT_GT(iou(sil, det[0].mask), 0.95);
}

TEST_F(DemoFixture, ParticleFilterConvergesFromThreeCentimetresAndTwentyDegreesOff) {
  const auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  const ObjectModel& model = models.get("wine_cup");
  const Mat4d gt = frame.objects[0].cameraFromObject();
  Mat4d start = gt;
  start.topLeftCorner<3, 3>() = gt.topLeftCorner<3, 3>() * Eigen::AngleAxisd(20.0 * std::numbers::pi / 180, Vec3d(1, 0, 1).normalized()).toRotationMatrix();
  start.topRightCorner<3, 1>() += Vec3d(0.03, 0.0, 0.0);
  const Observation obs = wholeImageObservation(det[0], frame);
  PoseFilterOptions po;
  po.particles = 150;
  po.iterations = 60;
  po.sigmaT0 = 0.02;
  po.sigmaR0 = 0.2;
  po.stopScore = 1.1;  // run all iterations
  const PoseEstimate e = estimatePose(model, obs, {}, po, &start);
  EXPECT_LT(addSError(model.points, gt, start), 0.05) << "the start is far off (sanity)";
  EXPECT_LT(addSError(model.points, gt, e.cameraFromObject), 0.005);
  {
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const PoseEstimate e1 = estimatePose(model, obs, {}, po, &start);
    EXPECT_EQ(e1.cameraFromObject, e.cameraFromObject) << "same seed, 1 thread vs all: same result";
    EXPECT_EQ(e1.score, e.score);
  }
}

TEST_F(DemoFixture, FilterRunInStepsIsTheSameRunAndARaceOfOneIsEstimatePose) {
  const auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  const ObjectModel& model = models.get("wine_cup");
  const Observation obs = wholeImageObservation(det[0], frame);
  PoseFilterOptions po;
  po.particles = 60;
  po.iterations = 30;
  po.stopScore = 1.1;  // run all iterations
  CentreCandidate c;
  c.pixel = det[0].centre;
  c.depth.depth = {0.3, 0.4, 0.5};
  c.depth.prob = {0.2, 0.6, 0.2};
  const PoseScorer score = [&](const Mat4d& pose) { return poseScore(model, obs, pose, po.eta); };
  const PoseEstimate whole = runPoseFilter(model, particlesFromCandidates({c}, obs.K, po), po, score);
  PoseFilterRun steps(particlesFromCandidates({c}, obs.K, po));
  for (int k : {1, 7, 7, 20, 1000}) steps.advance(model, po, score, k);
  EXPECT_TRUE(steps.finished());
  EXPECT_EQ(steps.best().cameraFromObject, whole.cameraFromObject);
  EXPECT_EQ(steps.best().score, whole.score);
  EXPECT_EQ(steps.best().iterations, whole.iterations);
  const auto [index, raced] = estimatePoseAmong({{&model, {c}}}, obs, po, 5);
  EXPECT_EQ(index, 0u);
  EXPECT_EQ(raced.cameraFromObject, estimatePose(model, obs, {c}, po).cameraFromObject);
  // A race as long as the runs is the better of the two separate filters.
  const ObjectModel& bottle = models.get("bottle");
  const PoseEstimate asBottle = estimatePose(bottle, obs, {c}, po), asCup = estimatePose(model, obs, {c}, po);
  const auto [winner, best] = estimatePoseAmong({{&bottle, {c}}, {&model, {c}}}, obs, po, po.iterations);
  EXPECT_EQ(winner, asCup.score > asBottle.score ? 1u : 0u);
  EXPECT_EQ(best.cameraFromObject, (winner == 1 ? asCup : asBottle).cameraFromObject);
  EXPECT_EQ(best.score, std::max(asCup.score, asBottle.score));
}

// The demo scene with its ball moved between the rig and the cup: a quarter of the cup is hidden.
const fs::path& occludedFrame() {
  static const fs::path dir = [] {
    static const testing::TempDir d("estimator_occluded");  // removed at exit
    SceneDesc scene = loadScene(PROLIT_SOURCE_DIR "/scenes/demo/wine_cup.json");
    bool moved = false;
    for (ObjectDesc& o : scene.objects)
      if (o.name == "bowl") {
        o.worldFromObject = Mat4f::Identity();
        o.worldFromObject.topRightCorner<3, 1>() = Vec3f(0.0f, 0.10f, 0.12f);
        moved = true;
      }
    EXPECT_TRUE(moved) << "the demo scene's ball";
    return renderFrame(scene, d / "frame");
  }();
  return dir;
}

TEST_F(DemoFixture, OracleOccludersAreWhatIsInFrontNotTheTableItStandsOn) {
  const auto clear = oracleDetections(frame, models, options);
  ASSERT_EQ(clear.size(), 1u);
  EXPECT_EQ(clear[0].occluders.count(), 0) << "the table under the cup and the wall behind it hide nothing";

  const io::FrameRecord occluded = io::readFrameRecord(occludedFrame());
  const auto det = oracleDetections(occluded, models, options);
  ASSERT_EQ(det.size(), 1u);
  const ObjectModel& model = models.get("wine_cup");
  const Mat4d gt = occluded.objects[0].cameraFromObject();
  const Mat3d K = occluded.rig.intrinsics(occluded.rig.centreView());
  Mask full(det[0].mask.width, det[0].mask.height);
  rasteriseSilhouette(model, gt, K, full);
  // The occluders are the ball: they cover what the true silhouette loses, and nothing of the cup.
  int64_t hidden = 0, hiddenOnBall = 0, overlap = 0;
  for (size_t p = 0; p < full.pixels.size(); ++p) {
    const bool lost = full.pixels[p] && !det[0].mask.pixels[p];
    hidden += lost;
    hiddenOnBall += lost && det[0].occluders.pixels[p];
    overlap += det[0].mask.pixels[p] && det[0].occluders.pixels[p];
  }
  ASSERT_GT(hidden, full.count() / 5) << "the ball hides a good part of the cup (test set-up)";
  EXPECT_GT(double(hiddenOnBall), 0.95 * double(hidden));
  EXPECT_EQ(overlap, 0);

  // At the true pose the occlusion-aware score sees a whole match, the plain one a poor one.
  Observation obs;
  obs.mask = det[0].mask;
  obs.boundary = det[0].boundary;
  obs.roi = Box{0, 0, obs.mask.width - 1, obs.mask.height - 1};
  obs.K = K;
  const double plain = poseScore(model, obs, gt, 1.0);
  obs.occluders = det[0].occluders;
  const double aware = poseScore(model, obs, gt, 1.0);
  EXPECT_GT(aware, 0.93);
  EXPECT_LT(plain, 0.85);

  // And the filter, from 3 cm and 20 degrees off, finds the partly hidden cup.
  Mat4d start = gt;
  start.topLeftCorner<3, 3>() = gt.topLeftCorner<3, 3>() * Eigen::AngleAxisd(20.0 * std::numbers::pi / 180, Vec3d(1, 0, 1).normalized()).toRotationMatrix();
  start.topRightCorner<3, 1>() += Vec3d(0.03, 0.0, 0.0);
  PoseFilterOptions po;
  po.particles = 150;
  po.iterations = 60;
  po.sigmaT0 = 0.02;
  po.sigmaR0 = 0.2;
  po.stopScore = 1.1;
  EXPECT_LT(addSError(model.points, gt, estimatePose(model, obs, {}, po, &start).cameraFromObject), 0.005);
}

TEST_F(DemoFixture, OracleStageTwoFindsTheGlassFromTheLightField) {
  options.filter.particles = 200;
  options.filter.iterations = 60;
  const auto det = oracleDetections(frame, models, options);
  const auto est = estimateFrame(frame, 0, det, models, options);
  const auto res = scoreFrame(0, frame, est, models);
  ASSERT_EQ(res.size(), 1u);
  EXPECT_LT(res[0].addS, 0.02);
  // the depth likelihood with the size prior lands near the object (cuboid centre depth)
  const double zTrue = (frame.objects[0].cameraFromObject() * frame.objects[0].centreObject.homogeneous()).z();
  EXPECT_NEAR(est[0].depthFromDlv, zTrue, 0.05);
}

TEST_F(DemoFixture, StageTwoKeepsTheClassWhoseModelFitsTheLightFieldBest) {
  // The demo glass is a wine cup. Named a bottle with the wine cup as the runner-up, or the other
  // way round, stage 2 fits both models and keeps the wine cup: its silhouette explains the mask.
  options.filter.particles = 200;
  options.filter.iterations = 60;
  const auto truth = oracleDetections(frame, models, options);
  ASSERT_EQ(truth.size(), 1u);
  ASSERT_EQ(truth[0].className, "wine_cup");
  for (const bool wrongFirst : {true, false}) {
    Detection d = truth[0];
    const ClassCandidate bottle{"bottle", models.get("bottle").classId}, cup{d.className, d.classId};
    d.className = wrongFirst ? bottle.className : cup.className;
    d.classId = wrongFirst ? bottle.classId : cup.classId;
    d.alternatives = {wrongFirst ? cup : bottle};
    const auto est = estimateFrame(frame, 0, {d}, models, options);
    ASSERT_EQ(est.size(), 1u);
    EXPECT_EQ(est[0].detection.className, "wine_cup") << "wrong class first: " << wrongFirst;
    EXPECT_EQ(est[0].detection.classId, cup.classId);
    EXPECT_TRUE(est[0].detection.alternatives.empty());
    EXPECT_LT(scoreFrame(0, frame, est, models)[0].addS, 0.02);
  }
  // All five classes, the wine cup last: the successive-halving race (5, then 3, then 2) still keeps it.
  Detection d = truth[0];
  d.className = "bottle";
  d.classId = models.get("bottle").classId;
  d.alternatives.clear();
  for (const char* name : {"tall_cup", "glass_jar", "champagne_flute", "wine_cup"}) d.alternatives.push_back({name, models.get(name).classId});
  const auto est = estimateFrame(frame, 0, {d}, models, options);
  ASSERT_EQ(est.size(), 1u);
  EXPECT_EQ(est[0].detection.className, "wine_cup");
  EXPECT_EQ(est[0].proposedClass, "bottle");
  EXPECT_LT(scoreFrame(0, frame, est, models)[0].addS, 0.02);
}

// The class race's successive halving, by hand: ceil(log2 n) rounds ending at race >> (m-1-j)
// (at least 1), each keeping ceil(half); two models are one round to the race's end.
TEST(PoseFilter, RaceScheduleHalvesTheFieldAndDoublesTheIterations) {
  auto rounds = [](size_t n, int race) {
    std::vector<std::pair<int, size_t>> r;
    for (const RaceRound& x : raceSchedule(n, race)) r.emplace_back(x.untilIteration, x.keep);
    return r;
  };
  using R = std::vector<std::pair<int, size_t>>;
  EXPECT_EQ(rounds(2, 20), (R{{20, 1}}));
  EXPECT_EQ(rounds(3, 20), (R{{10, 2}, {20, 1}}));
  EXPECT_EQ(rounds(4, 20), (R{{10, 2}, {20, 1}}));
  EXPECT_EQ(rounds(5, 20), (R{{5, 3}, {10, 2}, {20, 1}}));
  EXPECT_EQ(rounds(5, 15), (R{{3, 3}, {7, 2}, {15, 1}}));
  EXPECT_EQ(rounds(8, 40), (R{{10, 4}, {20, 2}, {40, 1}}));
  EXPECT_EQ(rounds(9, 40), (R{{5, 5}, {10, 3}, {20, 2}, {40, 1}}));
  EXPECT_EQ(rounds(5, 2), (R{{1, 3}, {1, 2}, {2, 1}}));  // a short race repeats a count
  EXPECT_THROW(raceSchedule(1, 20), Error);
  EXPECT_THROW(raceSchedule(3, 0), Error);
}

TEST(ObjectModel, ProjectedDiagonalRangeOfACylinderIsAlongItsAxisToSideOnAtFortyFiveDegrees) {
  // A cylinder of radius r and height H > 2r: along its axis the box is 2r x 2r (diagonal 2 sqrt 2 r);
  // side on, a 2r x H rectangle rolled 45 degrees has the box (2r + H) / sqrt 2 squared, diagonal
  // 2r + H, the largest any view gives.
  const double r = 0.03, H = 0.2;
  std::vector<Vec3f> points;
  for (int k = 0; k < 256; ++k) {
    const double a = 2 * std::numbers::pi * k / 256;
    for (double y : {0.0, H}) points.push_back(Vec3f(float(r * std::cos(a)), float(y), float(r * std::sin(a))));
  }
  const auto [lo, hi] = projectedDiagonalRange(points);
  EXPECT_NEAR(lo, 2 * std::sqrt(2.0) * r, 0.002 * lo);
  EXPECT_NEAR(hi, 2 * r + H, 0.002 * hi);
  EXPECT_LE(lo, hi);
}

TEST_F(DemoFixture, RenderedBoxLiesInTheDepthRangeTheModelAllows) {
  // The size prior's premise on a rendered frame: f * min / Z <= box diagonal <= f * max / Z.
  const auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  const ObjectModel& m = models.get("wine_cup");
  const double z = (frame.objects[0].cameraFromObject() * frame.objects[0].centreObject.homogeneous()).z();
  const double f = frame.rig.intrinsics(frame.rig.centreView())(0, 0);
  const double diag = std::hypot(det[0].box.x1 - det[0].box.x0 + 1.0, det[0].box.y1 - det[0].box.y0 + 1.0);
  EXPECT_GE(diag, 0.97 * f * m.minProjectedDiagonal / z);
  EXPECT_LE(diag, 1.03 * f * m.maxProjectedDiagonal / z);
  EXPECT_LT(m.minProjectedDiagonal, m.maxProjectedDiagonal);
}

TEST_F(DemoFixture, FlipMovesLeaveAnUpsideDownStartThatGaussianStepsCannot) {
  // All particles start at the true centre turned upside down (half a turn about the model's x).
  const auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  const ObjectModel& model = models.get("wine_cup");
  const Mat4d gt = frame.objects[0].cameraFromObject();
  // Half a turn about the x axis through the cuboid centre: the centre stays, the cup is inverted.
  Mat4d flip = Mat4d::Identity();
  flip.topLeftCorner<3, 3>() = Eigen::AngleAxisd(std::numbers::pi, Vec3d::UnitX()).toRotationMatrix();
  Mat4d aboutCentre = Mat4d::Identity(), back = Mat4d::Identity();
  aboutCentre.topRightCorner<3, 1>() = model.centre();
  back.topRightCorner<3, 1>() = -model.centre();
  const Mat4d start = gt * aboutCentre * flip * back;
  const Observation obs = wholeImageObservation(det[0], frame);
  PoseFilterOptions po;
  po.particles = 150;
  po.iterations = 40;
  po.sigmaT0 = 0.005;
  po.sigmaR0 = 0.05;
  po.stopScore = 1.1;
  po.stallIterations = 0;
  po.flipProbability = 0.0;
  const PoseEstimate stuck = estimatePose(model, obs, {}, po, &start);
  po.flipProbability = 0.05;
  const PoseEstimate flipped = estimatePose(model, obs, {}, po, &start);
  EXPECT_GT(addSError(model.points, gt, stuck.cameraFromObject), 0.02) << "small Gaussian steps stay upside down";
  EXPECT_LT(addSError(model.points, gt, flipped.cameraFromObject), 0.01);
  EXPECT_GT(flipped.score, stuck.score);
}

LightFieldRig planeTestRig() {
  RigSpec s;
  s.rows = s.cols = 5;
  s.baseline = 0.001;
  s.width = s.height = 96;
  s.hfovDeg = 40;
  s.resolve("test");
  return LightFieldRig(s, Mat4d::Identity());
}

// A fronto-parallel plane at depth z with an aperiodic texture; each view's pixel sees the plane
// point on its own ray (pinhole at the view's offset, rig.h): an independent rendering.
LightFieldImages texturedPlane(const LightFieldRig& rig, double z) {
  const RigSpec& s = rig.spec();
  std::vector<std::vector<float>> views;
  for (int v = 0; v < rig.viewCount(); ++v) {
    const Mat3d K = rig.intrinsics(v);
    const Vec3d o = rig.viewOffset(v);
    std::vector<float> img(size_t(s.width) * s.height * 3);
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        const double X = o.x() + (x - K(0, 2)) * z / K(0, 0), Y = o.y() + (y - K(1, 2)) * z / K(1, 1);
        const double px = X / z * K(0, 0), py = Y / z * K(1, 1);  // plane texture in px at this depth
        // smallest period 2 pi * 1.6 = 10 px: a band-limited texture, as a renderer's pixel filter leaves it
        const double t = 0.5 + 0.2 * std::sin(px / 2.1) * std::cos(py / 2.9) + 0.15 * std::sin(px / 3.7 + py / 2.3) + 0.1 * std::cos(px / 1.6 - py / 5.1);
        for (int c = 0; c < 3; ++c) img[(size_t(y) * s.width + x) * 3 + c] = float(std::clamp(t * (0.8 + 0.1 * c), 0.0, 1.0));
      }
    views.push_back(std::move(img));
  }
  return makeLightField(rig, std::move(views));
}

TEST(DepthLikelihood, PeaksAtTheDepthOfATexturedPlaneWithinOneHypothesis) {
  const LightFieldRig rig = planeTestRig();
  for (const double z : {0.3, 0.5, 0.9}) {
    const LightFieldImages lf = texturedPlane(rig, z);
    const DepthDistribution d = depthLikelihood(lf, 48, 48);
    const double step = (rig.disparityFromDepth(0.2) - rig.disparityFromDepth(1.5)) / 127;
    EXPECT_LE(std::abs(rig.disparityFromDepth(d.mode()) - rig.disparityFromDepth(z)), step) << "depth " << z << " found " << d.mode();
  }
}

TEST(DepthLikelihood, DenseVolumeMatchesThePointwiseLikelihoodAndPeaksAtThePlane) {
  const LightFieldRig rig = planeTestRig();
  const double z = 0.45;
  const LightFieldImages lf = texturedPlane(rig, z);
  std::vector<double> planes;
  for (int k = 0; k <= 40; ++k) planes.push_back(0.35 + 0.005 * k);  // 0.35 .. 0.55 m, 5 mm steps
  const DepthLikelihoodVolume vol = depthLikelihoodVolume(lf, PixelBounds{20, 30, 70, 60}, planes);
  int atPlane = 0, pixels = 0;
  for (int y = 30; y <= 60; ++y)
    for (int x = 20; x <= 70; ++x) {
      ++pixels;
      atPlane += vol.at(x, y, z) >= 0.999f || vol.at(x, y, z - 0.005) >= 0.999f || vol.at(x, y, z + 0.005) >= 0.999f;
    }
  EXPECT_GT(atPlane, 0.95 * pixels) << "the peak within one plane of the true depth";
  // The same cost, window and softmin as the pointwise likelihood at the same depths.
  DlvOptions o;
  o.minDepth = planes.front();
  o.maxDepth = planes.back();
  o.hypotheses = 41;
  const DepthDistribution d = depthLikelihood(lf, 40, 41, o);
  size_t best = 0;
  for (size_t k = 0; k < planes.size(); ++k)
    if (vol.at(40, 41, planes[k]) > vol.at(40, 41, planes[best])) best = k;
  EXPECT_NEAR(planes[best], d.mode(), 0.0075) << "the pointwise likelihood's mode (its planes are uniform in disparity)";
  EXPECT_EQ(vol.at(19, 41, z), 0.0f) << "outside the region";
  EXPECT_EQ(vol.at(40, 41, 0.60), 0.0f) << "beyond the planes";
}

// A flat square plate (two triangles each way, closed as a thin slab) on the textured plane: the
// PMCL score is highest at the plane's depth and falls off the plane.
TEST(Pmcl, ScoreOfAPlateOnATexturedPlanePeaksAtItsDepth) {
  const LightFieldRig rig = planeTestRig();
  const double z = 0.45;
  const LightFieldImages lf = texturedPlane(rig, z);
  std::vector<double> planes;
  for (int k = 0; k <= 60; ++k) planes.push_back(0.30 + 0.005 * k);
  DlvOptions o;
  o.adaptiveSigma = PmclOptions{}.adaptiveSigma;  // the volume PMCL scores against
  const DepthLikelihoodVolume vol = depthLikelihoodVolume(lf, PixelBounds{0, 0, 95, 95}, planes, o);
  ObjectModel plate;
  const float a = 0.03f, t = 0.01f;  // 6 cm square, 2 cm thick, centred on the origin, normal +-z
  plate.rasterVertices = {{-a, -a, -t}, {a, -a, -t}, {a, a, -t}, {-a, a, -t}, {-a, -a, t}, {a, -a, t}, {a, a, t}, {-a, a, t}};
  plate.rasterIndices = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
  plate.closedRasterMesh = true;
  plate.rasterEdges = compileMeshEdges(plate.rasterVertices, plate.rasterIndices);
  plate.surfaceVertices = plate.rasterVertices;
  plate.surfaceIndices = plate.rasterIndices;
  plate.closedSurfaceMesh = true;
  plate.bboxMin = Vec3d(-a, -a, -t);
  plate.bboxMax = Vec3d(a, a, t);
  const SurfacePoints surface = surfacePoints(plate);
  const Mat3d K = rig.intrinsics(rig.centreView());
  auto at = [&](double depth) {
    Mat4d pose = Mat4d::Identity();
    pose(2, 3) = depth;
    return pmclScore(surface, vol, K, pose);
  };
  // With a 1 mm baseline 3 cm of depth move the outer views' samples by a few hundredths of a
  // pixel; the contrast-normalised volume still makes the score fall off on both sides.
  const double onPlane = at(z + t);  // its camera-facing face on the plane
  EXPECT_GT(onPlane, 0.95);
  for (const double side : {-1.0, 1.0}) {
    double previous = onPlane;
    for (const double off : {0.005, 0.01, 0.02, 0.03, 0.05}) {
      const double s = at(z + t + side * off);
      EXPECT_LT(s, previous) << side * off << " m off the plane";
      previous = s;
    }
    EXPECT_LT(at(z + t + side * 0.03), 0.5 * onPlane) << "3 cm off";
  }
  // Only the faces towards the camera count (the back face, 2 cm deeper, and the edges do not):
  // turned over, the plate shows its other face at the same depth and scores the same; with its
  // normals turned inwards, the back face would be the one scored, and it is off the plane.
  Mat4d flipped = Mat4d::Identity();
  flipped.topLeftCorner<3, 3>() = Eigen::AngleAxisd(std::numbers::pi, Vec3d::UnitX()).toRotationMatrix();
  flipped(2, 3) = z + t;
  EXPECT_NEAR(pmclScore(surface, vol, K, flipped), onPlane, 0.05);
  SurfacePoints inward = surface;
  for (Vec3d& n : inward.normal) n = -n;
  Mat4d pose = Mat4d::Identity();
  pose(2, 3) = z + t;
  EXPECT_LT(pmclScore(inward, vol, K, pose), 0.8 * onPlane);
}

// The band against its definition, evaluated pixel by pixel: on random blobs touching the image
// border, dilate3x3 minus erode3x3 (outside the image off) inside the box grown by one, zero elsewhere.
TEST(Silhouette, BoundaryBandIsDilationMinusErosionInsideTheBox) {
  uint64_t state = 99;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return uint32_t(state >> 33);
  };
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 17 + int(next() % 23), h = 13 + int(next() % 19);
    Mask m(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) m.at(x, y) = (next() % 100) < 60;
    const Box box{int(next() % w) - 2, int(next() % h) - 2, int(next() % w) + 3, int(next() % h) + 3};
    Mask band(3, 3);
    band.at(1, 1) = 1;  // a stale buffer of another size
    boundaryBandInto(m, box, band);
    if (trial % 2) {  // and one of the same size full of stale pixels, as poseScore reuses it
      std::fill(band.pixels.begin(), band.pixels.end(), 1);
      boundaryBandInto(m, box, band);
    }
    ASSERT_EQ(band.width, w);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        bool any = false, all = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int u = x + dx, v = y + dy;
            const bool on = u >= 0 && v >= 0 && u < w && v < h && m.at(u, v);
            any |= on;
            all &= on;
          }
        const bool inside = !box.empty() && x >= box.x0 - 1 && x <= box.x1 + 1 && y >= box.y0 - 1 && y <= box.y1 + 1;
        ASSERT_EQ(band.at(x, y), uint8_t(inside && any && !all)) << "trial " << trial << " pixel " << x << ", " << y;
      }
  }
}

TEST(Silhouette, InnerBandIsTheBoundaryLabelsOwnRule) {
  // The renderer's segmentation rule (labels.h) on the same blobs is the truth: a silhouette's
  // inner band must be exactly the pixels it labels boundary, for any width, at the image border too.
  const int w = 53, h = 41;
  uint64_t state = 99;
  auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) * 0x1p-53;
  };
  for (int trial = 0; trial < 40; ++trial) {
    Mask m(w, h);
    for (int k = 0; k < 3; ++k) {  // a union of ellipses, some cut by the border
      const double cx = uniform() * w, cy = uniform() * h, rx = 2 + uniform() * 15, ry = 2 + uniform() * 12;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if ((x - cx) * (x - cx) / (rx * rx) + (y - cy) * (y - cy) / (ry * ry) <= 1.0) m.at(x, y) = 1;
    }
    std::vector<uint16_t> ids(m.pixels.begin(), m.pixels.end());
    const std::vector<uint8_t> dielectric(m.pixels.begin(), m.pixels.end());  // per pixel: the blob is glass
    for (int width : {1, 2, 3, 5}) {
      const std::vector<uint8_t> seg = segmentationFromIds(ids, dielectric, w, h, width);
      const Mask band = innerBoundaryBand(m, Box{0, 0, w - 1, h - 1}, width);
      for (size_t i = 0; i < seg.size(); ++i) ASSERT_EQ(band.pixels[i], uint8_t(seg[i] == 2)) << "trial " << trial << " width " << width << " pixel " << i;
    }
    // Restricted to a box: the same pixels inside it, none outside.
    const Box box{10, 8, 40, 30};
    const Mask inBox = innerBoundaryBand(m, box, 2), all = innerBoundaryBand(m, Box{0, 0, w - 1, h - 1}, 2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        ASSERT_EQ(inBox.at(x, y), (x >= box.x0 && x <= box.x1 && y >= box.y0 && y <= box.y1) ? all.at(x, y) : 0);
  }
}

TEST(FrameReader, RejectsTamperedFrames) {
  const fs::path src = demoFrame();
  const fs::path d = src.parent_path() / "tampered";
  fs::remove_all(d);
  fs::copy(src, d, fs::copy_options::recursive);
  nlohmann::json j = nlohmann::json::parse(std::ifstream(d / "frame.json"));
  j["rig"]["centre_view"] = 400000000;
  std::ofstream(d / "frame.json") << j.dump();
  try {
    io::readFrameRecord(d);
    FAIL() << "accepted centre_view 400000000";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("centre_view"), std::string::npos) << e.what();
  }
  fs::remove(d / "frame.json");
  fs::create_symlink("/dev/zero", d / "frame.json");
  EXPECT_THROW(io::readFrameRecord(d), Error);
  fs::remove_all(d);
}

}  // namespace
}  // namespace prolit::lit

namespace prolit::lit {
namespace {

// A capture made of the demo frame's views (Lytro names) and a camera file with its rig reads as
// the same rig and the same pixels; hostile camera files and folders are refused naming the problem.
TEST_F(DemoFixture, CaptureFolderReadsAsTheFramesRigAndViews) {
  const fs::path cap = demoFrame().parent_path() / "capture";
  fs::remove_all(cap);
  fs::create_directories(cap);
  const RigSpec& spec = frame.rig.spec();
  for (int v = 0; v < frame.rig.viewCount(); ++v)
    fs::copy_file(frame.viewImage(v), cap / ("Sub" + std::to_string(frame.rig.rowOf(v) + 1) + "_" + std::to_string(frame.rig.colOf(v) + 1) + ".png"));
  const Mat3d Kc = frame.rig.intrinsics(frame.rig.centreView());
  ASSERT_EQ(spec.focusDistance, 0.0);
  const fs::path camera = cap.parent_path() / "camera.json";
  auto writeCamera = [&](const nlohmann::json& j) { std::ofstream(camera) << j.dump(); };
  const nlohmann::json good = {{"prolit_camera", 1}, {"rows", spec.rows}, {"cols", spec.cols}, {"baseline_m", spec.baseline},
                               {"fx", spec.fx},      {"fy", spec.fy},     {"cx", Kc(0, 2)},     {"cy", Kc(1, 2)}};
  writeCamera(good);
  const io::FrameRecord capture = io::readCaptureFolder(cap, camera);
  ASSERT_EQ(capture.rig.viewCount(), frame.rig.viewCount());
  for (int v = 0; v < frame.rig.viewCount(); ++v) {
    EXPECT_LT((capture.rig.intrinsics(v) - frame.rig.intrinsics(v)).cwiseAbs().maxCoeff(), 1e-9) << "view " << v;
    EXPECT_LT((capture.rig.viewOffset(v) - frame.rig.viewOffset(v)).norm(), 1e-12) << "view " << v;
  }
  const LightFieldImages a = loadLightField(frame), b = loadLightField(capture);
  EXPECT_EQ(a.rgb, b.rgb) << "view k of the capture is Sub{row+1}_{col+1}";
  EXPECT_TRUE(capture.objects.empty());
  EXPECT_FALSE(capture.hasLabels(capture.rig.centreView()));

  auto errorOf = [&](const nlohmann::json& j) {
    writeCamera(j);
    try {
      io::readCaptureFolder(cap, camera);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json j = good;
  j["fx"] = -300.0;
  EXPECT_NE(errorOf(j).find("camera.json at /fx"), std::string::npos);
  j = good;
  j["baseline_m"] = 1e308;
  EXPECT_NE(errorOf(j).find("baseline"), std::string::npos);
  j = good;
  j["focal"] = 300;
  EXPECT_NE(errorOf(j).find("unknown key 'focal'"), std::string::npos);
  j = good;
  j["cols"] = 4;
  EXPECT_NE(errorOf(j).find("5 x 5 grid"), std::string::npos);
  j = good;
  j.erase("fy");
  EXPECT_NE(errorOf(j).find("both fx and fy"), std::string::npos);
  j = good;
  j["description"] = nlohmann::json::array({nlohmann::json::array({1})});
  EXPECT_NE(errorOf(j).find("camera.json at /description"), std::string::npos);
  // An off-centre principal point is the rig's (every view's K, before any focus shift).
  j = good;
  j["cx"] = 50.25;
  j["cy"] = 60.75;
  writeCamera(j);
  const io::FrameRecord shifted = io::readCaptureFolder(cap, camera);
  EXPECT_EQ(shifted.rig.intrinsics(0)(0, 2), 50.25);
  EXPECT_EQ(shifted.rig.intrinsics(24)(1, 2), 60.75);
  // Folders: a second naming scheme, a 0 in a 1-based name, a missing view.
  fs::rename(cap / "Sub1_1.png", cap / "view_r0_c0.png");
  EXPECT_NE(errorOf(good).find("mixes"), std::string::npos);
  fs::rename(cap / "view_r0_c0.png", cap / "Sub1_1.png");
  fs::copy_file(cap / "Sub1_1.png", cap / "Sub0_1.png");
  EXPECT_NE(errorOf(good).find("1-based"), std::string::npos);
  fs::remove(cap / "Sub0_1.png");
  fs::remove(cap / "Sub3_3.png");
  EXPECT_NE(errorOf(good).find("do not fill a 5x5 grid"), std::string::npos);
  fs::remove_all(cap);
}

// A capture with ground truth (docs/estimator.md "Captures with ground truth") made from the demo
// frame, its truth.json the frame's object and pose, its instance mask the frame's instance label
// renumbered 1..n and its depth the frame's: scoring an estimate on it gives what scoring it on the
// frame gives, with the mask (matched by IoU) and without (matched by ADD-S, silhouette visibility);
// hostile truth files are refused naming the file and the key.
TEST_F(DemoFixture, CaptureTruthScoresAsTheFrameItWasMadeFrom) {
  const fs::path cap = demoFrame().parent_path() / "capture_truth";
  fs::remove_all(cap);
  fs::create_directories(cap);
  const RigSpec& spec = frame.rig.spec();
  for (int v = 0; v < frame.rig.viewCount(); ++v) fs::copy_file(frame.viewImage(v), cap / (frame.rig.viewName(v) + ".png"));
  const int c = frame.rig.centreView();
  const Mat3d Kc = frame.rig.intrinsics(c);
  std::ofstream(cap / "camera.json") << nlohmann::json{{"prolit_camera", 1}, {"baseline_m", spec.baseline}, {"fx", spec.fx}, {"fy", spec.fy},
                                                       {"cx", Kc(0, 2)}, {"cy", Kc(1, 2)}}.dump();
  const io::Image<uint16_t> instance = io::readImage<uint16_t>(frame.labelImage(c, "instance"), 1);
  std::vector<uint16_t> mask(instance.pixels.size(), 0);
  for (size_t i = 0; i < mask.size(); ++i) mask[i] = instance.pixels[i] == frame.objects[0].instanceId ? 1 : 0;
  io::writeImage(cap / "mask.png", spec.width, spec.height, 1, mask.data());
  fs::copy_file(frame.labelImage(c, "depth"), cap / "depth.exr");
  const Mat4d truth = frame.objects[0].cameraFromObject();
  nlohmann::json pose = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) pose.push_back({truth(r, 0), truth(r, 1), truth(r, 2), truth(r, 3)});
  const nlohmann::json good = {{"prolit_capture_truth", 1},
                               {"objects", {{{"class", frame.objects[0].className}, {"class_id", frame.objects[0].classId}, {"camera_from_object", pose}}}},
                               {"instance_mask", "mask.png"},
                               {"depth", "depth.exr"}};
  auto readWith = [&](const nlohmann::json& j) {
    std::ofstream(cap / "truth.json") << j.dump();
    io::FrameRecord rec = io::readCaptureFolder(cap, cap / "camera.json");
    io::readCaptureTruth(rec, cap / "truth.json");
    return rec;
  };
  const io::FrameRecord capture = readWith(good);
  ASSERT_EQ(capture.objects.size(), 1u);
  EXPECT_EQ(capture.objects[0].visiblePixelsIn(c), frame.objects[0].visiblePixelsIn(c));
  EXPECT_LT((capture.objects[0].cameraFromObject() - truth).cwiseAbs().maxCoeff(), 1e-12);
  // An estimate a little off, as a network's detection (no instance id).
  auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  ObjectEstimate e;
  e.detection = det[0];
  e.detection.instanceId = 0;
  e.pose.cameraFromObject = truth;
  e.pose.cameraFromObject(0, 3) += 0.004;
  const InstanceResult onFrame = scoreFrame(0, frame, {e}, models)[0];
  ASSERT_TRUE(onFrame.addS > 0.0005 && onFrame.addS < 0.004) << onFrame.addS;  // ADD-S: closest points, under the 4 mm shift
  const InstanceResult withMask = scoreFrame(0, capture, {e}, models)[0];
  EXPECT_EQ(withMask.addS, onFrame.addS);
  EXPECT_EQ(withMask.vsd, onFrame.vsd);
  EXPECT_EQ(withMask.mssd, onFrame.mssd);
  nlohmann::json bare = good;
  bare.erase("instance_mask");
  bare.erase("depth");
  const InstanceResult byPose = scoreFrame(0, readWith(bare), {e}, models)[0];
  EXPECT_EQ(byPose.addS, onFrame.addS);
  EXPECT_EQ(byPose.vsd.size(), onFrame.vsd.size());

  auto errorOf = [&](const nlohmann::json& j) {
    try {
      readWith(j);
    } catch (const Error& err) {
      return std::string(err.what());
    }
    return std::string();
  };
  nlohmann::json j = good;
  j["objects"][0]["camera_from_object"][0][0] = 2.0;
  EXPECT_NE(errorOf(j).find("truth.json at /objects/0/camera_from_object"), std::string::npos) << "not a rotation";
  j = good;
  j["objects"][0]["camera_from_object"][2][3] = -0.5;
  EXPECT_NE(errorOf(j).find("in front of the centre view"), std::string::npos);
  j = good;
  j["objects"][0]["class_id"] = 4294967297.0;
  EXPECT_NE(errorOf(j).find("/objects/0/class_id"), std::string::npos);
  j = good;
  j["instance_mask"] = "../mask.png";
  EXPECT_NE(errorOf(j).find("not a plain file name"), std::string::npos);
  j = good;
  j["objects"][0]["camera_from_object"][1][1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(errorOf(j).find("/objects/0/camera_from_object"), std::string::npos) << "NaN (written as null)";
  j = good;
  j["pose"] = 1;
  EXPECT_NE(errorOf(j).find("unknown key 'pose'"), std::string::npos);
  std::vector<uint16_t> tooMany = mask;
  tooMany[0] = 2;
  io::writeImage(cap / "mask.png", spec.width, spec.height, 1, tooMany.data());
  EXPECT_NE(errorOf(good).find("has value 2"), std::string::npos);
  std::vector<uint8_t> eight(mask.begin(), mask.end());
  io::writeImage(cap / "mask.png", spec.width, spec.height, 1, eight.data());
  EXPECT_NE(errorOf(good).find("16-bit"), std::string::npos);
  fs::remove_all(cap);
}

// Stage 2 stays bounded: of many detections, the strongest (mask pixels x confidence) are kept, in
// their original order, whatever stage 1 finds.
TEST(StageTwoBound, KeepsTheStrongestDetectionsInTheirOrder) {
  std::vector<Detection> d(6);
  const int sizes[6] = {5, 40, 10, 30, 40, 1};
  const double confidence[6] = {1.0, 0.5, 1.0, 1.0, 1.0, 100.0};  // strengths 5, 20, 10, 30, 40, 100
  for (int i = 0; i < 6; ++i) {
    d[size_t(i)].mask = Mask(10, 10);
    for (int k = 0; k < sizes[i]; ++k) d[size_t(i)].mask.pixels[size_t(k)] = 1;
    d[size_t(i)].confidence = confidence[i];
    d[size_t(i)].classId = i;
  }
  keepStrongestDetections(d, 3);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].classId, 3);
  EXPECT_EQ(d[1].classId, 4);
  EXPECT_EQ(d[2].classId, 5);
  keepStrongestDetections(d, 8);
  EXPECT_EQ(d.size(), 3u);
  EXPECT_THROW(keepStrongestDetections(d, 0), Error);
}

// Estimates without an instance id (a network's detections) are matched to the truth by mask IoU
// and class: the one covering the object scores its pose, one of another class or one far away
// scores nothing (the instance counts as missed).
TEST_F(DemoFixture, DetectionsWithoutInstanceIdAreMatchedByMaskIouAndClass) {
  auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  ObjectEstimate e;
  e.detection = det[0];
  e.detection.instanceId = 0;
  e.pose.cameraFromObject = frame.objects[0].cameraFromObject();
  auto res = scoreFrame(0, frame, {e}, models);
  ASSERT_EQ(res.size(), 1u);
  EXPECT_LT(res[0].addS, 1e-9);
  ObjectEstimate wrongClass = e;
  wrongClass.detection.className = e.detection.className == "bottle" ? "glass_jar" : "bottle";
  EXPECT_FALSE(std::isfinite(scoreFrame(0, frame, {wrongClass}, models)[0].addS));
  ObjectEstimate elsewhere = e;
  elsewhere.detection.mask = Mask(e.detection.mask.width, e.detection.mask.height);
  elsewhere.detection.mask.at(0, 0) = 1;
  EXPECT_FALSE(std::isfinite(scoreFrame(0, frame, {elsewhere}, models)[0].addS));
}

// VSD's depth rendering against the renderer's own depth label (Embree's first hits) of the same
// labelled mesh at the true pose, on the glass's pixels; then VSD through scoreFrame: 0 at every tau
// for the true pose, and a pose 3 cm further away fails the small taus.
TEST_F(DemoFixture, ModelDepthAtTheTruePoseIsTheRenderedDepthAndItsVsdIsZero) {
  const io::FrameObject& o = frame.objects[0];
  const int c = frame.rig.centreView(), w = frame.rig.spec().width, h = frame.rig.spec().height;
  const ObjectModel& m = models.get(o.className);
  const std::vector<float> depth = renderModelDepth(m.points, m.pointTriangles, o.cameraFromObject(), frame.rig.intrinsics(c), w, h);
  const io::Image<float> label = io::readImage<float>(frame.labelImage(c, "depth"), 1);
  const io::Image<uint16_t> instance = io::readImage<uint16_t>(frame.labelImage(c, "instance"), 1);
  int pixels = 0, agree = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    if (instance.pixels[i] != o.instanceId) continue;
    ++pixels;
    agree += std::abs(depth[i] - label.pixels[i]) < 1e-4f;
  }
  EXPECT_GT(pixels, 500);
  EXPECT_GT(agree, 0.98 * pixels) << agree << " of " << pixels;
  const auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  ObjectEstimate e;
  e.detection = det[0];
  e.pose.cameraFromObject = o.cameraFromObject();
  const auto exact = scoreFrame(0, frame, {e}, models);
  ASSERT_EQ(exact.size(), 1u);
  ASSERT_EQ(exact[0].vsd.size(), 10u);
  for (double x : exact[0].vsd) EXPECT_EQ(x, 0.0);
  e.pose.cameraFromObject(2, 3) += 0.03;
  const auto far = scoreFrame(0, frame, {e}, models);
  EXPECT_GT(far[0].vsd[0], 0.9);
  EXPECT_LT(far[0].vsd[9], far[0].vsd[0]);
}

// The class decisions behind report.json's confusion matrix: the estimate whose mask overlaps the
// instance most decides, if its IoU reaches 0.5, whatever its class; a mask shrunk to under half the
// object (IoU < 0.5) counts as not segmented.
TEST_F(DemoFixture, ClassDecisionsTakeTheBestOverlappingMaskOfAnyClass) {
  auto det = oracleDetections(frame, models, options);
  ASSERT_EQ(det.size(), 1u);
  ObjectEstimate whole;
  whole.detection = det[0];
  whole.detection.instanceId = 0;
  whole.proposedClass = "bottle";
  whole.detection.className = "glass_jar";  // proposed a bottle, raced to a jar; the truth is a wine cup
  // A second estimate of the right class covering the object's first 40 % of pixels in raster order
  // (IoU 0.4).
  ObjectEstimate part = whole;
  part.proposedClass = part.detection.className = "wine_cup";
  const int64_t objectPixels = int64_t(det[0].mask.count());
  int64_t partPixels = 0;
  for (uint8_t& p : part.detection.mask.pixels)
    if (p) {
      if (10 * partPixels >= 4 * objectPixels) p = 0;
      else ++partPixels;
    }
  ASSERT_LT(2 * partPixels, objectPixels);
  auto decisions = classDecisions(frame, {part, whole});
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_EQ(decisions[0].truthClass, "wine_cup");
  EXPECT_EQ(decisions[0].proposedClass, "bottle");
  EXPECT_EQ(decisions[0].finalClass, "glass_jar");
  EXPECT_DOUBLE_EQ(decisions[0].maskIou, 1.0);  // the oracle mask is the instance's visible pixels
  nlohmann::json s = classDecisionSummary(decisions);
  EXPECT_EQ(s["segmented"], 1);
  EXPECT_EQ(s["proposed_class_right"], 0);
  EXPECT_EQ(s["confusion"]["wine_cup"]["glass_jar"], 1);
  // The part alone: under half the object, so not segmented as one object; its IoU is kept.
  decisions = classDecisions(frame, {part});
  ASSERT_EQ(decisions.size(), 1u);
  EXPECT_TRUE(decisions[0].finalClass.empty());
  EXPECT_NEAR(decisions[0].maskIou, double(partPixels) / double(objectPixels), 1e-12);
  s = classDecisionSummary(decisions);
  EXPECT_EQ(s["segmented"], 0);
  EXPECT_TRUE(s["final_accuracy"].is_null());
  EXPECT_EQ(s["confusion"]["wine_cup"]["none"], 1);
  // Three instances, two segmented (one right as proposed, both right after the race): the
  // fractions count over the segmented ones.
  s = classDecisionSummary({{"bottle", "cup", "bottle", 0.9}, {"bottle", "bottle", "bottle", 0.8}, {"flute", "", "", 0.2}});
  EXPECT_DOUBLE_EQ(s["segmented_fraction"].get<double>(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s["proposed_accuracy"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(s["final_accuracy"].get<double>(), 1.0);
  EXPECT_EQ(s["confusion"]["bottle"]["bottle"], 2);
  EXPECT_EQ(s["confusion"]["flute"]["none"], 1);
}

}  // namespace
}  // namespace prolit::lit
