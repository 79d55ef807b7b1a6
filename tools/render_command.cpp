#include "commands.h"

#include <prolit/core/error.h>
#include <prolit/generator/contact_sheet.h>
#include <prolit/generator/frame_pipeline.h>
#include <prolit/io/image_io.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/scenes/scene_json.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <iostream>

namespace prolit::cli {


void addRenderOptions(CLI::App& app, RenderOptions& o) {
  app.add_option("--quality", o.quality,
                 "render preset: draft (direct light, 1 spp), default (irradiance cache, 2 spp, view sharing: the bundled scenarios, "
                 "and what a scene renders with when no option is given) or high (cache, 4 spp, 32 where a pixel sees glass, view "
                 "sharing); options given with it override its values (docs/rendering.md)")
      ->check(CLI::IsMember(qualityPresetNames()));
  app.add_option("--integrator", o.integrator, "specular (dataset default: deterministic R/T splitting, direct light) or path (unbiased path tracer)")
      ->check(CLI::IsMember({"specular", "path"}))
      ->capture_default_str();
  app.add_option("--spp", o.spp, "samples per pixel (stratified)")->check(CLI::Range(1, 1 << 16))->capture_default_str();
  app.add_option("--glass-spp", o.glassSpp,
                 "samples of a pixel that sees glass (one of its samples or corner rays first hits a dielectric): max(spp, this); "
                 "0 = spp everywhere (docs/rendering.md)")
      ->check(CLI::Range(0, 1 << 16))
      ->capture_default_str();
  app.add_option("--glass-max-spp", o.glassMaxSpp,
                 "adaptive glass sampling: a glass pixel's samples double from max(spp, --glass-spp) up to this while the "
                 "standard error of its mean is above --glass-noise; 0 = off (docs/rendering.md)")
      ->check(CLI::Range(0, 1 << 16))
      ->capture_default_str();
  app.add_option("--glass-noise", o.glassNoise,
                 "adaptive glass sampling's target: standard error of a glass pixel's mean in sRGB units of [0, 1] (0.01 = 2.55 of 255)")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  app.add_option("--max-depth", o.maxDepth, "maximum scattering events per path")->check(CLI::Range(1, 1024))->capture_default_str();
  app.add_option("--max-diffuse-bounces", o.maxDiffuseBounces,
                 "path integrator and the irradiance cache's paths (N + 1 bounces with the cache): bounces continued from diffuse/glossy surfaces (Cycles' 'diffuse bounces'; default unlimited)")
      ->check(CLI::Range(0, 1 << 20));
  app.add_option("--split-depth", o.splitDepth, "specular integrator: deterministic reflection/refraction splits per sample (0-8)")
      ->check(CLI::Range(0, 8))
      ->capture_default_str();
  app.add_option("--indirect", o.indirect,
                 "specular integrator: none (direct light only) or cache (per-light-field irradiance cache: sky, area lights and "
                 "interreflections, computed once and shared by all views); with --integrator path the default is none")
      ->check(CLI::IsMember({"none", "cache"}))
      ->capture_default_str();
  app.add_option("--cache-spacing", o.cacheSpacing, "--indirect cache: centre-view pixels between irradiance records")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--cache-samples", o.cacheSamples, "--indirect cache: path-traced samples per irradiance record")
      ->check(CLI::Range(1, 65536))
      ->capture_default_str();
  app.add_option("--texture-filter", o.textureFilter,
                 "cone (mip-mapped lookups over each sample's ray-cone footprint, 1/sqrt(spp) pixel wide: no texture aliasing "
                 "at low spp) or point (full-resolution lookups at the hit, as Cycles)")
      ->check(CLI::IsMember({"cone", "point"}))
      ->capture_default_str();
  app.add_option("--view-sharing", o.viewSharing,
                 "on: a pixel whose samples all see one diffuse surface (or the sky) also averages the other views' samples "
                 "that land in it, where nothing else does (anti-aliasing by spp x views samples; docs/rendering.md)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_flag("--transparent-shadows", o.transparentShadows,
               "specular/path: shadow rays pass straight through glass, attenuated by Fresnel transmittance and absorption");
  app.add_option("--threads", o.threads, "worker threads (0 = all cores); output is identical for any count")->check(CLI::Range(0, 1024))->capture_default_str();
  app.add_option("--seed", o.seed, "frame seed: every random number derives from (seed, view, pixel, sample)")->capture_default_str();
  app.add_option("--boundary-width", o.boundaryWidth, "px: transparent pixels within this distance of the silhouette contour are 'boundary'")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  app.add_option("--camera", o.camera, "scene camera (glTF camera node name) used as the rig's centre view");
  app.add_option("--width", o.width, "per-view width in pixels (overrides the scene's rig)")->check(CLI::Range(1, 16384));
  app.add_option("--height", o.height, "per-view height in pixels")->check(CLI::Range(1, 16384));
  app.add_option("--baseline", o.baseline, "metres between adjacent views (default 0.001)")->check(CLI::NonNegativeNumber);
  app.add_option("--focus-distance", o.focusDistance, "metres; shifts principal points so this depth has zero disparity (0 = parallel)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--hfov", o.hfovDeg, "horizontal field of view in degrees")->check(CLI::Range(0.1, 179.0));
  app.add_option("--look-at", o.lookAt, "rig pose: eye x y z target x y z (world frame, metres, +y up)")->expected(6);
  app.add_option("--azimuth", o.azimuthDeg, "rig pose around --target: azimuth in degrees (0 = +z side, 90 = +x side)");
  app.add_option("--elevation", o.elevationDeg, "rig pose: elevation in degrees above the horizontal plane");
  app.add_option("--distance", o.distance, "rig pose: distance from --target in metres")->check(CLI::PositiveNumber);
  app.add_option("--target", o.target, "point the rig looks at with --azimuth/--elevation/--distance (default 0 0 0)")->expected(3);
}

LightFieldRig makeRig(SceneDesc& scene, const RenderOptions& o) {
  RigSpec& r = scene.rig;
  if (o.width) r.width = *o.width;
  if (o.height) r.height = *o.height;
  if (o.width || o.height || o.hfovDeg) {  // re-derive intrinsics from the FOV for the new size
    r.fx = r.fy = 0.0;
    r.cx = r.cy = -1.0;
  }
  if (o.hfovDeg) r.hfovDeg = *o.hfovDeg;
  if (o.baseline) r.baseline = *o.baseline;
  if (o.focusDistance) r.focusDistance = *o.focusDistance;
  r.resolve("command line");
  std::optional<Mat4d> pose = scene.rigWorldFromCamera;
  if (!o.camera.empty()) {
    pose.reset();
    for (const NamedCamera& c : scene.cameras)
      if (c.name == o.camera) pose = c.worldFromCamera;
    if (!pose) {
      std::string names;
      for (const NamedCamera& c : scene.cameras) names += (names.empty() ? "" : ", ") + c.name;
      fail(scene.source, "no camera named '{}' (cameras: {})", o.camera, names.empty() ? "none" : names);
    }
  }
  if (!o.lookAt.empty())
    pose = lookAtWorldFromCamera(Vec3d(o.lookAt[0], o.lookAt[1], o.lookAt[2]), Vec3d(o.lookAt[3], o.lookAt[4], o.lookAt[5]), Vec3d(0, 1, 0));
  if (o.azimuthDeg || o.elevationDeg || o.distance) {
    if (!o.distance) fail("command line", "--azimuth/--elevation need --distance");
    const double az = radiansFromDegrees(o.azimuthDeg.value_or(0.0)), el = radiansFromDegrees(o.elevationDeg.value_or(0.0));
    const Vec3d target = o.target.empty() ? Vec3d::Zero() : Vec3d(o.target[0], o.target[1], o.target[2]);
    const Vec3d eye = target + *o.distance * Vec3d(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
    pose = lookAtWorldFromCamera(eye, target, Vec3d(0, 1, 0));
  }
  if (!pose) {
    if (scene.cameras.empty())
      fail(scene.source, "no rig pose: the scene has no camera and no rig pose; use --look-at or --azimuth/--elevation/--distance");
    pose = scene.cameras.front().worldFromCamera;
  }
  return LightFieldRig(r, *pose);
}

RenderSettingsOverride renderOverridesGiven(const CLI::App& app, const RenderOptions& o) {
  RenderSettingsOverride r;
  if (app.count("--integrator")) r.integrator = o.integrator == "path" ? IntegratorType::Path : IntegratorType::Specular;
  if (app.count("--spp")) r.spp = o.spp;
  if (app.count("--glass-spp")) r.glassSpp = o.glassSpp;
  if (app.count("--glass-max-spp")) r.glassMaxSpp = o.glassMaxSpp;
  if (app.count("--glass-noise")) r.glassNoise = o.glassNoise;
  if (app.count("--max-depth")) r.maxDepth = o.maxDepth;
  if (app.count("--max-diffuse-bounces")) r.maxDiffuseBounces = o.maxDiffuseBounces;
  if (app.count("--split-depth")) r.splitDepth = o.splitDepth;
  if (app.count("--boundary-width")) r.boundaryWidth = o.boundaryWidth;
  if (app.count("--transparent-shadows")) r.transparentShadows = o.transparentShadows;
  if (app.count("--indirect")) {
    r.indirect = o.indirect == "cache" ? IndirectLight::Cache : IndirectLight::None;
  } else if (r.integrator == IntegratorType::Path) {
    r.indirect = IndirectLight::None;  // over a scenario's cache or a preset: the path tracer computes indirect light itself
  }
  if (app.count("--cache-spacing")) r.cacheSpacing = o.cacheSpacing;
  if (app.count("--cache-samples")) r.cacheSamples = o.cacheSamples;
  if (app.count("--texture-filter")) r.textureFilter = o.textureFilter == "point" ? TextureFilter::Point : TextureFilter::Cone;
  if (app.count("--view-sharing")) r.viewSharing = o.viewSharing == "on";
  if (r.integrator == IntegratorType::Path && r.splitDepth)  // RenderSettingsOverride::refuseInapplicable cannot tell it from a preset's
    fail("command line", "--split-depth {}", kSplitDepthNeedsSpecular);
  // The same for cache options given with a preset: only what the user gave is blamed.
  if ((r.cacheSpacing || r.cacheSamples) && r.indirect && *r.indirect != IndirectLight::Cache)
    fail("command line", "--cache-spacing/--cache-samples need the irradiance cache ({})",
         r.integrator == IntegratorType::Path ? "the path integrator has none" : "--indirect none has none");
  return o.quality.empty() ? r : r.over(qualityPreset(o.quality, "--quality"));
}

void refuseGiven(const CLI::App& app, const std::vector<std::string>& options, const std::string& why) {
  for (const std::string& name : options)
    if (app.count(name)) fail("command line", "{} {}", name, why);
}


const std::vector<std::string>& rigOptionNames() {
  static const std::vector<std::string> names{"--camera", "--width",  "--height",    "--baseline", "--focus-distance", "--hfov",
                                              "--look-at", "--azimuth", "--elevation", "--distance", "--target"};
  return names;
}

const std::vector<std::string>& renderSettingOptionNames() {
  static const std::vector<std::string> names{"--integrator",  "--spp",  "--glass-spp",  "--glass-max-spp", "--glass-noise", "--max-depth",          "--max-diffuse-bounces",
                                              "--split-depth", "--boundary-width", "--transparent-shadows",
                                              "--indirect",    "--cache-spacing", "--cache-samples",        "--texture-filter", "--view-sharing",
                                              "--quality"};
  return names;
}

RenderSettings makeSettings(const CLI::App& app, const RenderOptions& o) {
  RenderSettings s;
  s.integrator = o.integrator == "path" ? IntegratorType::Path : IntegratorType::Specular;
  s.spp = o.spp;
  s.glassSpp = o.glassSpp;
  s.glassMaxSpp = o.glassMaxSpp;
  s.glassNoise = o.glassNoise;
  s.maxDepth = o.maxDepth;
  s.splitDepth = o.splitDepth;
  s.maxDiffuseBounces = o.maxDiffuseBounces;
  s.transparentShadows = o.transparentShadows;
  // The default's cache is the specular integrator's: --integrator path alone computes its own
  // indirect light (given together, --indirect cache is refused by validateRenderSettings).
  const bool pathAlone = s.integrator == IntegratorType::Path && !app.count("--indirect");
  s.indirect = o.indirect == "cache" && !pathAlone ? IndirectLight::Cache : IndirectLight::None;
  s.cacheSpacing = o.cacheSpacing;
  s.cacheSamples = o.cacheSamples;
  s.textureFilter = o.textureFilter == "point" ? TextureFilter::Point : TextureFilter::Cone;
  s.viewSharing = o.viewSharing == "on";
  s.threads = o.threads;
  s.seed = o.seed;
  s.boundaryWidth = o.boundaryWidth;
  if (!o.quality.empty()) renderOverridesGiven(app, o).applyTo(s);  // the preset, then the options given with it
  if (s.indirect != IndirectLight::Cache)
    refuseGiven(app, {"--cache-spacing", "--cache-samples"}, "needs --indirect cache (or --quality default or high)");
  validateRenderSettings(s, "command line");
  renderOverridesGiven(app, o).refuseInapplicable(s, "command line");
  return s;
}

namespace {

struct RenderCommand {
  const CLI::App* app = nullptr;
  std::string scene;
  std::string out;
  RenderOptions render;
  bool exr = false, allLabels = false, noLabels = false, overwrite = false, centreViewOnly = false;
  std::vector<int> debugPixel;
  std::string scenario;
  int64_t frame = 0;
  int contactSheet = 0, sheetColumns = 4;
  int pngLevel = io::kDefaultPngLevel;

  // One ProLIT sample (scenario, seed, frame) with its labels. The scenario's render block decides
  // the image, except for the render settings given on the command line (--spp, --integrator, ...),
  // which apply and are recorded in frame.json (sample.render_overrides). The rig is the sampled
  // one: the rig options are refused, never ignored.
  void runScenario() {
    if (!scene.empty()) fail("command line", "give a scene file or --scenario, not both");
    if (out.empty()) fail("command line", "--out is required");
    refuseGiven(*app, rigOptionNames(), "does not apply to --scenario: the scenario samples the rig (edit its rig block)");
    refuseGiven(*app, {"--debug-pixel"}, "does not apply to --scenario (render the sample, then use its scene)");
    if (contactSheet > 0) return runContactSheet();
    refuseGiven(*app, {"--sheet-columns"}, "needs --contact-sheet");
    const FrameSampler sampler(loadScenario(scenario));
    FrameRenderOptions ro;
    ro.threads = render.threads;
    ro.settings = renderOverridesGiven(*app, render);
    ro.centreViewOnly = centreViewOnly;
    ro.labels = !noLabels;
    ro.labelsAllViews = allLabels;
    const RenderedFrame rendered = renderFrame(sampler, render.seed, frame, ro);
    const FrameSample& sample = rendered.sample;
    const LightFieldImage& image = rendered.image;
    FrameWriteOptions wo;
    wo.exr = exr;
    wo.overwrite = overwrite;
    wo.pngLevel = pngLevel;
    wo.labelledObjectsOnly = true;
    wo.sample = sample.record;
    writeFrame(out, sample.scene, sample.rig, image, sample.settings, wo);
    fmt::print("sample seed {} frame {} ({}, {}): {} views in {:.2f} s\n", render.seed, frame, sample.record["environment"]["name"].get<std::string>(),
               sample.record["motion"]["mode"].get<std::string>(), sample.rig.viewCount(), image.stats.seconds);
    fmt::print("output: {}\n", std::filesystem::absolute(out).lexically_normal().string());
  }

  // Centre views of frames frame .. frame + contactSheet - 1 with labels drawn over them.
  void runContactSheet() {
    refuseGiven(*app, {"--exr", "--labels-all-views", "--no-labels", "--centre-view-only", "--png-level"},
                "does not apply to a contact sheet (one PNG of centre views)");
    // The target is checked before anything is rendered: one PNG file, in a folder that exists.
    const std::filesystem::path target(out);
    if (std::filesystem::is_directory(target)) fail(out, "is a folder; a contact sheet's --out is a .png file");
    if (target.extension() != ".png") fail(out, "a contact sheet is written as PNG: give --out a name ending in .png");
    if (const auto parent = target.parent_path(); !parent.empty() && !std::filesystem::is_directory(parent))
      fail(out, "its folder {} does not exist", parent.string());
    if (std::filesystem::exists(std::filesystem::symlink_status(target)) && !overwrite) fail(out, "exists (use --overwrite)");
    Scenario sc = loadScenario(scenario);
    const FrameSampler sampler(sc);
    std::vector<SheetTile> tiles;
    for (int i = 0; i < contactSheet; ++i) {
      FrameRenderOptions ro;
      ro.threads = render.threads;
      ro.centreViewOnly = true;
      ro.settings = renderOverridesGiven(*app, render);
      const RenderedFrame rendered = renderFrame(sampler, render.seed, frame + i, ro);
      const FrameSample& sample = rendered.sample;
      tiles.push_back(annotatedCentreView(rendered.image, sample.rig, sample.scene));
      fmt::print("frame {}: {} {}\n", frame + i, sample.record["environment"]["name"].get<std::string>(), sample.record["motion"]["mode"].get<std::string>());
    }
    writeContactSheet(out, tiles, sheetColumns);
    fmt::print("contact sheet: {}\n", std::filesystem::absolute(out).lexically_normal().string());
  }

  void run() {
    if (!scenario.empty()) return runScenario();
    if (scene.empty()) fail("command line", "give a scene file or --scenario FILE");
    refuseGiven(*app, {"--frame", "--contact-sheet", "--sheet-columns", "--centre-view-only"}, "needs --scenario");
    SceneDesc desc = loadScene(scene);
    const LightFieldRig rig = makeRig(desc, render);
    RenderSettings settings = makeSettings(*app, render);
    if (render.seed == 0) settings.seed = desc.seed;
    settings.labels = !noLabels;
    settings.labelsAllViews = allLabels;
    CompiledScene compiled(desc, settings.threads);
    if (!debugPixel.empty()) {
      refuseGiven(*app, {"--exr", "--png-level", "--overwrite", "--labels-all-views", "--no-labels", "--out"},
                  "does not apply to --debug-pixel (it prints one sample's radiance and writes nothing)");
      const int v = debugPixel[0], x = debugPixel[1], y = debugPixel[2], s = debugPixel[3];
      if (v < 0 || v >= rig.viewCount() || x < 0 || y < 0 || x >= rig.spec().width || y >= rig.spec().height || s < 0)
        fail("--debug-pixel", "view/pixel/sample out of range");
      const Rgb L = renderSample(compiled, rig, settings, v, x, y, s);
      fmt::print("view {} pixel ({}, {}) sample {}: radiance {} {} {}\n", v, x, y, s, L.x(), L.y(), L.z());
      return;
    }
    if (out.empty()) fail("command line", "--out is required");
    const LightFieldImage image = renderLightField(compiled, rig, settings);
    FrameWriteOptions wo;
    wo.exr = exr;
    wo.overwrite = overwrite;
    wo.pngLevel = pngLevel;
    writeFrame(out, desc, rig, image, settings, wo);
    const RenderStats& st = image.stats;
    fmt::print("rendered {} views of {}x{} at {} spp in {:.2f} s ({:.1f} Mrays/s)\n", rig.viewCount(), rig.spec().width,
               rig.spec().height, settings.spp, st.seconds, st.rays / st.seconds * 1e-6);
    if (st.truncatedPaths) fmt::print("note: {} paths reached --max-depth {} and were truncated\n", st.truncatedPaths, settings.maxDepth);
    if (st.invalidSamples) fmt::print("warning: {} NaN/Inf samples were dropped\n", st.invalidSamples);
    if (st.mediumOverflows)
      fmt::print("warning: {} paths entered more than 16 nested media and were ended (black); check the scene for open or stacked "
                 "glass meshes\n",
                 st.mediumOverflows);
    fmt::print("output: {}\n", std::filesystem::absolute(out).lexically_normal().string());
  }
};

}  // namespace

void registerRender(CLI::App& app) {
  auto cmd = std::make_shared<RenderCommand>();
  CLI::App* sub = app.add_subcommand("render", "Render a scene into a light field (views + labels + frame.json).");
  cmd->app = sub;
  sub->add_option("scene", cmd->scene, "scene file: prolit JSON scene (.json) or glTF 2.0 (.gltf/.glb)")->check(CLI::ExistingFile);
  sub->add_option("--scenario", cmd->scenario, "render one ProLIT sample of a scenario file (with --seed and --frame) instead of a scene")
      ->check(CLI::ExistingFile);
  sub->add_option("--frame", cmd->frame, "scenario frame index (sample = f(scenario, seed, frame))")->check(CLI::NonNegativeNumber);
  sub->add_option("--contact-sheet", cmd->contactSheet,
                  "with --scenario: render the centre views of N frames from --frame on, with segmentation and pose axes, into the PNG --out")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--sheet-columns", cmd->sheetColumns, "contact sheet columns")->check(CLI::Range(1, 64))->capture_default_str();
  sub->add_option("--out", cmd->out, "output folder (created atomically; must not exist unless --overwrite)");
  addRenderOptions(*sub, cmd->render);
  sub->add_flag("--exr", cmd->exr, "also write linear float EXR views");
  sub->add_option("--png-level", cmd->pngLevel, "zlib level of the PNGs, 0 (stored, fastest) .. 9 (smallest); same pixels at any level")
      ->check(CLI::Range(0, io::kMaxPngLevel))
      ->capture_default_str();
  sub->add_flag("--centre-view-only", cmd->centreViewOnly,
                "with --scenario: render the sample's centre view alone (a 1x1 rig with the same camera), e.g. for a high-spp reference");
  sub->add_flag("--labels-all-views", cmd->allLabels, "write labels for every view (default: centre view only)");
  sub->add_flag("--no-labels", cmd->noLabels, "skip the label pass");
  sub->add_flag("--overwrite", cmd->overwrite, "replace an existing output folder, only one `prolit render` wrote (its prolit-output.json lists every file in it)");
  sub->add_option("--debug-pixel", cmd->debugPixel, "trace one camera sample and print its radiance: view x y sample")->expected(4);
  sub->callback([cmd] { cmd->run(); });
}

}  // namespace prolit::cli
