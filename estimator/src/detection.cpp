#include <prolit/estimator/detection.h>

#include <algorithm>
#include <cmath>
#include <deque>

namespace prolit::lit {

namespace {
Mask morph(const Mask& m, bool dilate) {
  Mask r(m.width, m.height);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      bool v = !dilate;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int qx = x + dx, qy = y + dy;
          const bool inside = qx >= 0 && qy >= 0 && qx < m.width && qy < m.height;
          const bool q = inside ? m.at(qx, qy) != 0 : !dilate;
          v = dilate ? (v || q) : (v && q);
        }
      r.at(x, y) = v;
    }
  return r;
}
}  // namespace

Mask dilate3x3(const Mask& m) { return morph(m, true); }
Mask erode3x3(const Mask& m) { return morph(m, false); }

Mask fillHoles(const Mask& m) {
  Mask outside(m.width, m.height);
  std::deque<std::pair<int, int>> q;
  auto push = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= m.width || y >= m.height || m.at(x, y) || outside.at(x, y)) return;
    outside.at(x, y) = 1;
    q.emplace_back(x, y);
  };
  for (int x = 0; x < m.width; ++x) push(x, 0), push(x, m.height - 1);
  for (int y = 0; y < m.height; ++y) push(0, y), push(m.width - 1, y);
  while (!q.empty()) {
    auto [x, y] = q.front();
    q.pop_front();
    push(x + 1, y), push(x - 1, y), push(x, y + 1), push(x, y - 1);
  }
  Mask r(m.width, m.height);
  for (size_t i = 0; i < r.pixels.size(); ++i) r.pixels[i] = !outside.pixels[i];
  return r;
}

namespace {

struct Mode {
  Vec2d at = Vec2d::Zero();
  std::vector<Vec2d> members;  ///< the mean-shift modes merged into this one (at among them)
  double mass = 0;
  int64_t votes = 0;
};

// A vote belongs to the mode with the nearest member: a merged group keeps the votes of all its bumps.
double squaredDistance(const Mode& m, const Vec2d& p) {
  double d = (p - m.at).squaredNorm();
  for (const Vec2d& q : m.members) d = std::min(d, (p - q).squaredNorm());
  return d;
}

size_t nearestMode(const std::vector<Mode>& modes, const Vec2d& p) {
  size_t best = 0;
  for (size_t k = 1; k < modes.size(); ++k)
    if (squaredDistance(modes[k], p) < squaredDistance(modes[best], p)) best = k;
  return best;
}

// Modes of the votes: mean-shift from spread-out seeds, merged within one bandwidth; each vote
// then counts for its nearest mode.
double voteDensity(const std::vector<CentreVote>& votes, const Vec2d& x, double bandwidth) {
  const double inv2s2 = 1.0 / (2.0 * bandwidth * bandwidth);
  double d = 0;
  for (const CentreVote& v : votes) d += v.confidence * std::exp(-(v.centre - x).squaredNorm() * inv2s2);
  return d;
}

// Modes are one object when the vote density along the segment joining them never falls below
// valleyRatio times the lower of their two peaks (union over all such pairs, none farther apart
// than kMaxMergeBandwidths bandwidths, which also bounds the cost); a group is centred on its
// densest mode and keeps the others as members. Noisy votes of one object give bumps with shallow
// saddles between them, two objects' votes two peaks with a deep valley.
constexpr double kMaxMergeBandwidths = 8.0;

std::vector<Mode> mergeAcrossShallowValleys(const std::vector<CentreVote>& votes, const std::vector<Mode>& modes, double bandwidth,
                                            double valleyRatio) {
  const size_t n = modes.size();
  std::vector<double> peak(n);
  for (size_t i = 0; i < n; ++i) peak[i] = voteDensity(votes, modes[i].at, bandwidth);
  std::vector<size_t> group(n);
  for (size_t i = 0; i < n; ++i) group[i] = i;
  auto root = [&](size_t i) {
    while (group[i] != i) i = group[i] = group[group[i]];
    return i;
  };
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      if (root(i) == root(j) || (modes[j].at - modes[i].at).norm() > kMaxMergeBandwidths * bandwidth) continue;
      const double floor = valleyRatio * std::min(peak[i], peak[j]);
      const int steps = std::max(2, int(std::ceil((modes[j].at - modes[i].at).norm() / (0.5 * bandwidth))));
      bool shallow = true;
      for (int k = 1; k < steps && shallow; ++k) {
        const double t = double(k) / steps;
        shallow = voteDensity(votes, (1 - t) * modes[i].at + t * modes[j].at, bandwidth) >= floor;
      }
      if (shallow) group[root(j)] = root(i);
    }
  std::vector<Mode> merged;
  for (size_t i = 0; i < n; ++i) {
    if (root(i) != i) continue;
    size_t best = i;
    Mode group;
    for (size_t k = 0; k < n; ++k)
      if (root(k) == i) {
        if (peak[k] > peak[best]) best = k;
        group.members.push_back(modes[k].at);
      }
    group.at = modes[best].at;
    merged.push_back(std::move(group));
  }
  return merged;
}

std::vector<Mode> voteModes(const std::vector<CentreVote>& votes, double bandwidth, double valleyRatio) {
  std::vector<CentreVote> sample = votes;
  if (sample.size() > 2000) {  // a deterministic stride keeps the cost bounded
    std::vector<CentreVote> s;
    const size_t step = (sample.size() + 1999) / 2000;
    for (size_t i = 0; i < sample.size(); i += step) s.push_back(sample[i]);
    sample.swap(s);
  }
  // Seeds: the strongest votes that lie at least one bandwidth from every earlier seed (up to 64),
  // so that every cluster of votes gets one whatever the order of the pixels.
  std::vector<CentreVote> seeds;
  for (const CentreVote& v : strongestVotes(sample, sample.size())) {
    if (seeds.size() >= 64) break;
    bool near = false;
    for (const CentreVote& q : seeds) near = near || (q.centre - v.centre).norm() < bandwidth;
    if (!near) seeds.push_back(v);
  }
  std::vector<Mode> modes;
  for (const CentreVote& seed : seeds) {
    const Vec2d x = meanShiftFrom(sample, seed.centre, bandwidth);
    bool merged = false;
    for (const Mode& m : modes) merged = merged || (m.at - x).norm() < bandwidth;
    if (!merged) modes.push_back(Mode{x, {}, 0.0, 0});
  }
  if (valleyRatio > 0 && modes.size() > 1) modes = mergeAcrossShallowValleys(sample, modes, bandwidth, valleyRatio);
  for (const CentreVote& v : votes) {
    if (!modes.empty()) {
      const size_t best = nearestMode(modes, v.centre);
      modes[best].mass += v.confidence;
      ++modes[best].votes;
    }
  }
  return modes;
}

}  // namespace

std::vector<MaskComponent> findDetections(const Segmentation& s, const DetectionOptions& o) {
  const int w = s.width, h = s.height;
  Mask fg(w, h);
  for (size_t i = 0; i < fg.pixels.size(); ++i) fg.pixels[i] = s.labels[i] != kLabelBackground;
  fg = fillHoles(erode3x3(dilate3x3(dilate3x3(erode3x3(fg)))));  // opening, closing, holes
  const double minPixels = o.minAreaFraction * w * h;
  std::vector<int> component(size_t(w) * h, -1);
  std::vector<MaskComponent> out;
  int next = 0;
  for (int y0 = 0; y0 < h; ++y0)
    for (int x0 = 0; x0 < w; ++x0) {
      if (!fg.at(x0, y0) || component[size_t(y0) * w + x0] >= 0) continue;
      std::vector<std::pair<int, int>> pixels;
      std::deque<std::pair<int, int>> q{{x0, y0}};
      component[size_t(y0) * w + x0] = next;
      while (!q.empty()) {
        auto [x, y] = q.front();
        q.pop_front();
        pixels.emplace_back(x, y);
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int qx = x + dx, qy = y + dy;
            if (qx < 0 || qy < 0 || qx >= w || qy >= h || !fg.at(qx, qy) || component[size_t(qy) * w + qx] >= 0) continue;
            component[size_t(qy) * w + qx] = next;
            q.emplace_back(qx, qy);
          }
      }
      ++next;
      if (double(pixels.size()) < minPixels) continue;
      // Votes of the component's transparent pixels.
      std::vector<CentreVote> votes;
      std::vector<size_t> votePixel;
      for (auto [x, y] : pixels) {
        const size_t i = size_t(y) * w + x;
        if (s.labels[i] != kLabelTransparent) continue;
        votes.push_back({Vec2d(s.centres[2 * i], s.centres[2 * i + 1]), double(s.confidence[i])});
        votePixel.push_back(i);
      }
      std::vector<Mode> modes = voteModes(votes, o.bandwidthScale * voteBandwidth(w), o.valleyRatio);
      double mass = 0;
      for (const Mode& m : modes) mass += m.mass;
      std::vector<Mode> kept;
      for (const Mode& m : modes)
        if (m.votes >= o.minModeVotes && m.mass >= o.minModeMass * mass) kept.push_back(m);
      if (kept.empty()) {  // too few votes to split: one part, centred on the strongest mode or the box
        Mode m;
        if (!modes.empty()) m = *std::max_element(modes.begin(), modes.end(), [](const Mode& a, const Mode& b) { return a.mass < b.mass; });
        kept.push_back(m);
      }
      // Part of each pixel: voting pixels by their nearest mode, the others by breadth-first
      // growth from the voting pixels inside the component.
      std::vector<int> part(size_t(w) * h, -1);
      std::deque<std::pair<int, int>> grow;
      for (size_t k = 0; k < votes.size(); ++k) {
        part[votePixel[k]] = int(nearestMode(kept, votes[k].centre));
        grow.emplace_back(int(votePixel[k] % size_t(w)), int(votePixel[k] / size_t(w)));
      }
      if (grow.empty()) {
        part[size_t(pixels[0].second) * w + pixels[0].first] = 0;
        grow.push_back(pixels[0]);
      }
      const int id = next - 1;
      while (!grow.empty()) {
        auto [x, y] = grow.front();
        grow.pop_front();
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int qx = x + dx, qy = y + dy;
            if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
            const size_t qi = size_t(qy) * w + qx;
            if (component[qi] != id || part[qi] >= 0) continue;
            part[qi] = part[size_t(y) * w + x];
            grow.emplace_back(qx, qy);
          }
      }
      for (size_t m = 0; m < kept.size(); ++m) {
        MaskComponent c;
        c.mask = Mask(w, h);
        c.boundary = Mask(w, h);
        for (auto [x, y] : pixels) {
          const size_t i = size_t(y) * w + x;
          if (part[i] != int(m)) continue;
          c.mask.at(x, y) = 1;
          c.boundary.at(x, y) = s.labels[i] == kLabelBoundary;
        }
        if (double(c.mask.count()) < minPixels) continue;
        c.box = c.mask.bounds();
        std::vector<CentreVote> mine;
        for (size_t k = 0; k < votes.size(); ++k)
          if (part[votePixel[k]] == int(m)) mine.push_back(votes[k]);
        c.votes = int64_t(mine.size());
        const auto top = strongestVotes(mine, 50);
        double conf = 0;
        for (const CentreVote& v : top) conf += v.confidence;
        c.confidence = top.empty() ? 0.0 : conf / double(top.size());
        c.centre = mine.empty() ? Vec2d(0.5 * (c.box.x0 + c.box.x1), 0.5 * (c.box.y0 + c.box.y1)) : kept[m].at;
        out.push_back(std::move(c));
      }
    }
  return out;
}

}  // namespace prolit::lit
