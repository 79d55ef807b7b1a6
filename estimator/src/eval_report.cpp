#include <prolit/estimator/eval_report.h>
#include <prolit/io/checked_json.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

namespace prolit::lit {

namespace {

std::string escapeHtml(const std::string& s) {
  std::string out;
  for (char c : s) switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  return out;
}

std::string hex(Rgb c) { return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]); }

std::string number(const nlohmann::json& v, int decimals) {
  return v.is_number() ? fmt::format("{:.{}f}", v.get<double>(), decimals) : std::string("&ndash;");
}

// Step curve of the accuracy against the threshold: (0, 0), then one step up at each error.
PlotSeries accuracyCurve(std::vector<double> errors, double maxThreshold, Rgb colour) {
  PlotSeries s;
  s.colour = colour;
  s.steps = true;
  const double n = double(std::max<size_t>(1, errors.size()));
  std::sort(errors.begin(), errors.end());
  s.x.push_back(0.0);
  s.y.push_back(0.0);
  size_t below = 0;
  for (double e : errors) {
    if (!(e <= maxThreshold)) break;  // infinite (undetected) and too large: never counted
    ++below;
    s.x.push_back(e);
    s.y.push_back(double(below) / n);
  }
  s.x.push_back(maxThreshold);
  s.y.push_back(double(below) / n);
  return s;
}

}  // namespace

Rgb classColour(size_t classIndex) {
  static const Rgb palette[] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189},
                                {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return palette[classIndex % (sizeof(palette) / sizeof(palette[0]))];
}

void writeAccuracyThresholdPlot(const std::filesystem::path& path, const std::vector<InstanceResult>& results,
                                const std::vector<std::string>& classes, double maxThreshold) {
  PlotPanel panel{0.0, maxThreshold, 0.0, 1.0, 5, 5, 2, 1, {}};
  std::vector<double> all;
  for (size_t c = 0; c < classes.size(); ++c) {
    std::vector<double> errors;
    for (const InstanceResult& r : results)
      if (r.className == classes[c]) errors.push_back(r.addS);
    if (!errors.empty()) panel.series.push_back(accuracyCurve(errors, maxThreshold, classColour(c)));
  }
  for (const InstanceResult& r : results) all.push_back(r.addS);
  panel.series.push_back(accuracyCurve(all, maxThreshold, {0, 0, 0}));
  writeLinePlot(path, 560, 400, {panel});
}

nlohmann::json paperTableII() {
  const std::vector<std::string> cols = {"wine_cup", "tall_cup", "glass_jar", "champagne_flute", "bottle", "all"};
  const std::vector<std::tuple<std::string, std::vector<double>, std::string>> rows = {
      {"DOPE", {0.14, 0.16, 0.21, 0.16, 0.00, 0.18}, "< 1"},
      {"AAE", {0.04, 0.15, 0.10, 0.05, 0.32, 0.08}, "< 1"},
      {"PMCL", {0.24, 0.32, 0.46, 0.28, 0.34, 0.32}, "300"},
      {"LIT", {0.38, 0.32, 0.62, 0.35, 0.44, 0.45}, "< 10"}};
  nlohmann::json t = {{"source", "Zhou et al. 2020, Table II: ADD-S AUC (max 0.1 m) on 300 real Lytro images, 442 instances"},
                      {"columns", cols}, {"rows", nlohmann::json::array()}};
  for (const auto& [method, auc, seconds] : rows) t["rows"].push_back({{"method", method}, {"adds_auc", auc}, {"seconds_per_object", seconds}});
  return t;
}

std::vector<InstanceResult> worstInstances(const std::vector<InstanceResult>& results, size_t n) {
  std::vector<InstanceResult> sorted = results;
  for (InstanceResult& r : sorted)
    if (std::isnan(r.addS)) r.addS = kMissing;  // a strict weak order needs no NaN: treat it as undetected
  std::stable_sort(sorted.begin(), sorted.end(), [](const InstanceResult& a, const InstanceResult& b) {
    if (a.addS != b.addS) return a.addS > b.addS;  // infinity (undetected) first
    return std::tie(a.frame, a.instanceId) < std::tie(b.frame, b.instanceId);
  });
  if (sorted.size() > n) sorted.resize(n);
  return sorted;
}

nlohmann::json readEvalBaseline(const std::filesystem::path& path) {
  const nlohmann::json j = io::readJsonFile(path, uint64_t(64) << 20);
  const io::Reader r{path.string()};
  if (!j.is_object() || j.value("format", nlohmann::json()) != "prolit-eval-report")
    fail(path.string(), "is not a report of `prolit eval` (its \"format\" is not \"prolit-eval-report\")");
  auto fraction = [&](const nlohmann::json& v, const std::string& key) {
    const double x = r.number(v, key);
    if (x < 0.0 || x > 1.0) fail(r.where(key), "{} is not in [0, 1]", x);
  };
  fraction(r.at(r.at(r.at(j, "pose", "pose"), "all", "pose/all"), "adds_auc", "pose/all/adds_auc"), "pose/all/adds_auc");
  if (j.contains("segmentation") && !j["segmentation"].is_null()) {
    const nlohmann::json& miou = r.at(j["segmentation"], "miou", "segmentation/miou");
    if (!miou.is_null()) fraction(miou, "segmentation/miou");
  }
  const nlohmann::json& instances = r.at(j, "instances", "instances");
  if (!instances.is_array()) fail(r.where("instances"), "expected an array");
  for (size_t k = 0; k < instances.size(); ++k) {
    const std::string at = fmt::format("instances/{}", k);
    const nlohmann::json& i = instances[k];
    r.integer(r.at(i, "frame", at + "/frame"), at + "/frame", 0, int64_t(1) << 52);
    r.integer(r.at(i, "instance_id", at + "/instance_id"), at + "/instance_id", 0, 65535);
    r.string(r.at(i, "class", at + "/class"), at + "/class");
    const nlohmann::json& adds = r.at(i, "adds_m", at + "/adds_m");
    if (!adds.is_null() && r.number(adds, at + "/adds_m") < 0.0) fail(r.where(at + "/adds_m"), "{} is negative", adds.get<double>());
  }
  return j;
}

nlohmann::json pairedAucComparison(const nlohmann::json& baselineReport, const std::vector<InstanceResult>& results, const BootstrapOptions& options) {
  auto whyNot = [](const std::string& reason) { return nlohmann::json{{"why_not", reason}}; };
  if (!baselineReport.is_object() || !baselineReport.contains("instances") || !baselineReport["instances"].is_array())
    return whyNot("the baseline lists no instances");
  const nlohmann::json& listed = baselineReport["instances"];
  if (listed.size() != results.size())
    return whyNot(fmt::format("the baseline scores {} instances, this run {}: not the same test set", listed.size(), results.size()));
  std::map<std::tuple<int64_t, int64_t, std::string>, const nlohmann::json*> byKey;
  for (const nlohmann::json& i : listed) {
    if (!i.is_object() || !i.contains("frame") || !i["frame"].is_number_integer() || !i.contains("instance_id") ||
        !i["instance_id"].is_number_integer() || !i.contains("class") || !i["class"].is_string() || !i.contains("adds_m") ||
        !(i["adds_m"].is_null() || i["adds_m"].is_number()))
      return whyNot("a baseline instance lacks frame, instance_id, class or adds_m");
    byKey[{i["frame"].get<int64_t>(), i["instance_id"].get<int64_t>(), i["class"].get<std::string>()}] = &i;
  }
  std::vector<double> now, before;
  std::vector<int64_t> clusters;
  for (const InstanceResult& r : results) {
    const auto it = byKey.find({r.frame, r.instanceId, r.className});
    if (it == byKey.end())
      return whyNot(fmt::format("frame {} instance {} ({}) is not in the baseline: not the same test set", r.frame, r.instanceId, r.className));
    const nlohmann::json& b = *it->second;
    if (b.contains("truth_t_m")) {
      const nlohmann::json& t = b["truth_t_m"];
      bool same = t.is_array() && t.size() == 3;
      for (int a = 0; same && a < 3; ++a) same = t[a].is_number() && std::abs(t[a].get<double>() - r.truth(a, 3)) <= 1e-9;
      if (!same) return whyNot(fmt::format("frame {} instance {}: the baseline's true position differs: not the same test set", r.frame, r.instanceId));
    }
    now.push_back(r.addS);
    before.push_back(b["adds_m"].is_number() ? b["adds_m"].get<double>() : kMissing);
    clusters.push_back(evaluationCluster(r.sequence, r.frame));
  }
  if (results.empty()) return whyNot("no instances");
  const BootstrapInterval ci = pairedAucDifferenceInterval(now, before, clusters, options);
  nlohmann::json block = {{"adds_auc_difference", vocapAuc(now) - vocapAuc(before)}, {"ci95", {ci.low, ci.high}}, {"instances", results.size()},
                          {"clusters", clusterCount(clusters)}};
  if (!std::isfinite(ci.low)) {
    block["ci95"] = nullptr;
    block["ci95_why_not"] = "one cluster (sequence): no spread to resample";
  }
  return block;
}

std::string reportHtml(const nlohmann::json& report, const std::string& plotImage, const std::vector<WorstCase>& worst) {
  const nlohmann::json& pose = report.at("pose");
  std::vector<std::string> classes;
  if (pose.contains("per_class"))
    for (const auto& [name, s] : pose["per_class"].items()) classes.push_back(name);
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>prolit eval report</title>\n";
  h += "<style>body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
       "td,th{border:1px solid #bbb;padding:.3em .6em;text-align:right}th:first-child,td:first-child{text-align:left}"
       "figure{display:inline-block;margin:.5em}figcaption{font-size:.85em}.swatch{display:inline-block;width:1em;height:.6em}</style>\n";
  h += "</head><body>\n<h1>prolit eval report</h1>\n";
  h += fmt::format("<p>Method <b>{}</b>, stage 1 <b>{}</b>, prolit {}. Input: <code>{}</code>.</p>\n",
                   escapeHtml(report.value("method", "")), escapeHtml(report.value("stage1", "")), escapeHtml(report.value("prolit_version", "")),
                   escapeHtml(report.contains("input") ? report["input"].dump() : ""));
  h += "<h2>Pose: ADD-S</h2>\n<table><tr><th>class</th><th>instances</th><th>estimated</th><th>ADD-S AUC</th><th>95 % interval</th><th>ADD-S &lt; 2 cm</th>"
       "<th>BOP AR<sub>VSD</sub></th><th>BOP AR<sub>MSSD</sub></th><th>BOP AR<sub>MSPD</sub></th><th>BOP AR</th><th>s / object</th></tr>\n";
  auto row = [&](const std::string& name, const nlohmann::json& s, const std::string& swatch) {
    const nlohmann::json bop = s.value("bop", nlohmann::json::object());
    const nlohmann::json ci = s.value("adds_auc_ci95", nlohmann::json());
    const std::string interval = ci.is_array() && ci.size() == 2 ? number(ci[0], 3) + " - " + number(ci[1], 3) : std::string("-");
    h += fmt::format("<tr><td>{}{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", swatch,
                     escapeHtml(name), s.value("instances", 0), s.value("estimated", 0), number(s.value("adds_auc", nlohmann::json()), 3), interval,
                     number(s.value("adds_below_2cm", nlohmann::json()), 3), number(bop.value("ar_vsd", nlohmann::json()), 3),
                     number(bop.value("ar_mssd", nlohmann::json()), 3), number(bop.value("ar_mspd", nlohmann::json()), 3),
                     number(bop.value("ar", nlohmann::json()), 3), number(s.value("seconds_per_object", nlohmann::json()), 2));
  };
  for (size_t c = 0; c < classes.size(); ++c)
    row(classes[c], pose["per_class"][classes[c]], fmt::format("<span class=\"swatch\" style=\"background:{}\"></span> ", hex(classColour(c))));
  row("all (pooled)", pose.at("all"), "<span class=\"swatch\" style=\"background:#000\"></span> ");
  h += "</table>\n";
  if (pose.contains("uncertainty") && pose["uncertainty"].is_object())
    h += fmt::format("<p>95 % intervals of the AUC: {} over {} clusters ({}; the frames of one scenario sequence share their scene, so "
                     "they are resampled together), {} resamples, seed {}.</p>\n",
                     escapeHtml(pose["uncertainty"].value("method", "")), pose["uncertainty"].value("clusters", 0),
                     escapeHtml(pose["uncertainty"].value("cluster", "")), pose["uncertainty"].value("resamples", 0),
                     pose["uncertainty"].value("seed", uint64_t(0)));
  if (report.contains("detection")) {
    const nlohmann::json& d = report["detection"];
    h += fmt::format("<p>Detection: {} estimates, {} matched to a ground-truth instance; recall {}, precision {}.</p>\n", d.value("estimates", 0),
                     d.value("matched", 0), number(d.value("recall", nlohmann::json()), 3), number(d.value("precision", nlohmann::json()), 3));
    if (d.contains("voc_ap") && d["voc_ap"].is_object())
      h += fmt::format("<p>Detection AP (PASCAL VOC, box IoU &gt; 0.5, ranked by the stage-2 score): mAP {}.</p>\n",
                       number(d["voc_ap"].value("map", nlohmann::json()), 3));
    if (d.contains("classes") && d["classes"].is_object() && d["classes"].contains("confusion") && d["classes"]["confusion"].is_object()) {
      const nlohmann::json& c = d["classes"];
      h += fmt::format("<p>Classes: {} of {} instances segmented as one object (an estimate's mask IoU &gt;= 0.5); of those, stage 1's "
                       "class right {}, after the class race {}.</p>\n",
                       c.value("segmented", 0), c.value("instances", 0), number(c.value("proposed_accuracy", nlohmann::json()), 3),
                       number(c.value("final_accuracy", nlohmann::json()), 3));
      std::set<std::string> columns;
      for (const auto& [truth, row] : c["confusion"].items())
        if (row.is_object())
          for (const auto& [est, n] : row.items()) columns.insert(est);
      std::vector<std::string> ordered(columns.begin(), columns.end());
      std::stable_partition(ordered.begin(), ordered.end(), [](const std::string& s) { return s != "none"; });  // "none" last
      h += "<table><tr><th>truth \\ estimate</th>";
      for (const std::string& col : ordered) h += "<th>" + escapeHtml(col) + "</th>";
      h += "</tr>\n";
      for (const auto& [truth, row] : c["confusion"].items()) {
        h += "<tr><td>" + escapeHtml(truth) + "</td>";
        for (const std::string& col : ordered)
          h += fmt::format("<td>{}</td>", row.is_object() && row.contains(col) && row[col].is_number() ? row[col].get<int64_t>() : int64_t(0));
        h += "</tr>\n";
      }
      h += "</table>\n";
    }
  }
  if (report.contains("segmentation") && report["segmentation"].is_object()) {
    const nlohmann::json& s = report["segmentation"];
    h += "<h2>Stage 1: segmentation</h2>\n<table><tr><th>class</th><th>IoU</th><th>accuracy</th><th>BF</th></tr>\n";
    if (s.contains("classes") && s["classes"].is_object())
      for (const auto& [name, c] : s["classes"].items())
        h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", escapeHtml(name), number(c.value("iou", nlohmann::json()), 4),
                         number(c.value("accuracy", nlohmann::json()), 4), number(c.value("bf", nlohmann::json()), 4));
    h += fmt::format("</table>\n<p>{} images: gAcc {}, mAcc {}, mIoU {}, wIoU {}, mean BF {} (threshold 0.75% of the image diagonal).</p>\n",
                     s.value("images", 0), number(s.value("gacc", nlohmann::json()), 4), number(s.value("macc", nlohmann::json()), 4),
                     number(s.value("miou", nlohmann::json()), 4), number(s.value("wiou", nlohmann::json()), 4),
                     number(s.value("mean_bf", nlohmann::json()), 4));
  }
  if (report.contains("baseline")) {
    const nlohmann::json& b = report["baseline"];
    h += fmt::format("<p>Baseline <code>{}</code>: pooled AUC {}{} (tolerance {}).</p>\n", escapeHtml(b.value("file", "")),
                     number(b.value("adds_auc", nlohmann::json()), 4),
                     b.contains("miou") ? ", mIoU " + number(b["miou"], 4) : std::string(), number(b.value("tolerance", nlohmann::json()), 3));
    const nlohmann::json p = b.value("paired", nlohmann::json::object());
    if (p.contains("adds_auc_difference") && p.contains("ci95") && p["ci95"].is_array() && p["ci95"].size() == 2)
      h += fmt::format("<p>Change of the pooled AUC against it: {}, 95 % interval {} to {} (paired cluster bootstrap over the same {} instances "
                       "in {} clusters).</p>\n",
                       number(p["adds_auc_difference"], 4), number(p["ci95"][0], 4), number(p["ci95"][1], 4), p.value("instances", 0),
                       p.value("clusters", 0));
    else if (p.contains("why_not") && p["why_not"].is_string())
      h += "<p>No paired interval against it: " + escapeHtml(p["why_not"].get<std::string>()) + ".</p>\n";
  }
  h += fmt::format("<figure><img src=\"{}\" alt=\"accuracy against ADD-S threshold\"><figcaption>Accuracy (fraction of instances with ADD-S "
                   "below the threshold) against the threshold, 0 to 0.1 m; the AUC is the area under each curve divided by 0.1 m. One "
                   "colour per class as in the table; black: all instances pooled.</figcaption></figure>\n",
                   escapeHtml(plotImage));
  const nlohmann::json paper = paperTableII();
  h += "<h2>The paper's Table II, for orientation</h2>\n<p>" + escapeHtml(paper["source"].get<std::string>()) +
       ". These are real captures after training on 75,000 synthetic light fields, so only the order of magnitude compares with a "
       "synthetic test set.</p>\n<table><tr><th>method</th>";
  for (const auto& c : paper["columns"]) h += "<th>" + escapeHtml(c.get<std::string>()) + "</th>";
  h += "<th>s / object</th></tr>\n";
  for (const auto& r : paper["rows"]) {
    h += "<tr><td>" + escapeHtml(r["method"].get<std::string>()) + "</td>";
    for (const auto& v : r["adds_auc"]) h += "<td>" + number(v, 2) + "</td>";
    h += "<td>" + escapeHtml(r["seconds_per_object"].get<std::string>()) + "</td></tr>\n";
  }
  h += "</table>\n";
  if (!worst.empty()) {
    h += "<h2>Worst instances</h2>\n<p>Centre view; green: the ground-truth pose's outline, red: the estimate's.</p>\n";
    for (const WorstCase& w : worst)
      h += fmt::format("<figure><img src=\"{}\" alt=\"frame {} instance {}\"><figcaption>frame {}, {} (instance {}): ADD-S {}, score {:.3f}</figcaption></figure>\n",
                       escapeHtml(w.image), w.result.frame, w.result.instanceId, w.result.frame, escapeHtml(w.result.className), w.result.instanceId,
                       std::isfinite(w.result.addS) ? fmt::format("{:.1f} mm", 1000 * w.result.addS) : std::string("not detected"), w.result.score);
  }
  h += "</body></html>\n";
  return h;
}

}  // namespace prolit::lit
