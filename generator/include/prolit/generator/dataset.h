#pragma once
// Native dataset generation (docs/dataset-format.md): frames of a scenario written as
//   DIR/dataset.json                  identity (format version, scenario hash, seed, frame count, rig, classes)
//   DIR/scenario.json                 copy of the scenario file
//   DIR/frames/NNNNNN/                one light-field frame (docs/output-format.md) + checksums.sha256
//   DIR/manifests/shard-IIIII-of-KKKKK.json   per shard: its frames and the sha256 of their checksums.sha256
//   DIR/manifest.json                 every frame, assembled once all shards of a run have finished
// Frame k is a pure function of (scenario, seed, k), so any sharding and thread count give
// byte-identical frames. Every frame folder appears atomically (written under a hidden name and
// renamed), so a kill at any moment loses at most the frames in flight; --resume skips complete
// frames and removes leftovers of interrupted ones.
#include <prolit/generator/scenario.h>
#include <prolit/io/image_io.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace prolit {

struct ShardSpec {
  int index = 0;
  int count = 1;
};

/// Frames [begin, end) of shard `index` of `count`: contiguous, disjoint, covering [0, frames).
struct FrameRange {
  int64_t begin = 0, end = 0;
};
FrameRange shardFrames(int64_t frames, const ShardSpec& shard);

/// Shard from the command line or, where a value is not given, from the environment: the index is
/// SLURM_ARRAY_TASK_ID itself (so any subset of tasks can be rerun), the count --shard-count, else
/// the one count of the shard manifests already in `datasetDir`, else SLURM_ARRAY_TASK_COUNT when
/// the array is exactly 0..N-1; JOB_COMPLETION_INDEX (Kubernetes Indexed Job; the count must then
/// be given). Throws prolit::Error when impossible.
ShardSpec resolveShard(std::optional<int> index, std::optional<int> count, const std::string& datasetDir = "");

/// Most frames one shard may hold (at 1 light field per second, three years of one process).
inline constexpr int64_t kMaxFramesPerShard = 100'000'000;

struct GenerateOptions {
  std::string scenarioPath;
  std::string out;
  int64_t frames = 0;
  uint64_t seed = 0;
  ShardSpec shard;
  bool resume = false;
  int threads = 0;
  bool exr = false;
  bool labelsAllViews = false;  ///< labels for all 25 views (BOP/COCO/NDDS export every view), not just the centre
  /// zlib level of the frames' PNGs (FrameWriteOptions::pngLevel). Part of the dataset's identity
  /// (the bytes differ), so shards and --resume must use the same level.
  int pngLevel = io::kDefaultPngLevel;
  /// Called after every frame with (done, total in this shard); for progress display.
  std::function<void(int64_t done, int64_t total, double seconds)> progress;
};

struct GenerateReport {
  int64_t rendered = 0, skipped = 0;  ///< skipped: already complete (--resume)
  /// Sequences first sampled in this run that needed redraws to frame every labelled object, and
  /// the draws rejected for them (FrameSample::redraws).
  int64_t redrawnSequences = 0, rejectedDraws = 0;
  double seconds = 0.0, renderSeconds = 0.0, writeSeconds = 0.0;
  bool manifestWritten = false;  ///< this run assembled DIR/manifest.json (all shards done)
};

/// Generates the shard's frames. Throws prolit::Error (naming the frame and the file) on the first
/// failure; frames finished before it stay on disk and count for --resume.
GenerateReport generateDataset(const GenerateOptions& options);

/// Writes DIR/manifest.json if every shard manifest of some shard count is present; returns
/// whether it did. Deterministic: the same frames give the same bytes whoever assembles it.
bool assembleManifest(const std::string& dir);

/// Joins datasets generated into separate folders (same dataset.json) into `out` (hard links where
/// possible, else copies) and writes its manifest. Throws if they differ or frames overlap.
void mergeDatasets(const std::string& out, const std::vector<std::string>& inputs);

struct ValidationProblem {
  int64_t frame = -1;  ///< -1 = dataset level
  std::string what;
};

/// Checks a native dataset: dataset.json and manifest, every frame present and complete, checksums,
/// images decode with the rig's size, labels consistent with each other and with frame.json
/// (instance vs class vs segmentation, projected centres inside masks, poses projecting the model
/// onto its mask). Returns the problems (empty = valid).
std::vector<ValidationProblem> validateDataset(const std::string& dir);

}  // namespace prolit
