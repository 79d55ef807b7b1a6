#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/estimator/pose_filter.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace prolit::lit {
namespace {

using Particle = PoseParticle;

// Random numbers keyed by (seed, iteration, particle): independent of scheduling.
class Draws {
 public:
  Draws(uint64_t seed, uint64_t iteration, uint64_t particle) : rng_(hashCombine(hashCombine(seed, iteration), particle)) {}
  double uniform() { return (double(rng_.nextU32() >> 5) * 67108864.0 + double(rng_.nextU32() >> 6)) * 0x1p-53; }
  double gaussian() {
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  Pcg32 rng_;
};

Mat4d poseOf(const ObjectModel& model, const Particle& p) {
  Mat4d m = Mat4d::Identity();
  const Mat3d r = p.rotation.toRotationMatrix();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 1>() = p.centre - r * model.centre();
  return m;
}

Box unionBox(const Box& a, const Box& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return {std::min(a.x0, b.x0), std::min(a.y0, b.y0), std::max(a.x1, b.x1), std::max(a.y1, b.y1)};
}

}  // namespace

double poseScore(const ObjectModel& model, const Observation& obs, const Mat4d& cameraFromObject, double eta) {
  thread_local Mask silhouette;
  if (silhouette.width != obs.mask.width || silhouette.height != obs.mask.height) silhouette = Mask(obs.mask.width, obs.mask.height);
  const Box drawn = rasteriseSilhouette(model, cameraFromObject, obs.K, silhouette);
  const Box box = unionBox(obs.roi, Box{drawn.x0 - 2, drawn.y0 - 2, drawn.x1 + 2, drawn.y1 + 2});
  const Mask* ignore = obs.occluders.pixels.empty() ? nullptr : &obs.occluders;
  const double region = iouInBox(silhouette, obs.mask, box, ignore);
  thread_local Mask band;
  innerBoundaryBandInto(silhouette, drawn, obs.boundaryWidth, band);
  const double edge = iouInBox(band, obs.boundary, box, ignore);
  return eta * region + (1.0 - eta) * edge;
}

namespace {

Quatd uniformRotation(Draws& d) {  // Shoemake
  const double u1 = d.uniform(), u2 = d.uniform(), u3 = d.uniform();
  return Quatd(std::sqrt(u1) * std::cos(2 * std::numbers::pi * u3), std::sqrt(1 - u1) * std::sin(2 * std::numbers::pi * u2),
               std::sqrt(1 - u1) * std::cos(2 * std::numbers::pi * u2), std::sqrt(u1) * std::sin(2 * std::numbers::pi * u3));
}

}  // namespace

std::vector<PoseParticle> particlesFromCandidates(const std::vector<CentreCandidate>& candidates, const Mat3d& K, const PoseFilterOptions& o) {
  const int n = std::max(1, o.particles);
  std::vector<Particle> particles(n);
  // Joint table over (candidate, depth hypothesis), drawn by systematic resampling.
  std::vector<std::pair<int, int>> cells;
  std::vector<double> cdf;
  double total = 0.0;
  for (size_t m = 0; m < candidates.size(); ++m)
    for (size_t k = 0; k < candidates[m].depth.prob.size(); ++k) {
      const double p = candidates[m].weight * candidates[m].depth.prob[k];
      if (!(p > 0.0)) continue;
      total += p;
      cells.push_back({int(m), int(k)});
      cdf.push_back(total);
    }
  if (cells.empty()) fail("pose filter", "no centre candidate with a depth likelihood to start from");
  Draws d0(o.seed, 0xfffffff0u, 0);
  const double offset = d0.uniform();
  size_t cell = 0;
  for (int i = 0; i < n; ++i) {
    const double target = (offset + i) / n * total;
    while (cell + 1 < cdf.size() && cdf[cell] < target) ++cell;
    const CentreCandidate& c = candidates[size_t(cells[cell].first)];
    const int k = cells[cell].second;
    Draws d(o.seed, 0xfffffff1u, uint64_t(i));
    const double u = c.pixel.x() + d.uniform() - 0.5, v = c.pixel.y() + d.uniform() - 0.5;
    // depth uniform between the neighbouring hypotheses' midpoints
    const std::vector<double>& z = c.depth.depth;
    const double lo = k > 0 ? 0.5 * (z[k] + z[k - 1]) : z[k], hi = k + 1 < int(z.size()) ? 0.5 * (z[k] + z[k + 1]) : z[k];
    const double depth = lo + (hi - lo) * d.uniform();
    particles[i].centre = Vec3d((u - K(0, 2)) * depth / K(0, 0), (v - K(1, 2)) * depth / K(1, 1), depth);
    particles[i].rotation = uniformRotation(d);
  }
  return particles;
}

std::vector<PoseParticle> particlesInBox(const Vec3d& centre, const Vec3d& halfSize, const PoseFilterOptions& o) {
  std::vector<Particle> particles(size_t(std::max(1, o.particles)));
  for (size_t i = 0; i < particles.size(); ++i) {
    Draws d(o.seed, 0xfffffff2u, uint64_t(i));
    for (int a = 0; a < 3; ++a) particles[i].centre[a] = centre[a] + halfSize[a] * (2.0 * d.uniform() - 1.0);
    particles[i].rotation = uniformRotation(d);
  }
  return particles;
}

PoseEstimate estimatePose(const ObjectModel& model, const Observation& obs, const std::vector<CentreCandidate>& candidates,
                          const PoseFilterOptions& o, const Mat4d* start) {
  std::vector<Particle> particles;
  if (start) {
    const Mat3d r = start->topLeftCorner<3, 3>();
    particles.assign(size_t(std::max(1, o.particles)), Particle{r * model.centre() + start->topRightCorner<3, 1>(), Quatd(r)});
  } else {
    particles = particlesFromCandidates(candidates, obs.K, o);
  }
  return runPoseFilter(model, std::move(particles), o, [&](const Mat4d& pose) { return poseScore(model, obs, pose, o.eta); });
}

std::vector<RaceRound> raceSchedule(size_t models, int race) {
  if (models < 2 || race < 1) fail("pose filter", "a race needs at least 2 models and 1 iteration (got {} and {})", models, race);
  int rounds = 0;
  while ((size_t(1) << rounds) < models) ++rounds;
  std::vector<RaceRound> schedule;
  size_t alive = models;
  for (int j = 0; j < rounds; ++j) {
    alive = (alive + 1) / 2;
    schedule.push_back({std::max(1, race >> (rounds - 1 - j)), alive});
  }
  return schedule;
}

std::pair<size_t, PoseEstimate> estimatePoseAmong(const std::vector<ModelHypothesis>& hypotheses, const Observation& obs,
                                                  const PoseFilterOptions& o, int raceIterations) {
  if (hypotheses.empty()) fail("pose filter", "no model to fit");
  std::vector<PoseFilterRun> runs;
  std::vector<PoseScorer> scorers;
  for (const ModelHypothesis& h : hypotheses) {
    runs.emplace_back(particlesFromCandidates(h.candidates, obs.K, o));
    scorers.push_back([&obs, &o, model = h.model](const Mat4d& pose) { return poseScore(*model, obs, pose, o.eta); });
  }
  const int end = std::max(1, o.iterations);
  const int race = hypotheses.size() == 1 ? end : std::clamp(raceIterations, 1, end);
  std::vector<size_t> alive(runs.size());
  for (size_t k = 0; k < alive.size(); ++k) alive[k] = k;
  if (runs.size() > 1)
    for (const RaceRound& round : raceSchedule(runs.size(), race)) {
      for (const size_t k : alive) runs[k].advance(*hypotheses[k].model, o, scorers[k], round.untilIteration);
      std::stable_sort(alive.begin(), alive.end(), [&](size_t a, size_t b) { return runs[a].best().score > runs[b].best().score; });
      alive.resize(round.keep);
      std::sort(alive.begin(), alive.end());  // survivors in hypothesis order again
    }
  const size_t lead = alive.front();
  runs[lead].advance(*hypotheses[lead].model, o, scorers[lead], end);
  return {lead, runs[lead].best()};
}

PoseFilterRun::PoseFilterRun(std::vector<PoseParticle> start) : particles_(std::move(start)) {
  if (particles_.empty()) fail("pose filter", "no particles to start from");
  best_.score = -1.0;
}

void PoseFilterRun::advance(const ObjectModel& model, const PoseFilterOptions& o, const PoseScorer& score, int untilIteration) {
  const int n = int(particles_.size());
  const int last = std::max(1, o.iterations);
  std::vector<double> scores(n);
  std::vector<Particle> next(n);
  for (; !finished_ && iteration_ < std::min(untilIteration, last); ++iteration_) {
    const int it = iteration_;
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 8), [&](const tbb::blocked_range<int>& r) {
      for (int i = r.begin(); i < r.end(); ++i) scores[i] = score(poseOf(model, particles_[i]));
    });
    const int top = int(std::max_element(scores.begin(), scores.end()) - scores.begin());  // first of ties
    best_.iterations = it + 1;
    if (scores[top] > best_.score) {
      if (scores[top] > best_.score + o.stallGain) lastGain_ = it;
      best_.score = scores[top];
      best_.cameraFromObject = poseOf(model, particles_[top]);
    }
    if (scores[top] >= o.stopScore || it + 1 == o.iterations) finished_ = true;
    if (o.stallIterations > 0 && it - lastGain_ >= o.stallIterations) finished_ = true;
    if (finished_) break;
    // weights, systematic resampling
    std::vector<double> cdf(n);
    double total = 0.0;
    for (int i = 0; i < n; ++i) {
      total += o.lambda > 0 ? std::exp(o.lambda * (scores[i] - scores[top])) : std::max(scores[i], 1e-12);
      cdf[i] = total;
    }
    Draws dr(o.seed, uint64_t(it), 0xffffffffu);
    const double offset = dr.uniform();
    int j = 0;
    for (int i = 0; i < n; ++i) {
      const double target = (offset + i) / n * total;
      while (j + 1 < n && cdf[j] < target) ++j;
      next[i] = particles_[j];
    }
    // elitist carry-over of the best particles in the final iterations (no noise)
    int elite = 0;
    std::vector<int> order;
    if (it >= o.iterations - o.eliteIterations) {
      elite = std::min(n, int(o.eliteFraction * n));
      order.resize(n);
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });
    }
    const double sigmaT = std::max(o.sigmaT0 * std::pow(o.anneal, it), o.sigmaTMin);
    const double sigmaR = std::max(o.sigmaR0 * std::pow(o.anneal, it), o.sigmaRMin);
    for (int i = 0; i < n; ++i) {
      if (i < elite) {
        next[i] = particles_[order[i]];
        continue;
      }
      Draws d(o.seed, uint64_t(it) + 1, uint64_t(i));
      Particle& p = next[i];
      p.centre += Vec3d(sigmaT * d.gaussian(), sigmaT * d.gaussian(), o.depthFactor * sigmaT * d.gaussian());
      Vec3d e(sigmaR * d.gaussian(), sigmaR * d.gaussian(), sigmaR * d.gaussian());
      if (model.symmetricAboutY) e.y() = 0.0;  // roll about the symmetry axis changes nothing
      const double angle = e.norm();
      if (angle > 0) p.rotation = (p.rotation * Quatd(Eigen::AngleAxisd(angle, e / angle))).normalized();
      if (o.flipProbability > 0 && d.uniform() < o.flipProbability) {
        const double phi = 2 * std::numbers::pi * d.uniform();  // axis in the model's xz plane
        p.rotation = (p.rotation * Quatd(Eigen::AngleAxisd(std::numbers::pi, Vec3d(std::cos(phi), 0.0, std::sin(phi))))).normalized();
      }
    }
    particles_.swap(next);
  }
  if (iteration_ >= last) finished_ = true;
}

PoseEstimate runPoseFilter(const ObjectModel& model, std::vector<PoseParticle> particles, const PoseFilterOptions& o, const PoseScorer& score) {
  PoseFilterRun run(std::move(particles));
  run.advance(model, o, score, std::max(1, o.iterations));
  return run.best();
}

}  // namespace prolit::lit
