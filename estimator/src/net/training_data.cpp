#include <prolit/estimator/net/training_data.h>

#include <prolit/core/error.h>
#include <prolit/io/image_io.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>

namespace prolit::lit {

namespace fs = std::filesystem;

std::vector<ObjectClass> labelledClasses(const std::vector<io::FrameRecord>& frames, const std::string& where) {
  std::map<int, std::string> classOf;
  for (const io::FrameRecord& f : frames)
    for (const io::FrameObject& ob : f.objects) {
      auto [it, fresh] = classOf.emplace(ob.classId, ob.className);
      if (!fresh && it->second != ob.className)
        throw Error((f.dir / "frame.json").string(), fmt::format("class id {} is '{}' here but '{}' elsewhere", ob.classId, ob.className, it->second));
    }
  if (classOf.empty()) throw Error(where, "the datasets have no labelled objects");
  std::vector<ObjectClass> classes;
  for (const auto& [id, name] : classOf) classes.push_back({name, id});
  return classes;
}

LightFieldExample readExample(const io::FrameRecord& frame, bool withTargets) {
  const RigSpec& spec = frame.rig.spec();
  LightFieldExample ex;
  ex.rows = spec.rows;
  ex.cols = spec.cols;
  ex.width = spec.width;
  ex.height = spec.height;
  const size_t viewSize = size_t(ex.width) * ex.height * 3;
  ex.rgb.resize(viewSize * ex.views());
  for (int k = 0; k < ex.views(); ++k) {
    const fs::path path = frame.viewImage(k);
    // The size from the header first: a wrong-sized view is refused before it is decoded. A capture
    // has no frame.json; its size is its first view's.
    const io::ImageShape shape = io::readImageShape(path);
    const std::string expected = !frame.isCapture() ? "frame.json says" : fmt::format("the first view {} is", frame.viewImage(0).filename().string());
    if (shape.width != ex.width || shape.height != ex.height)
      throw Error("", fmt::format("{}: image is {}x{} but {} {}x{}", path.string(), shape.width, shape.height, expected, ex.width, ex.height));
    const io::Image<uint8_t> img = io::readImage<uint8_t>(path, 3);
    if (img.width != ex.width || img.height != ex.height)
      throw Error("", fmt::format("{}: image is {}x{} but {} {}x{}", path.string(), img.width, img.height, expected, ex.width, ex.height));
    std::copy(img.pixels.begin(), img.pixels.end(), ex.rgb.begin() + ptrdiff_t(viewSize * k));
  }
  const int centre = frame.rig.centreView();
  if (!withTargets) return ex;
  if (!frame.hasLabels(centre)) throw Error("", fmt::format("{}: the centre view has no label images", frame.dir.string()));
  const fs::path segPath = frame.labelImage(centre, "segmentation");
  const io::Image<uint8_t> seg = io::readImage<uint8_t>(segPath, 1);
  const fs::path instPath = frame.labelImage(centre, "instance");
  const io::Image<uint16_t> inst = io::readImage<uint16_t>(instPath, 1);
  if (seg.width != ex.width || seg.height != ex.height)
    throw Error("", fmt::format("{}: labels are {}x{}, the views {}x{}", segPath.string(), seg.width, seg.height, ex.width, ex.height));
  if (inst.width != ex.width || inst.height != ex.height)
    throw Error("", fmt::format("{}: labels are {}x{}, the views {}x{}", instPath.string(), inst.width, inst.height, ex.width, ex.height));
  std::unordered_map<int, Vec2d> centreOf;
  std::unordered_map<int, uint16_t> classOf;
  for (const io::FrameObject& o : frame.objects) {
    if (o.centrePerView[size_t(centre)]) centreOf[o.instanceId] = *o.centrePerView[size_t(centre)];
    if (o.classId < 1 || o.classId > 65535) throw Error((frame.dir / "frame.json").string(), fmt::format("class id {} is out of range (1..65535)", o.classId));
    classOf[o.instanceId] = uint16_t(o.classId);
  }
  ex.seg = seg.pixels;
  ex.centre.assign(size_t(ex.width) * ex.height * 2, std::numeric_limits<float>::quiet_NaN());
  ex.classId.assign(ex.seg.size(), 0);
  for (size_t i = 0; i < ex.seg.size(); ++i) {
    if (ex.seg[i] >= kSegClasses) throw Error("", fmt::format("{}: label {} is not 0, 1 or 2", segPath.string(), int(ex.seg[i])));
    if (ex.seg[i] == kLabelBackground) continue;
    if (auto c = classOf.find(inst.pixels[i]); c != classOf.end()) ex.classId[i] = c->second;
    if (ex.seg[i] != kLabelTransparent) continue;
    auto it = centreOf.find(inst.pixels[i]);
    if (it == centreOf.end()) continue;
    ex.centre[2 * i] = float(it->second.x());
    ex.centre[2 * i + 1] = float(it->second.y());
  }
  return ex;
}

std::array<int64_t, kSegClasses> classCounts(const std::vector<const LightFieldExample*>& examples) {
  std::array<int64_t, kSegClasses> n{};
  for (const LightFieldExample* ex : examples)
    for (uint8_t v : ex->seg) ++n[v];
  return n;
}

std::array<float, kSegClasses> classWeights(const std::array<int64_t, kSegClasses>& counts) {
  if (counts[kLabelTransparent] == 0)
    throw Error("", "the training frames have no transparent pixels: there is nothing for the network to learn");
  std::array<double, kSegClasses> n{double(counts[0]), double(counts[1]), double(counts[0]) / 50.0};
  if (n[0] == 0) n[0] = n[2] = double(counts[1]);  // all glass (a crop-filling object): no background count to use
  const double total = n[0] + n[1] + n[2];
  std::array<double, kSegClasses> w{};
  double mean = 0;
  for (int c = 0; c < kSegClasses; ++c) mean += (w[c] = total / n[c]) / kSegClasses;
  std::array<float, kSegClasses> r{};
  for (int c = 0; c < kSegClasses; ++c) r[c] = float(w[c] / mean);
  return r;
}

std::array<float, kSegClasses> classWeights(const std::array<int64_t, kSegClasses>& counts, const std::string& rule) {
  std::array<float, kSegClasses> w = classWeights(counts);  // also refuses data without glass
  if (rule == "authors") return w;
  if (rule == "none") return {1, 1, 1};
  if (rule != "sqrt") throw Error("--class-weights", fmt::format("'{}': expected authors, sqrt or none", rule));
  double mean = 0;
  for (float& x : w) mean += (x = std::sqrt(x)) / kSegClasses;
  for (float& x : w) x = float(x / mean);
  return w;
}

namespace {
double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * double(rng() >> 11) * 0x1.0p-53; }

// Output (x, y, view row r, view col c) -> source pixel and view, for an output of ow x oh pixels
// and orows x ocols views: undo the flips, then the transpose, then the crop.
struct Mapping {
  const LightFieldExample& ex;
  const Augmentation& a;
  int ow, oh, orows, ocols;
  Mapping(const LightFieldExample& e, const Augmentation& aug)
      : ex(e),
        a(aug),
        ow(aug.transpose ? aug.cropHeight : aug.cropWidth),
        oh(aug.transpose ? aug.cropWidth : aug.cropHeight),
        orows(aug.transpose ? e.cols : e.rows),
        ocols(aug.transpose ? e.rows : e.cols) {}
  void pixel(int x, int y, int& sx, int& sy) const {
    const int xf = a.flipX ? ow - 1 - x : x, yf = a.flipY ? oh - 1 - y : y;
    sx = a.cropX + (a.transpose ? yf : xf);
    sy = a.cropY + (a.transpose ? xf : yf);
  }
  int view(int r, int c) const {
    const int cf = a.flipX ? ocols - 1 - c : c, rf = a.flipY ? orows - 1 - r : r;
    return a.transpose ? cf * ex.cols + rf : rf * ex.cols + cf;
  }
};
}  // namespace

Augmentation Augmentation::identity(const LightFieldExample& ex) {
  Augmentation a;
  a.cropWidth = ex.width;
  a.cropHeight = ex.height;
  return a;
}

CameraSensorRanges defaultSensorAugmentation() {
  CameraSensorRanges r;
  r.probability = 0.8;
  r.exposureEv = {-0.5, 0.5};
  r.vignetting = {0.0, 0.3};
  r.blurSigmaPx = {0.0, 0.8};
  r.shotNoise = {0.0, 0.003};
  r.readNoise = {0.0, 0.008};
  r.whiteBalance = {0.9, 1.1};
  r.srgbProbability = 0.5;
  r.gamma = {1.8, 2.6};
  r.jpegProbability = 0.3;
  r.jpegQualityMin = 50;
  r.jpegQualityMax = 95;
  return r;
}

Augmentation Augmentation::draw(const LightFieldExample& ex, int crop, bool geometric, bool photometric, std::mt19937_64& rng,
                                const CameraSensorRanges* sensorRanges) {
  Augmentation a = identity(ex);
  if (crop > 0 && crop < ex.width) {
    a.cropWidth = crop;
    a.cropX = int(rng() % uint64_t(ex.width - crop + 1));
  }
  if (crop > 0 && crop < ex.height) {
    a.cropHeight = crop;
    a.cropY = int(rng() % uint64_t(ex.height - crop + 1));
  }
  const uint64_t bits = rng();
  if (geometric) {
    a.flipX = bits & 1;
    a.flipY = bits & 2;
    // A transpose swaps the view grid's rows and columns: only a square rig (with fx = fy, which
    // prolit's rigs have unless set otherwise) keeps its geometry.
    a.transpose = ex.rows == ex.cols && (bits & 4);
  }
  if (photometric) {
    const double brightness = uniform(rng, 0.75, 1.25);
    for (float& g : a.gain) g = float(brightness * uniform(rng, 0.9, 1.1));
    a.offset = float(uniform(rng, -0.08, 0.08));
  }
  if (sensorRanges) {
    a.sensor = drawCameraSensor(*sensorRanges, [&rng] { return uniform(rng, 0.0, 1.0); });
    a.sensorNoiseKey = rng();
  }
  return a;
}

torch::Tensor augmentedInput(const LightFieldExample& ex, const Augmentation& a) {
  const Mapping m(ex, a);
  const int views = ex.views();
  // The output views' 8-bit pixels (crop, flips, transpose), then the second camera over them.
  std::vector<std::vector<uint8_t>> codes(size_t(views), std::vector<uint8_t>(size_t(m.oh) * m.ow * 3));
  const size_t viewSize = size_t(ex.width) * ex.height * 3;
  for (int r = 0; r < m.orows; ++r)
    for (int c = 0; c < m.ocols; ++c) {
      const uint8_t* src = ex.rgb.data() + viewSize * size_t(m.view(r, c));
      uint8_t* dst = codes[size_t(r * m.ocols + c)].data();
      for (int y = 0; y < m.oh; ++y)
        for (int x = 0; x < m.ow; ++x) {
          int sx, sy;
          m.pixel(x, y, sx, sy);
          std::copy_n(src + (size_t(sy) * ex.width + sx) * 3, 3, dst + (size_t(y) * m.ow + x) * 3);
        }
    }
  if (a.sensor) applyCameraSensor(codes, m.ow, m.oh, *a.sensor, a.sensorNoiseKey);
  torch::Tensor t = torch::empty({3, views, m.oh, m.ow}, torch::kFloat32);
  float* out = t.data_ptr<float>();
  const size_t plane = size_t(m.oh) * m.ow;
  for (int k = 0; k < views; ++k)
    for (size_t p = 0; p < plane; ++p)
      for (int ch = 0; ch < 3; ++ch) {
        const float v = float(codes[size_t(k)][p * 3 + size_t(ch)]) / 255.0f * a.gain[size_t(ch)] + a.offset;
        out[(size_t(ch) * views + size_t(k)) * plane + p] = std::clamp(v, 0.0f, 1.0f);
      }
  return t;
}

Targets augmentedTargets(const LightFieldExample& ex, const Augmentation& a, int imageWidth, int imageHeight,
                         const std::vector<ObjectClass>& classes) {
  if (ex.seg.empty()) throw Error("", "augmentedTargets: the example has no labels");
  const Mapping m(ex, a);
  Targets t;
  t.seg = torch::empty({m.oh, m.ow}, torch::kInt64);
  t.offset = torch::zeros({2, m.oh, m.ow}, torch::kFloat32);
  t.mask = torch::zeros({m.oh, m.ow}, torch::kBool);
  int64_t* seg = t.seg.data_ptr<int64_t>();
  float* off = t.offset.data_ptr<float>();
  bool* mask = t.mask.data_ptr<bool>();
  int64_t* cls = nullptr;
  std::unordered_map<uint16_t, int64_t> indexOf;
  if (!classes.empty()) {
    t.objectClass = torch::full({m.oh, m.ow}, kNoClassTarget, torch::kInt64);
    cls = t.objectClass.data_ptr<int64_t>();
    for (size_t k = 0; k < classes.size(); ++k) indexOf[uint16_t(classes[k].classId)] = int64_t(k);
  }
  const size_t plane = size_t(m.oh) * m.ow;
  for (int y = 0; y < m.oh; ++y)
    for (int x = 0; x < m.ow; ++x) {
      int sx, sy;
      m.pixel(x, y, sx, sy);
      const size_t s = size_t(sy) * ex.width + sx, o = size_t(y) * m.ow + x;
      seg[o] = ex.seg[s];
      if (cls && ex.classId[s] != 0)
        if (auto k = indexOf.find(ex.classId[s]); k != indexOf.end()) cls[o] = k->second;
      const float gx = ex.centre[2 * s], gy = ex.centre[2 * s + 1];
      if (std::isnan(gx)) continue;
      float dx = gx - float(sx), dy = gy - float(sy);
      if (a.transpose) std::swap(dx, dy);
      if (a.flipX) dx = -dx;
      if (a.flipY) dy = -dy;
      off[o] = dx / float(imageWidth);
      off[plane + o] = dy / float(imageHeight);
      mask[o] = true;
    }
  return t;
}

}  // namespace prolit::lit
