#pragma once
// Particle pose estimation by iterated likelihood weighting (estimator-spec section 6; McKenna and
// Nait-Charif 2007): particles (cuboid-centre position in the camera frame, rotation) start from
// the detection's centre votes and their depth likelihoods, then repeat score -> resample
// (systematic) -> diffuse until the best score reaches `stopScore` or `iterations` are done. The
// score of a pose is eta * IoU(silhouette, mask) + (1 - eta) * IoU(silhouette band, boundary mask)
// over the observation's region of interest, pixels marked as occluders left out; resampling
// weights are exp(lambda * score). Diffusion
// (metres, radians, standard deviations per axis) is annealed: sigma(k) = max(sigma0 * anneal^k,
// sigmaMin). For a model symmetric about its y axis no diffusion is spent on the roll about it.
//
// Determinism: every random number is keyed by (seed, iteration, particle), scores are computed
// independently per particle (TBB) and reduced in index order, so the result is the same for any
// thread count. Thread safety: estimatePose is reentrant.
#include <prolit/core/math.h>
#include <prolit/estimator/depth_likelihood.h>
#include <prolit/estimator/object_model.h>
#include <prolit/estimator/silhouette.h>

#include <cstdint>
#include <functional>
#include <vector>

namespace prolit::lit {

struct PoseFilterOptions {
  /// The spec's 400 particles, but a stop at 0.9, not its 0.7: with the boundary scored by the
  /// labels' own rule (Observation::boundaryWidth) the true pose scores 0.85-0.95, so 0.7 stopped
  /// at visibly worse poses. On 48 test frames (docs/estimator.md), pooled AUC / s per object:
  /// 400 / 0.7 0.885, 200 / 0.85 0.896 / 0.32, 400 / 0.85 0.901 / 0.53, 400 / 0.9 0.905 / 0.67.
  int particles = 400;
  int iterations = 100;
  double stopScore = 0.9;       ///< stop once the best raw score reaches this (the paper: 0.7)
  /// Also stop when the best score has not risen by `stallGain` within this many iterations (0 = never):
  /// an occluded or truncated object may never reach stopScore even at its true pose.
  int stallIterations = 20;
  double stallGain = 1e-3;
  double eta = 0.5;             ///< weight of the region IoU against the boundary IoU
  double lambda = 20.0;         ///< resampling weight exp(lambda * score); 0 = the paper's w = score
  double sigmaT0 = 0.08, sigmaTMin = 0.003;  ///< metres
  double sigmaR0 = 0.4, sigmaRMin = 0.02;    ///< radians
  double anneal = 0.9;
  double depthFactor = 2.0;     ///< depth diffused this much more than x, y
  /// Probability that a particle's diffusion also turns it half a turn about a random axis
  /// perpendicular to the model's y axis (through its cuboid centre): the upside-down twin of a
  /// pose, which casts a similar silhouette (a flute seen from above) and which small Gaussian
  /// steps cannot reach once the filter has settled. 0 = off.
  double flipProbability = 0.05;
  double eliteFraction = 0.1;   ///< carried over unchanged in the last `eliteIterations`
  int eliteIterations = 20;
  uint64_t seed = 1;
};

/// What the filter fits: the object's mask and boundary pixels in the centre view (zero outside the
/// region of interest), the region (detection box grown by 25 % per side) and the view's K.
/// `occluders` (empty, or the image's size) marks pixels where something in front may hide the
/// object: silhouette pixels there count neither for nor against a pose (occlusion-aware score).
struct Observation {
  Mask mask, boundary;
  Mask occluders;
  Box roi;
  Mat3d K = Mat3d::Identity();
  /// The boundary class's width (px, renderer/labels.h): a silhouette's boundary is scored as the
  /// pixels within this distance inside its outline (innerBoundaryBandInto), as the labels are.
  int boundaryWidth = 2;
};

/// One centre vote: pixel, confidence and the depth likelihood there.
struct CentreCandidate {
  Vec2d pixel = Vec2d::Zero();
  double weight = 1.0;
  DepthDistribution depth;
};

struct PoseEstimate {
  Mat4d cameraFromObject = Mat4d::Identity();  ///< model origin, rigid
  double score = 0.0;
  int iterations = 0;
};

/// Score of one pose (the likelihood above).
double poseScore(const ObjectModel& model, const Observation& obs, const Mat4d& cameraFromObject, double eta);

/// One particle: the object's cuboid centre in the camera frame (metres) and its rotation.
struct PoseParticle {
  Vec3d centre = Vec3d::Zero();
  Quatd rotation = Quatd::Identity();
};

/// The score of a pose (camera-from-object, model origin) in [0, 1]. Called concurrently from
/// several threads: it must be thread safe and depend on the pose alone.
using PoseScorer = std::function<double(const Mat4d& cameraFromObject)>;

/// `options.particles` particles drawn from `candidates` (P(m, k) proportional to weight_m *
/// prob_m(k), pixel jittered by half a pixel, depth uniform within the hypothesis' bin, uniform
/// rotations), back-projected through K.
std::vector<PoseParticle> particlesFromCandidates(const std::vector<CentreCandidate>& candidates, const Mat3d& K, const PoseFilterOptions& options);

/// `options.particles` particles uniform in the axis-aligned box centre +- halfSize (camera frame,
/// metres), with uniform rotations (PMCL's start).
std::vector<PoseParticle> particlesInBox(const Vec3d& centre, const Vec3d& halfSize, const PoseFilterOptions& options);

/// The filter loop (score -> stop? -> resample -> diffuse) from `start` with any score.
PoseEstimate runPoseFilter(const ObjectModel& model, std::vector<PoseParticle> start, const PoseFilterOptions& options, const PoseScorer& score);

/// The same loop, run in steps: advance(..., k) runs it up to iteration k (or its stop), a later
/// call goes on from there. Any split into steps gives what runPoseFilter gives with the same
/// model, options and score (the random numbers are keyed by iteration). Not thread safe.
class PoseFilterRun {
 public:
  explicit PoseFilterRun(std::vector<PoseParticle> start);  ///< throws for no particles
  void advance(const ObjectModel& model, const PoseFilterOptions& options, const PoseScorer& score, int untilIteration);
  bool finished() const { return finished_; }  ///< stopped (score, stall) or at options.iterations
  const PoseEstimate& best() const { return best_; }

 private:
  std::vector<PoseParticle> particles_;
  PoseEstimate best_;
  int iteration_ = 0, lastGain_ = 0;
  bool finished_ = false;
};

/// The LIT filter: particles from `candidates` (or all at `start` when given), scored by poseScore
/// against `obs`.
PoseEstimate estimatePose(const ObjectModel& model, const Observation& obs, const std::vector<CentreCandidate>& candidates,
                          const PoseFilterOptions& options, const Mat4d* start = nullptr);

/// One object model among several that may explain an observation, with its particles' starts.
struct ModelHypothesis {
  const ObjectModel* model = nullptr;
  std::vector<CentreCandidate> candidates;
};

/// One round of a class race: every model still in it runs to `untilIteration`, then the `keep`
/// best-scoring go on.
struct RaceRound {
  int untilIteration = 0;
  size_t keep = 0;
};
/// The successive-halving schedule of `models` (>= 2) models racing for `race` (>= 1) iterations:
/// m = ceil(log2 models) rounds; round j (0-based) ends at max(1, race >> (m - 1 - j)) iterations
/// and keeps ceil(half) of those in it, the last keeping 1. Two models: one round to `race`; five
/// with race 20: to 5 keeping 3, to 10 keeping 2, to 20 keeping 1. (A small race can repeat an
/// iteration count: a round then adds no iterations and only drops models.)
std::vector<RaceRound> raceSchedule(size_t models, int race);

/// The LIT filter for several models (classes) of one observation, as a race (raceSchedule, with
/// `raceIterations` clamped to [1, options.iterations]; ties keep the earlier model); then only the
/// one left goes on to its end. Returns that model's index and estimate. One hypothesis is
/// estimatePose exactly.
std::pair<size_t, PoseEstimate> estimatePoseAmong(const std::vector<ModelHypothesis>& hypotheses, const Observation& obs,
                                                  const PoseFilterOptions& options, int raceIterations);

}  // namespace prolit::lit
