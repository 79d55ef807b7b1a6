#pragma once
// The human-readable side of `prolit eval` (docs/estimator.md): the accuracy-threshold plot (the
// curve whose area is the VOCap AUC), the paper's Table II for comparison, and report.html, which
// shows report.json's numbers, that plot and the worst instances as overlay images.
// Thread safety: pure functions.
#include <prolit/estimator/pipeline.h>
#include <prolit/estimator/plot.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace prolit::lit {

/// Colour of a class's curve and overlay in the report (the pooled curve is black).
Rgb classColour(size_t classIndex);

/// Accuracy (fraction of instances with ADD-S below the threshold; undetected ones never are)
/// against the threshold from 0 to `maxThreshold` metres: one curve per class in `classes` order,
/// and the pooled one in black.
void writeAccuracyThresholdPlot(const std::filesystem::path& path, const std::vector<InstanceResult>& results,
                                const std::vector<std::string>& classes, double maxThreshold = 0.1);

/// The paper's Table II (ADD-S AUC, 0.1 m; 300 real Lytro images): rows DOPE, AAE, PMCL, LIT;
/// columns wine_cup, tall_cup, glass_jar, champagne_flute, bottle, all, seconds per object.
nlohmann::json paperTableII();

/// One of the worst instances and the overlay image that shows it (relative to report.html).
struct WorstCase {
  InstanceResult result;
  std::string image;
};

/// The `n` instances with the largest ADD-S (undetected first), ties by frame and instance id.
std::vector<InstanceResult> worstInstances(const std::vector<InstanceResult>& results, size_t n);

/// An earlier `prolit eval` report.json read strictly, for --baseline (every error names the file
/// and the key): "format" must be "prolit-eval-report", pose/all/adds_auc a number in [0, 1],
/// segmentation null or an object whose "miou" is null or in [0, 1], and "instances" an array of
/// objects with integer frame and instance_id, a string class and adds_m null (undetected) or a
/// finite number >= 0. Returns the document as read.
nlohmann::json readEvalBaseline(const std::filesystem::path& path);

/// report.json's "baseline"/"paired" block: how the pooled ADD-S AUC changed against an earlier
/// report on the same instances, with the paired cluster-bootstrap interval of that change
/// (bootstrap.h): {"adds_auc_difference", "ci95": [low, high], "instances", "clusters"}. The
/// baseline's "instances" must be the same ground truth: each of `results` is found there by frame,
/// instance id and class, and where the baseline records the instance's true position
/// ("truth_t_m") it must agree to 1e-9 m. Otherwise the block is {"why_not": reason}; a paired
/// interval between different test sets would mean nothing.
nlohmann::json pairedAucComparison(const nlohmann::json& baselineReport, const std::vector<InstanceResult>& results,
                                   const BootstrapOptions& options = {});

/// report.html from report.json's document, the plot's file name and the worst cases.
std::string reportHtml(const nlohmann::json& report, const std::string& plotImage, const std::vector<WorstCase>& worst);

}  // namespace prolit::lit
