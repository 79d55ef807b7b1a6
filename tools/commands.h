#pragma once
// Subcommands of the `prolit` executable. Each registers its options on the app and runs from a
// callback; errors are prolit::Error exceptions caught in main().
#include <prolit/core/rig.h>
#include <prolit/generator/frame_pipeline.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/scene_desc.h>

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

namespace prolit::cli {

/// Options shared by `render` and `bench` that pick the integrator and place and shape the rig.
// The defaults are the `default` quality preset's (qualityPreset): a scene rendered without
// options is rendered as the bundled scenarios render (docs/rendering.md).
struct RenderOptions {
  std::string quality;  // a preset (qualityPreset) or empty
  std::string integrator = "specular";
  int spp = 2;
  int glassSpp = 0;
  int glassMaxSpp = 0;
  float glassNoise = 0.01f;
  int maxDepth = 16;
  int splitDepth = 2;
  int maxDiffuseBounces = 1 << 20;
  bool transparentShadows = false;
  std::string indirect = "cache";
  int cacheSpacing = 4, cacheSamples = 128;
  std::string textureFilter = "cone";
  std::string viewSharing = "on";
  int threads = 0;
  uint64_t seed = 0;
  int boundaryWidth = 2;
  std::string camera;
  std::optional<int> width, height;
  std::optional<double> baseline, focusDistance, hfovDeg;
  std::vector<double> lookAt;  // eye xyz, target xyz
  std::optional<double> azimuthDeg, elevationDeg, distance;
  std::vector<double> target;
};

void addRenderOptions(CLI::App& app, RenderOptions& o);
/// Applies rig overrides and picks the rig pose; throws prolit::Error when no pose is defined.
LightFieldRig makeRig(SceneDesc& scene, const RenderOptions& o);
/// The settings of a scene render: the options, over the --quality preset when one is given; refuses
/// cache options without the cache (prolit::Error naming "command line").
RenderSettings makeSettings(const CLI::App& app, const RenderOptions& o);
/// The render settings given explicitly on `app`'s command line, to apply over a scenario's.
RenderSettingsOverride renderOverridesGiven(const CLI::App& app, const RenderOptions& o);
/// Throws prolit::Error ("command line: NAME WHY") for the first of `options` given on `app`:
/// an option that cannot apply is refused, never ignored.
void refuseGiven(const CLI::App& app, const std::vector<std::string>& options, const std::string& why);
/// addRenderOptions' rig options (--width ... --target) and render-setting options (--integrator ...).
const std::vector<std::string>& rigOptionNames();
const std::vector<std::string>& renderSettingOptionNames();
/// The values of `--tta off|flips|dihedral` and `--tta-votes mean|identity` (lit::TestTimeAugmentation
/// and lit::TtaVotes, estimator/net/model.h), parsed by the estimator's own functions.
struct TtaOptionValues {
  std::string tta = "off", votes = "mean";
};
/// Adds both options to `sub`; `scope` prefixes the help ("with a network stage 1: " where the
/// oracle refuses them).
void addTtaOptions(CLI::App* sub, TtaOptionValues& values, const std::string& scope = "");
/// Refuses --tta-votes given on `app` with --tta off (one pass has nothing to average; an option
/// that cannot apply is refused, never ignored).
void refuseTtaVotesWithoutTta(const CLI::App& app, const TtaOptionValues& values);
/// A file or folder of the bundled data, by its path relative to the data folder (the source tree's
/// layout: scenes/..., assets/...). Looked up in $PROLIT_DATA_DIR when set, else next to the
/// executable (PREFIX/share/prolit after `cmake --install`), else in the source tree of a build
/// tree. Throws prolit::Error naming where it looked (tools/data_paths.cpp).
std::string dataPath(const std::string& relative);
/// The bundled demo scene (scenes/demo/wine_cup.json).
std::string demoScenePath();
/// The bundled ProLIT scenario (scenes/scenarios/prolit.json).
std::string defaultScenarioPath();
/// The bundled LIT-S model folder (assets/models/lit-s).
std::string bundledModelPath();
/// Refuses (naming `option`) a path that is or lies inside the bundled data's assets/ or scenes/
/// folder: commands never write into the data prolit ships.
void refuseBundledData(const std::filesystem::path& path, const char* option);
/// Adds to every option of `app` and its subcommands that reads numbers the checks CLI11 leaves
/// out: a floating-point value must be finite (NaN passes CLI11's ranges and would switch a check
/// off; 1e999 overflows to infinity), an unsigned one must not be negative (CLI11 wraps "-1" to
/// 2^64 - 1), and an integer one is decimal digits without leading zeros (CLI11 2.1 reads base 0:
/// "010" would be octal 8).
void checkNumbersStrictly(CLI::App& app);

/// Threads when --threads is not given: SLURM_CPUS_PER_TASK, else the cgroup CPU quota, else 0
/// (= every core).
int defaultThreads();

void registerRender(CLI::App& app);
void registerBench(CLI::App& app);
void registerAssets(CLI::App& app);
void registerDataset(CLI::App& app);
void registerEstimator(CLI::App& app);
void registerNetwork(CLI::App& app);
/// Sets torch's intra-op threads: `requested`, else defaultThreads(), else every core (torch's own
/// default in Debian's build is one thread); returns the count. A no-op without libtorch.
int torchThreads(int requested);
/// `prolit bench --network ARCH`: inference ms per 5x5 light field of width x height and training
/// samples/s (batch 8, 112 px crops), `frames` timed repetitions each, peak memory.
void benchNetwork(const std::string& arch, const std::string& frontEnd, int width, int height, int frames, int threads);

}  // namespace prolit::cli
