// prolit preview: a dataset's visual index (contact sheets, EPI slices, label statistics, HTML).
#include <prolit/core/error.h>
#include <prolit/generator/contact_sheet.h>
#include <prolit/generator/preview.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

namespace prolit {
namespace {

// An 8-bit image through prolit::io with exactly `channels` channels; its size in w, h.
std::vector<uint8_t> readImageFile(const std::filesystem::path& p, int channels, int& w, int& h) {
  io::Image<uint8_t> img = io::readImage<uint8_t>(p, channels);
  w = img.width;
  h = img.height;
  return std::move(img.pixels);
}

std::string html(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return o;
}

}  // namespace

/// The glass's grain against the rest (docs/dataset-format.md "prolit preview"): the mean absolute
/// 4-neighbour Laplacian of the centre view's luma (Rec. 601 weights over the 8-bit codes) over
/// interior pixels of one segmentation class, i.e. pixels whose 3 x 3 neighbourhood has that class
/// alone (no silhouette edge counts). NaN for a class with no such pixel.
std::pair<double, double> grainOfGlassAndBackground(const std::vector<uint8_t>& rgb, const std::vector<uint8_t>& seg, int w, int h) {
  std::vector<float> luma(size_t(w) * h);
  for (size_t i = 0; i < luma.size(); ++i) luma[i] = 0.299f * rgb[3 * i] + 0.587f * rgb[3 * i + 1] + 0.114f * rgb[3 * i + 2];
  double sum[2] = {0.0, 0.0};
  int64_t count[2] = {0, 0};
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const uint8_t label = seg[i];
      if (label > 1) continue;
      bool interior = true;
      for (int dy = -1; dy <= 1 && interior; ++dy)
        for (int dx = -1; dx <= 1; ++dx) interior &= seg[i + size_t(dy * w + dx)] == label;
      if (!interior) continue;
      sum[label] += std::abs(4.0 * luma[i] - luma[i - 1] - luma[i + 1] - luma[i - size_t(w)] - luma[i + size_t(w)]);
      ++count[label];
    }
  auto mean = [&](int k) { return count[k] ? sum[k] / double(count[k]) : std::nan(""); };
  return {mean(1), mean(0)};
}

// Min, max, mean and 10 equal bins over [min, max] of a non-empty list.
struct Summary {
  double min = 0.0, max = 0.0, mean = 0.0;
  std::vector<int64_t> bins;
};
Summary summarise(const std::vector<double>& v) {
  Summary s;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  s.min = *lo;
  s.max = *hi;
  for (double x : v) s.mean += x / double(v.size());
  s.bins.assign(10, 0);
  for (double x : v) ++s.bins[size_t(std::clamp(int(s.max > s.min ? (x - s.min) / (s.max - s.min) * 10 : 0), 0, 9))];
  return s;
}

// What a network trained on the dataset sees, in numbers: where the 2D centres fall (a heat map over
// the image and the fraction per quadrant), how large the objects are (visible pixels), how far
// (metres, rig frame) and from which camera elevation (degrees).
class LabelDistribution {
  using json = nlohmann::json;

 public:
  LabelDistribution(int width, int height) : w_(width), h_(height), heat_(kBins * kBins, 0) {}
  void add(const std::optional<Vec2d>& centre, double pixels, double distance, double elevationDeg) {
    ++count_;
    pixels_.push_back(pixels);
    distance_.push_back(distance);
    if (std::isfinite(elevationDeg)) elevation_.push_back(elevationDeg);
    if (!centre) return;
    const int bx = std::clamp(int((centre->x() + 0.5) / w_ * kBins), 0, kBins - 1), by = std::clamp(int((centre->y() + 0.5) / h_ * kBins), 0, kBins - 1);
    ++heat_[size_t(by) * kBins + bx];
    ++quadrant_[(centre->x() > 0.5 * (w_ - 1) ? 1 : 0) + (centre->y() > 0.5 * (h_ - 1) ? 2 : 0)];
    ++centres_;
  }
  int64_t count() const { return count_; }
  /// Per frame: how many of its labelled objects the centre view's border cuts.
  void addCuts(int cut) {
    cutInstances_ += cut;
    cutFrames_ += cut > 0;
    ++frames_;
  }
  std::string cutSentence() const {
    return fmt::format("{} of {} instances ({} of {} frames) are cut by the centre view's border (their visible pixels touch it)",
                       cutInstances_, count_, cutFrames_, frames_);
  }
  /// HTML: per drawn appearance value and for the grain, min / mean / max and the 10 bins' counts.
  std::string appearanceTable() const {
    std::ostringstream t;
    t << "<h2>Appearance and grain</h2><table><tr><th>value</th><th>frames</th><th>min</th><th>mean</th><th>max</th><th>10 bins over [min, max]</th></tr>";
    auto row = [&](const std::string& name, const std::vector<double>& v) {
      if (v.empty()) return;
      const Summary sum = summarise(v);
      t << "<tr><td>" << html(name) << "</td><td>" << v.size() << "</td><td>" << fmt::format("{:.4g}", sum.min) << "</td><td>"
        << fmt::format("{:.4g}", sum.mean) << "</td><td>" << fmt::format("{:.4g}", sum.max) << "</td><td>" << fmt::format("{}", fmt::join(sum.bins, " "))
        << "</td></tr>";
    };
    row("grain on glass", glassGrain_);
    row("grain on background", backgroundGrain_);
    for (const auto& [key, values] : appearance_) row(key, values);
    t << "</table><p>" << appearanceFrames_ << " frames drew an appearance, " << withoutSensor_ << " of them without a camera sensor.</p>";
    return t.str();
  }
  /// Per frame: its glass and background grain, and the appearance it drew (sample.appearance).
  void addFrame(std::pair<double, double> grain, const json& appearance) {
    if (std::isfinite(grain.first)) glassGrain_.push_back(grain.first);
    if (std::isfinite(grain.second)) backgroundGrain_.push_back(grain.second);
    if (!appearance.is_object()) return;
    auto take = [&](const json& block, const char* key) {
      if (block.is_object() && block.contains(key) && block[key].is_number()) appearance_[key].push_back(block[key].get<double>());
    };
    const json render = appearance.value("render", json()), sensor = appearance.value("sensor", json());
    for (const char* key : {"spp", "glass_spp", "cache_samples"}) take(render, key);
    for (const char* key : {"exposure_ev", "vignetting", "blur_sigma_px", "shot_noise", "read_noise", "gamma", "jpeg_quality"}) take(sensor, key);
    ++appearanceFrames_;
    if (sensor.is_null()) ++withoutSensor_;
  }
  void write(const std::filesystem::path& dst) const {
    auto histogram = [](const std::vector<double>& v, const char* unit) {
      json j = {{"unit", unit}, {"count", v.size()}};
      if (v.empty()) return j;
      const Summary sum = summarise(v);
      j["min"] = sum.min;
      j["max"] = sum.max;
      j["mean"] = sum.mean;
      j["bins"] = sum.bins;  // 10 equal bins over [min, max]
      return j;
    };
    const double n = double(std::max<int64_t>(1, centres_));
    json look = {{"frames", appearanceFrames_}, {"without_sensor", withoutSensor_}};
    for (const auto& [key, values] : appearance_) look[key] = histogram(values, "");
    const json j = {{"instances", count_},
                    {"cut_by_border", {{"instances", cutInstances_}, {"frames", cutFrames_}, {"of_frames", frames_},
                                       {"definition", "visible pixels of the instance on the centre view's first or last row or column"}}},
                    {"grain", {{"glass", histogram(glassGrain_, "mean |Laplacian| of luma codes")},
                               {"background", histogram(backgroundGrain_, "mean |Laplacian| of luma codes")}}},
                    {"appearance", look},
                    {"centre_heatmap", {{"bins", kBins}, {"counts_row_major", heat_}}},
                    {"centre_quadrant_fraction", {{"top_left", quadrant_[0] / n}, {"top_right", quadrant_[1] / n},
                                                  {"bottom_left", quadrant_[2] / n}, {"bottom_right", quadrant_[3] / n}}},
                    {"visible_pixels", histogram(pixels_, "px")},
                    {"distance", histogram(distance_, "m")},
                    {"camera_elevation", histogram(elevation_, "deg")}};
    io::writeFileAtomic(dst / "distribution.json", j.dump(2) + "\n");
    // heat map: 16 x 16 cells of 14 px, white = the most frequent cell
    SheetTile t;
    constexpr int cell = 14;
    t.width = t.height = kBins * cell;
    t.rgb.assign(size_t(t.width) * t.height * 3, 0);
    const int64_t peak = std::max<int64_t>(1, *std::max_element(heat_.begin(), heat_.end()));
    for (int y = 0; y < t.height; ++y)
      for (int x = 0; x < t.width; ++x) {
        const uint8_t v = uint8_t(255 * heat_[size_t(y / cell) * kBins + x / cell] / peak);
        for (int c = 0; c < 3; ++c) t.rgb[(size_t(y) * t.width + x) * 3 + c] = c == 2 ? uint8_t(std::min(255, v + 40)) : v;
      }
    writeContactSheet((dst / "distribution.png").string(), {t}, 1);
  }

 private:
  static constexpr int kBins = 16;
  int w_, h_;
  int64_t count_ = 0, centres_ = 0, quadrant_[4] = {0, 0, 0, 0};
  int64_t cutInstances_ = 0, cutFrames_ = 0, frames_ = 0;
  std::vector<int64_t> heat_;
  std::vector<double> pixels_, distance_, elevation_;
  std::vector<double> glassGrain_, backgroundGrain_;
  std::map<std::string, std::vector<double>> appearance_;
  int64_t appearanceFrames_ = 0, withoutSensor_ = 0;
};

void writeDatasetPreview(const std::string& datasetDir, const std::string& out, int perSheet, int columns) {
  namespace fs = std::filesystem;
  using json = nlohmann::json;
  const fs::path root(datasetDir), dst(out);
  std::ifstream idf(root / "dataset.json");
  if (!idf) fail((root / "dataset.json").string(), "not a dataset folder");
  json identity;
  try {
    identity = json::parse(idf);
  } catch (const json::exception& e) {
    fail((root / "dataset.json").string(), "malformed: {}", e.what());
  }
  const int64_t frames = identity["frames"];
  const int rows = identity["rig"]["rows"], cols = identity["rig"]["cols"];
  std::error_code ec;
  fs::create_directories(dst / "epi", ec);
  if (ec) fail(out, "cannot create folder: {}", ec.message());
  std::ostringstream page;
  page << "<!doctype html><meta charset=utf-8><title>prolit dataset preview</title>"
       << "<style>body{font-family:sans-serif;background:#222;color:#ddd}td{padding:2px 8px}img{image-rendering:pixelated}</style>"
       << "<h1>" << html(root.filename().string()) << "</h1><p>" << frames << " frames, " << rows << "x" << cols << " views of "
       << identity["rig"]["width"] << "x" << identity["rig"]["height"] << ". Overlays: transparent pixels cyan, boundary red, pose axes x red, y green, z blue.</p>";
  std::vector<SheetTile> tiles;
  int sheet = 0;
  std::ostringstream table;
  table << "<table><tr><th>frame</th><th>environment</th><th>motion</th><th>objects</th><th>draws (motion, camera)</th><th>EPI (centre row)</th></tr>";
  auto flush = [&] {
    if (tiles.empty()) return;
    const std::string name = fmt::format("sheet_{:03d}.png", sheet++);
    writeContactSheet((dst / name).string(), tiles, columns);
    page << "<p><img src=\"" << name << "\"></p>";
    tiles.clear();
  };
  // The same tiles grouped by environment (env_<k>_NNN.png, k in order of first appearance), so a
  // person sees each world's range of textures and looks side by side.
  std::vector<std::string> envNames;
  std::vector<std::vector<SheetTile>> envTiles;
  std::vector<int> envSheets;
  std::ostringstream byEnvironment;
  auto flushEnvironment = [&](size_t e) {
    if (envTiles[e].empty()) return;
    const std::string name = fmt::format("env_{}_{:03d}.png", e, envSheets[e]++);
    writeContactSheet((dst / name).string(), envTiles[e], columns);
    byEnvironment << "<p>" << html(envNames[e]) << "<br><img src=\"" << name << "\"></p>";
    envTiles[e].clear();
  };
  LabelDistribution stats(identity["rig"]["width"].get<int>(), identity["rig"]["height"].get<int>());
  for (int64_t k = 0; k < frames; ++k) {
    const fs::path fd = root / "frames" / fmt::format("{:06d}", k);
    if (!fs::exists(fd / "frame.json")) {
      table << "<tr><td>" << k << "</td><td colspan=5>missing</td></tr>";
      continue;
    }
    // Through the typed reader first: it bounds every index (a tampered centre_view) and refuses
    // links to /dev/zero; the fields it does not type yet are read from its checked document.
    const io::FrameRecord record = io::readFrameRecord(fd);
    const json& fj = record.json;
    const int centre = record.rig.centreView();
    const std::string centreName = record.rig.viewName(centre);
    int w, h;
    SheetTile t;
    t.rgb = readImageFile(fd / (centreName + ".png"), 3, w, h);
    t.width = w;
    t.height = h;
    int sw, sh;
    const auto seg = readImageFile(fd / "labels" / (centreName + "_segmentation.png"), 1, sw, sh);
    if (sw != w || sh != h) fail((fd / "labels" / (centreName + "_segmentation.png")).string(), "is {}x{}, the view is {}x{}", sw, sh, w, h);
    const Mat3d K = record.rig.intrinsics(centre);
    // Poses are relative to the rig frame (the centre view's for odd row/column counts).
    const Mat4d viewFromRig = record.rig.worldFromView(centre).inverse() * record.rig.worldFromCamera();
    std::vector<PoseAxes> axes;
    std::string names;
    // Cut objects: the instance label's pixels on the centre view's border.
    const fs::path instancePath = record.labelImage(centre, "instance");
    const io::Image<uint16_t> instance = io::readImage<uint16_t>(instancePath, 1);
    if (instance.width != w || instance.height != h) fail(instancePath.string(), "is {}x{}, the view is {}x{}", instance.width, instance.height, w, h);
    std::set<int> onBorder;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (x == 0 || y == 0 || x == w - 1 || y == h - 1) onBorder.insert(instance.pixels[size_t(y) * w + x]);
    int cut = 0;
    for (const io::FrameObject& o : record.objects) cut += onBorder.count(o.instanceId) > 0;
    stats.addCuts(cut);
    const json& sampleCam = record.json.contains("sample") && record.json["sample"].contains("camera") ? record.json["sample"]["camera"] : json();
    for (const io::FrameObject& o : record.objects) {
      const std::optional<Vec2d>& c2 = o.centrePerView[size_t(centre)];
      const double elevation = sampleCam.is_object() && sampleCam.contains("elevation_deg") && sampleCam["elevation_deg"].is_number()
                                   ? sampleCam["elevation_deg"].get<double>() : std::nan("");
      stats.add(c2, double(o.visiblePixelsIn(centre)), (viewFromRig * o.cameraFromObject()).topRightCorner<3, 1>().norm(), elevation);
      PoseAxes a;
      a.cameraFromObject = viewFromRig * o.cameraFromObject();
      a.centre = o.centreObject;
      axes.push_back(a);
      names += (names.empty() ? "" : ", ") + o.name;
    }
    stats.addFrame(grainOfGlassAndBackground(t.rgb, seg, w, h), fj.contains("sample") ? fj["sample"].value("appearance", json()) : json());
    tiles.push_back(overlayLabels(std::move(t), seg, K, axes));
    {
      const json sampleEnv = fj.contains("sample") ? fj["sample"].value("environment", json()) : json();
      const std::string env = sampleEnv.is_object() && sampleEnv.value("name", json()).is_string() ? sampleEnv["name"].get<std::string>() : "(not sampled)";
      size_t e = size_t(std::find(envNames.begin(), envNames.end(), env) - envNames.begin());
      if (e == envNames.size()) {
        envNames.push_back(env);
        envTiles.emplace_back();
        envSheets.push_back(0);
      }
      envTiles[e].push_back(tiles.back());
      if (int(envTiles[e].size()) == perSheet) flushEnvironment(e);
    }
    // EPI of the centre row of views at the middle image row; 8 px per view so the slope shows.
    const int midRow = rows / 2, y = h / 2, repeat = 8;
    SheetTile epi;
    epi.width = w;
    epi.height = cols * repeat;
    epi.rgb.resize(size_t(epi.width) * epi.height * 3);
    for (int c = 0; c < cols; ++c) {
      int vw, vh;
      const std::filesystem::path viewPath = record.viewImage(midRow * cols + c);
      const auto view = readImageFile(viewPath, 3, vw, vh);
      if (vw != w || vh != h) fail(viewPath.string(), "is {}x{}, the centre view is {}x{}", vw, vh, w, h);
      for (int r = 0; r < repeat; ++r) std::copy_n(&view[size_t(y) * w * 3], size_t(w) * 3, &epi.rgb[size_t(c * repeat + r) * w * 3]);
    }
    const std::string epiName = fmt::format("epi/{:06d}.png", k);
    writeContactSheet((dst / epiName).string(), {epi}, 1);
    const json sample = fj.contains("sample") ? fj["sample"] : json::object();
    // How many draws the sequence needed until every labelled object was framed (1, 1: the first).
    std::string draws;
    if (sample.contains("draws") && sample["draws"].is_object() && sample["draws"].value("motion", json()).is_number_integer() &&
        sample["draws"].value("camera", json()).is_number_integer())
      draws = fmt::format("{}, {}", sample["draws"]["motion"].get<int>(), sample["draws"]["camera"].get<int>());
    table << "<tr><td>" << k << "</td><td>" << html(sample.contains("environment") ? sample["environment"]["name"].get<std::string>() : "")
          << "</td><td>" << html(sample.contains("motion") ? sample["motion"]["mode"].get<std::string>() : "") << "</td><td>" << html(names)
          << "</td><td>" << html(draws) << "</td><td><img src=\"" << epiName << "\"></td></tr>";
    if (int(tiles.size()) == perSheet) flush();
  }
  flush();
  for (size_t e = 0; e < envTiles.size(); ++e) flushEnvironment(e);
  stats.write(dst);
  page << "<h2>Label distribution</h2><p>2D centres of the labelled objects in the centre view (" << stats.count()
       << " instances; numbers in distribution.json: quadrant fractions, histograms of pixel size, distance and camera elevation)</p>"
       << "<p><img src=\"distribution.png\" width=448></p><p>" << stats.cutSentence() << "</p>" << stats.appearanceTable() << "<h2>By environment</h2>" << byEnvironment.str();
  table << "</table>";
  page << table.str() << "\n";
  std::ofstream index(dst / "index.html");
  index << page.str();
  index.close();
  if (!index) fail((dst / "index.html").string(), "write failed");
}

}  // namespace prolit
