#include "commands.h"

#include <prolit/core/error.h>
#include <prolit/generator/contact_sheet.h>
#include <prolit/generator/preview.h>
#include <prolit/generator/dataset.h>
#include <prolit/generator/export.h>
#include <prolit/io/image_io.h>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <unistd.h>

namespace prolit::cli {

// Threads when --threads is not given: SLURM_CPUS_PER_TASK, else the cgroup CPU quota (a
// Kubernetes CPU limit; the pool would otherwise take every core of the node), else 0 = all cores.
int defaultThreads() {
  if (const char* c = std::getenv("SLURM_CPUS_PER_TASK"); c && *c) {
    char* end = nullptr;
    const long n = std::strtol(c, &end, 10);
    if (*end != '\0' || n < 1 || n > 4096) fail("SLURM_CPUS_PER_TASK", "must be a positive integer (got '{}')", c);
    return int(n);
  }
  // The first one or two numbers of a small kernel file; empty when absent or "max".
  auto numbers = [](const char* file) {
    std::vector<double> out;
    if (std::FILE* f = std::fopen(file, "r")) {
      double a = 0, b = 0;
      const int n = std::fscanf(f, "%lf %lf", &a, &b);
      std::fclose(f);
      if (n >= 1) out.push_back(a);
      if (n >= 2) out.push_back(b);
    }
    return out;
  };
  const std::vector<double> v2 = numbers("/sys/fs/cgroup/cpu.max");  // "quota period" or "max period"
  if (v2.size() == 2 && v2[0] > 0 && v2[1] > 0) return std::max(1, int(std::ceil(v2[0] / v2[1])));
  const std::vector<double> q = numbers("/sys/fs/cgroup/cpu/cpu.cfs_quota_us"), p = numbers("/sys/fs/cgroup/cpu/cpu.cfs_period_us");
  if (q.size() == 1 && p.size() == 1 && q[0] > 0 && p[0] > 0) return std::max(1, int(std::ceil(q[0] / p[0])));  // cgroup v1
  return 0;
}

namespace {

std::string duration(double s) {
  if (!(s < 1e9)) return "?";
  const long t = long(s + 0.5);
  return t >= 3600 ? fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60) : fmt::format("{}m{:02d}s", t / 60, t % 60);
}

struct GenerateCommand {
  GenerateOptions options;
  std::string scenario;
  std::optional<int> shardIndex, shardCount;

  void run() {
    options.scenarioPath = scenario.empty() ? defaultScenarioPath() : scenario;
    options.shard = resolveShard(shardIndex, shardCount, options.out);
    if (options.threads == 0) options.threads = defaultThreads();
    const bool tty = isatty(fileno(stderr));
    auto lastLog = std::chrono::steady_clock::now();
    options.progress = [&](int64_t done, int64_t total, double seconds) {
      const double rate = done / std::max(1e-9, seconds);
      const double eta = (total - done) / std::max(1e-9, rate);
      if (tty) {
        const int width = 30, filled = int(width * done / std::max<int64_t>(1, total));
        fmt::print(stderr, "\r[{}{}] {}/{} frames  {:.2f} frames/s  ETA {}   ", std::string(size_t(filled), '#'),
                   std::string(size_t(width - filled), '.'), done, total, rate, duration(eta));
        if (done == total) fmt::print(stderr, "\n");
      } else if (std::chrono::steady_clock::now() - lastLog > std::chrono::seconds(10) || done == total) {
        lastLog = std::chrono::steady_clock::now();
        fmt::print(stderr, "prolit generate: {}/{} frames, {:.2f} frames/s, ETA {}\n", done, total, rate, duration(eta));
      }
    };
    const FrameRange range = shardFrames(options.frames, options.shard);
    fmt::print("generate: shard {} of {} = frames [{}, {}) of {}, seed {}, into {}\n", options.shard.index, options.shard.count, range.begin,
               range.end, options.frames, options.seed, options.out);
    const GenerateReport r = generateDataset(options);
    fmt::print("done: {} frames rendered, {} already complete, {:.1f} s ({:.2f} frames/s; render {:.1f} s, writing {:.1f} s overlapped)\n",
               r.rendered, r.skipped, r.seconds, r.rendered / std::max(1e-9, r.seconds), r.renderSeconds, r.writeSeconds);
    if (r.redrawnSequences > 0)
      fmt::print("{} sequences were redrawn ({} rejected draws of motion or camera, over every set of objects drawn) so that every frame holds every labelled object; "
                 "frame.json's sample.draws says why\n", r.redrawnSequences, r.rejectedDraws);
    fmt::print("{}\n", r.manifestWritten ? "manifest.json written: the dataset is complete"
                                        : "manifest.json not written yet: other shards have not finished");
  }
};

struct MergeCommand {
  std::string out;
  std::vector<std::string> inputs;
  void run() {
    mergeDatasets(out, inputs);
    fmt::print("merged {} datasets into {}\n", inputs.size(), out);
  }
};

struct ExportCommand {
  std::string dir, format, out;
  ExportOptions options;
  void run() {
    exportDataset(dir, format, out, options);
    fmt::print("exported {} as {} into {}\n", dir, format, out);
  }
};

struct PreviewCommand {
  std::string dir, out;
  int perSheet = 24, columns = 6;
  void run() {
    if (out.empty()) out = dir + "/preview";
    writeDatasetPreview(dir, out, perSheet, columns);
    fmt::print("preview: {}/index.html\n", out);
  }
};

struct ValidateCommand {
  std::string dir;
  void run() {
    const auto problems = validateDataset(dir);
    for (const ValidationProblem& p : problems) {
      if (p.frame >= 0)
        fmt::print("frame {}: {}\n", p.frame, p.what);
      else
        fmt::print("dataset: {}\n", p.what);
    }
    if (!problems.empty()) fail(dir, "{} problem(s) found", problems.size());
    fmt::print("{}: valid\n", dir);
  }
};

}  // namespace

void registerDataset(CLI::App& app) {
  auto gen = std::make_shared<GenerateCommand>();
  CLI::App* g = app.add_subcommand("generate", "Generate a dataset of light-field frames from a scenario (sharded, resumable).");
  g->add_option("--scenario", gen->scenario, "scenario file (default: the bundled scenes/scenarios/prolit.json)")->check(CLI::ExistingFile);
  g->add_option("--frames", gen->options.frames, "frames in the whole dataset")->required()->check(CLI::Range(int64_t(1), int64_t(1) << 40));
  g->add_option("--seed", gen->options.seed, "dataset seed: frame k = f(scenario, seed, k)")->capture_default_str();
  g->add_option("--out", gen->options.out, "dataset folder (shards may share it)")->required();
  g->add_option("--shard-index", gen->shardIndex, "this shard (default: SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN, JOB_COMPLETION_INDEX, or 0)");
  g->add_option("--shard-count", gen->shardCount, "number of shards (default: SLURM_ARRAY_TASK_COUNT, or 1)");
  g->add_flag("--resume", gen->options.resume, "skip complete frames, redo interrupted ones");
  g->add_option("--threads", gen->options.threads, "render threads (0 = SLURM_CPUS_PER_TASK or all cores); output is identical for any count")
      ->check(CLI::Range(0, 1024));
  g->add_flag("--exr", gen->options.exr, "also write linear EXR views");
  g->add_option("--png-level", gen->options.pngLevel,
                "zlib level of the PNGs, 0 (stored, fastest) .. 9 (smallest); same pixels at any level; part of the dataset's identity")
      ->check(CLI::Range(0, io::kMaxPngLevel))
      ->capture_default_str();
  g->add_flag("--labels-all-views", gen->options.labelsAllViews, "write labels for all views (exporters then export every view)");
  g->callback([gen] { gen->run(); });

  auto merge = std::make_shared<MergeCommand>();
  CLI::App* m = app.add_subcommand("merge", "Join shards generated into separate folders into one dataset.");
  m->add_option("out", merge->out, "merged dataset folder")->required();
  m->add_option("inputs", merge->inputs, "shard dataset folders")->required()->check(CLI::ExistingDirectory);
  m->callback([merge] { merge->run(); });

  auto exp = std::make_shared<ExportCommand>();
  CLI::App* e = app.add_subcommand("export", fmt::format("Export a dataset to {} (docs/export-formats.md).", fmt::join(exportFormats(), ", ")));
  e->add_option("dir", exp->dir, "dataset folder")->required()->check(CLI::ExistingDirectory);
  e->add_option("--format", exp->format, exportFormatHelp())->required()->check(CLI::IsMember(exportFormats()));
  e->add_option("--out", exp->out, "output folder (created atomically)")->required();
  e->add_flag("--overwrite", exp->options.overwrite, "replace an existing export folder, only one `prolit export` wrote (its prolit-output.json lists every file in it)");
  e->add_flag("--no-validate", [exp](int64_t) { exp->options.validate = false; }, "skip validating the dataset first (faster; a broken dataset may then export wrongly)");
  e->add_option("--frames-per-shard", exp->options.framesPerShard, "webdataset: frames per tar shard")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  e->add_option("--frames-per-scene", exp->options.framesPerScene, "bop: frames per scene folder")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  e->callback([exp] { exp->run(); });

  auto pre = std::make_shared<PreviewCommand>();
  CLI::App* pv = app.add_subcommand("preview", "Write contact sheets, EPI slices and an HTML index of a dataset.");
  pv->add_option("dir", pre->dir, "dataset folder")->required()->check(CLI::ExistingDirectory);
  pv->add_option("--out", pre->out, "output folder (default DIR/preview)");
  pv->add_option("--per-sheet", pre->perSheet, "frames per contact sheet")->check(CLI::Range(1, 1024))->capture_default_str();
  pv->add_option("--columns", pre->columns, "contact sheet columns")->check(CLI::Range(1, 64))->capture_default_str();
  pv->callback([pre] { pre->run(); });

  auto val = std::make_shared<ValidateCommand>();
  CLI::App* v = app.add_subcommand("validate", "Check a dataset: completeness, checksums, images, label consistency; exit 1 on problems.");
  v->add_option("dir", val->dir, "dataset folder")->required()->check(CLI::ExistingDirectory);
  v->callback([val] { val->run(); });
}

}  // namespace prolit::cli
