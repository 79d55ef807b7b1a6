#include "commands.h"

#include <prolit/core/error.h>
#include <prolit/generator/dataset.h>
#include <prolit/generator/frame_pipeline.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/scenes/scene_json.h>

#include <prolit/io/image_io.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <unistd.h>
#include <cmath>
#include <thread>

namespace prolit::cli {
namespace {

// PSNR (dB) of an 8-bit sRGB encoding of `linear` against an 8-bit reference image file.
double psnrAgainst(const std::vector<float>& linear, int w, int h, const std::string& refPath) {
  const io::Image<uint8_t> ref = io::readImage<uint8_t>(refPath);
  if (ref.width != w || ref.height != h || ref.channels < 3)
    fail(refPath, "reference is {}x{}x{}, expected {}x{}x3", ref.width, ref.height, ref.channels, w, h);
  double se = 0.0;
  for (size_t p = 0; p < size_t(w) * h; ++p)
    for (int c = 0; c < 3; ++c) {
      const double d = double(encodeSrgb8(linear[3 * p + c])) - double(ref.pixels[p * ref.channels + c]);
      se += d * d;
    }
  const double mse = se / (double(w) * h * 3);
  return mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

struct BenchCommand {
  const CLI::App* app = nullptr;
  std::string scene;
  RenderOptions render;
  int frames = 3;
  std::string psnrRef;
  std::vector<int> psnrSpp{1, 2, 4, 8, 16, 32, 64};

  std::string scenario;
  int generateFrames = 0;
  int sequences = 0;  // --sequences N: the physics distribution over N sequences of --scenario
  int pngLevel = io::kDefaultPngLevel;  // --generate's PNG level (GenerateOptions::pngLevel)
  std::string network;  // --network ARCH: stage-1 inference and training-step timings
  std::string frontEnd = "lf";

  // End-to-end `generate` throughput (sampling, rendering, asynchronous writing with checksums)
  // against rendering the same frames without writing, in the same run; plus the projection to
  // the paper's 75,000 frames.
  void runGenerate() {
    refuseGiven(*app, renderSettingOptionNames(), "does not apply to --generate, which times `prolit generate` as it runs (edit the scenario's render block)");
    const std::string path = scenario.empty() ? defaultScenarioPath() : scenario;
    const Scenario sc = loadScenario(path);
    const unsigned threads = render.threads > 0 ? unsigned(render.threads) : std::thread::hardware_concurrency();
    double renderOnly = 0.0;
    {
      const FrameSampler sampler(sc);
      const auto t0 = std::chrono::steady_clock::now();
      FrameRenderOptions ro;
      ro.threads = render.threads;
      for (int k = 0; k < generateFrames; ++k) renderFrame(sampler, render.seed, k, ro);
      renderOnly = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    const auto dir = std::filesystem::temp_directory_path() / fmt::format("prolit_bench_generate_{}", ::getpid());
    std::filesystem::remove_all(dir);
    GenerateOptions o;
    o.scenarioPath = path;
    o.out = dir.string();
    o.frames = generateFrames;
    o.seed = render.seed;
    o.threads = render.threads;
    o.pngLevel = pngLevel;
    const GenerateReport r = generateDataset(o);
    uintmax_t bytes = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
      if (e.is_regular_file()) bytes += e.file_size();
    std::filesystem::remove_all(dir);
    const double fpsRender = generateFrames / renderOnly, fpsGenerate = generateFrames / r.seconds;
    fmt::print("scenario {}: {} frames, {} threads, PNG level {}\n", path, generateFrames, threads, pngLevel);
    fmt::print("render only (sample + BVH + 25 views + labels): {:.3f} frames/s\n", fpsRender);
    fmt::print("generate (+ PNG/EXR/JSON writing, checksums, manifest): {:.3f} frames/s  ({:.1f} MB/frame)\n", fpsGenerate,
               bytes / 1e6 / generateFrames);
    fmt::print("writing costs {:.1f}% of the render-only throughput (writer thread busy {:.2f} s of {:.2f} s)\n",
               100.0 * (1.0 - fpsGenerate / fpsRender), r.writeSeconds, r.seconds);
    fmt::print("projected 75,000 frames: {:.1f} h on this machine ({} threads), {:.1f} core-hours\n", 75000.0 / fpsGenerate / 3600.0, threads,
               75000.0 / fpsGenerate / 3600.0 * threads);
  }

  // Per environment: seconds per sample spent sampling the scene (environment build, assembly,
  // rig placement), in physics (falling sequences) and rendering (BVH build + the 25 views with
  // labels). Every frame starts a new sequence, so nothing is amortised over a sequence: the worst
  // case; in a dataset the environment and the physics are computed once per sequence.
  // Render settings given on the command line apply over the scenario's (the header line shows them).
  void runScenario() {
    const Scenario base = loadScenario(scenario);
    const RenderSettingsOverride overrides = renderOverridesGiven(*app, render);
    RenderSettings shown = base.render;
    overrides.applyTo(shown);
    const unsigned threads = render.threads > 0 ? unsigned(render.threads) : std::thread::hardware_concurrency();
    fmt::print("scenario {}: {} samples per environment, {} threads, {}x{} views of {}x{}, {} spp\n", scenario, frames, threads, base.rig.rows,
               base.rig.cols, base.rig.width, base.rig.height, shown.spp);
    fmt::print("{:<10} {:>12} {:>12} {:>12} {:>17} {:>17}\n", "env", "sampling s", "physics s", "render s", "(samp+phys)/rend",
               fmt::format("amortised/{}", base.framesPerSequence));
    for (const EnvironmentChoice& env : base.environments.choices) {
      Scenario sc = base;
      sc.environments.choices = {env};
      sc.framesPerSequence = 1;
      const FrameSampler sampler(sc);
      double sampling = 0.0, physics = 0.0, rendering = 0.0, perSequence = 0.0, perFrame = 0.0;
      for (int f = 0; f < frames; ++f) {
        FrameRenderOptions ro;
        ro.threads = render.threads;
        ro.settings = overrides;
        const RenderedFrame rendered = renderFrame(sampler, render.seed, f, ro);
        const FrameSample& sample = rendered.sample;
        const LightFieldImage& image = rendered.image;
        const double compile = rendered.compileSeconds;
        sampling += sample.samplingSeconds + sample.sequenceSeconds - sample.physics.seconds;
        physics += sample.physics.seconds;
        perSequence += sample.sequenceSeconds;
        perFrame += sample.samplingSeconds;
        rendering += image.stats.seconds + compile;  // the BVH build is the renderer's set-up
      }
      // Amortised: the sequence part (environment, motion, physics) once per framesPerSequence frames.
      const double amortised = perSequence / base.framesPerSequence + perFrame;
      fmt::print("{:<10} {:>12.4f} {:>12.4f} {:>12.4f} {:>16.1f}% {:>16.1f}%\n", env.name, sampling / frames, physics / frames, rendering / frames,
                 100.0 * (sampling + physics) / rendering, 100.0 * amortised / rendering);
    }
  }

  // Physics per sequence over `sequences` sequences of the scenario as it is (every environment
  // it draws), sampled one after another on this thread (no render): the distribution of the
  // seconds (median, p95, max), of the work that decides them (steps, contact-pair steps: the
  // same on any machine) and the slowest sequences, to reproduce.
  void runPhysics() {
    const Scenario sc = loadScenario(scenario);
    const FrameSampler sampler(sc);
    struct Row {
      int64_t sequence;
      PhysicsTally physics;
    };
    std::vector<Row> rows;
    int cut = 0;  // cut sequences (camera.cut_probability): their share after redraws
    for (int64_t q = 0; q < sequences; ++q) {
      const FrameSample sample = sampler.sample(render.seed, q * sc.framesPerSequence);
      rows.push_back({q, sample.physics});
      cut += sample.record["camera"].value("cut", false);
    }
    const auto quantile = [&](auto value, double p) {
      std::vector<double> v;
      for (const Row& r : rows) v.push_back(double(value(r)));
      std::sort(v.begin(), v.end());
      // Nearest rank: the smallest value with at least p of the sequences at or below it.
      return v[size_t(std::max(0.0, std::ceil(p * double(v.size())) - 1.0))];
    };
    int falling = 0;
    for (const Row& r : rows) falling += r.physics.drops > 0;
    fmt::print("scenario {}: seed {}, {} sequences ({} with drops), sampled one at a time without rendering\n", scenario, render.seed,
               sequences, falling);
    if (sc.camera.cutProbability > 0.0)
      fmt::print("{} of {} sequences are cut sequences (camera.cut_probability {})\n", cut, sequences, sc.camera.cutProbability);
    fmt::print("{:<22} {:>12} {:>12} {:>12} {:>12}\n", "per sequence", "mean", "median", "p95", "max");
    const auto line = [&](const char* name, auto value, const char* format) {
      double sum = 0.0;
      for (const Row& r : rows) sum += double(value(r));
      fmt::print("{:<22} {:>12} {:>12} {:>12} {:>12}\n", name, fmt::format(fmt::runtime(format), sum / double(rows.size())),
                 fmt::format(fmt::runtime(format), quantile(value, 0.5)), fmt::format(fmt::runtime(format), quantile(value, 0.95)),
                 fmt::format(fmt::runtime(format), quantile(value, 1.0)));
    };
    line("physics s", [](const Row& r) { return r.physics.seconds; }, "{:.3f}");
    line("drops", [](const Row& r) { return r.physics.drops; }, "{:.2f}");
    line("steps", [](const Row& r) { return r.physics.steps; }, "{:.0f}");
    line("contact-pair steps", [](const Row& r) { return r.physics.contactPairSteps; }, "{:.0f}");
    std::vector<Row> slowest = rows;
    std::sort(slowest.begin(), slowest.end(), [](const Row& a, const Row& b) { return a.physics.seconds > b.physics.seconds; });
    slowest.resize(std::min<size_t>(slowest.size(), 5));
    fmt::print("slowest (generate --seed {} writes sequence q as frames q*{} ...):\n", render.seed, sc.framesPerSequence);
    for (const Row& r : slowest)
      fmt::print("  sequence {:>5}: {:.3f} s, {} drops, {} steps, {} contact-pair steps\n", r.sequence, r.physics.seconds, r.physics.drops,
                 r.physics.steps, r.physics.contactPairSteps);
  }

  void run() {
    if (sequences > 0 && scenario.empty()) fail("--sequences", "needs --scenario (the physics of a scenario's sequences)");
    if (sequences > 0) {
      refuseGiven(*app, renderSettingOptionNames(), "does not apply to --sequences, which renders nothing");
      refuseGiven(*app, rigOptionNames(), "does not apply to --sequences, which renders nothing");
      refuseGiven(*app, {"scene", "--frames", "--threads", "--generate", "--png-level", "--network", "--frontend", "--psnr-ref", "--psnr-spp"},
                  "does not apply to --sequences (one thread samples the sequences one after another, nothing rendered)");
      return runPhysics();
    }
    if (generateFrames == 0) refuseGiven(*app, {"--png-level"}, "needs --generate (the other benchmarks write no files)");
    if (!network.empty()) return benchNetwork(network, frontEnd, render.width.value_or(224), render.height.value_or(224), frames, render.threads);
    if (generateFrames > 0 || !scenario.empty())
      refuseGiven(*app, rigOptionNames(), "does not apply to a scenario benchmark: the scenario samples the rig (edit its rig block)");
    if (generateFrames > 0) return runGenerate();
    if (!scenario.empty()) return runScenario();
    if (scene.empty()) scene = demoScenePath();
    SceneDesc desc = loadScene(scene);
    const LightFieldRig rig = makeRig(desc, render);
    RenderSettings settings = makeSettings(*app, render);
    CompiledScene compiled(desc, settings.threads);
    const unsigned threads = settings.threads > 0 ? unsigned(settings.threads) : std::thread::hardware_concurrency();
    fmt::print("scene {}\nrig {}x{} views of {}x{}, integrator {}, {} spp, {} threads\n", scene, rig.spec().rows, rig.spec().cols,
               rig.spec().width, rig.spec().height,
               settings.integrator == IntegratorType::Path ? "path" : "specular", settings.spp, threads);
    if (!psnrRef.empty()) return runPsnr(desc, compiled, rig, settings);

    settings.labels = true;
    const LightFieldImage warm = renderLightField(compiled, rig, settings);  // warm-up, and coverage
    size_t glass = 0;
    for (uint8_t s : warm.labels.front().segmentation) glass += s != 0;
    fmt::print("glass covers {:.1f}% of the centre view\n", 100.0 * glass / warm.labels.front().segmentation.size());
    for (bool labels : {true, false}) {
      settings.labels = labels;
      double seconds = 0.0;
      uint64_t rays = 0;
      for (int f = 0; f < frames; ++f) {
        const LightFieldImage img = renderLightField(compiled, rig, settings);
        seconds += img.stats.seconds;
        rays += img.stats.rays;
      }
      fmt::print("{:<16} {:.3f} LF frames/s  {:.1f} Mrays/s  ({:.3f} s/frame over {} frames)\n", labels ? "with labels:" : "without labels:",
                 frames / seconds, rays / seconds * 1e-6, seconds / frames, frames);
    }
  }

  // Time to quality: renders the centre view alone at increasing spp and prints time and PSNR
  // against a reference (e.g. a 1024-spp Cycles render of the same glTF scene).
  void runPsnr(const SceneDesc& desc, const CompiledScene& compiled, const LightFieldRig& rig, RenderSettings settings) {
    RigSpec one = rig.spec();
    one.rows = one.cols = 1;
    const LightFieldRig centre(one, rig.worldFromCamera());
    settings.labels = false;
    renderLightField(compiled, centre, settings);  // warm-up
    fmt::print("{:>6} {:>10} {:>10}\n", "spp", "seconds", "PSNR dB");
    for (int spp : psnrSpp) {
      settings.spp = spp;
      const LightFieldImage img = renderLightField(compiled, centre, settings);
      fmt::print("{:>6} {:>10.4f} {:>10.2f}\n", spp, img.stats.seconds, psnrAgainst(img.views[0], img.width, img.height, psnrRef));
    }
  }
};

}  // namespace

void registerBench(CLI::App& app) {
  auto cmd = std::make_shared<BenchCommand>();
  CLI::App* sub = app.add_subcommand("bench", "Measure light-field rendering throughput (LF frames/s, Mrays/s) or time to a PSNR.");
  cmd->app = sub;
  sub->add_option("scene", cmd->scene, "scene file (default: the bundled demo scene)")->check(CLI::ExistingFile);
  addRenderOptions(*sub, cmd->render);
  sub->add_option("--frames", cmd->frames, "timed frames per configuration")->check(CLI::Range(1, 10000))->capture_default_str();
  sub->add_option("--psnr-ref", cmd->psnrRef, "8-bit sRGB reference image of the centre view: print time and PSNR per spp instead")
      ->check(CLI::ExistingFile);
  sub->add_option("--psnr-spp", cmd->psnrSpp, "spp values for --psnr-ref")->capture_default_str();
  sub->add_option("--generate", cmd->generateFrames, "time `generate` end to end over N frames of --scenario (default: the bundled one) against render-only")
      ->check(CLI::Range(1, 1000000));
  sub->add_option("--png-level", cmd->pngLevel, "with --generate: zlib level of the PNGs written (as `generate --png-level`)")
      ->check(CLI::Range(0, io::kMaxPngLevel))
      ->capture_default_str();
  sub->add_option("--scenario", cmd->scenario, "time scene sampling, physics and rendering per sample for each environment of a scenario")
      ->check(CLI::ExistingFile);
  sub->add_option("--sequences", cmd->sequences,
                  "with --scenario: physics seconds and work per sequence over N sequences (median, p95, max, slowest), nothing rendered")
      ->check(CLI::Range(1, 1000000));
  sub->add_option("--network", cmd->network, "time the stage-1 network instead (lit-s, lit, lit-xs): inference per light field and training samples/s")
      ->check(CLI::IsMember({"lit-s", "lit", "lit-xs"}));
  sub->add_option("--frontend", cmd->frontEnd, "front end for --network (lf, af, 2d)")->check(CLI::IsMember({"lf", "af", "2d"}))->capture_default_str();
  sub->callback([cmd] { cmd->run(); });
}

}  // namespace prolit::cli
