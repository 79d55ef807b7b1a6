#pragma once
// Writes one rendered light-field frame to a folder (layout in docs/output-format.md):
//   view_r{row}_c{col}.png         8-bit sRGB, one per view (optionally .exr, linear float RGB)
//   labels/<view>_depth.exr        z-depth of the first surface incl. glass (float metres, inf = none)
//   labels/<view>_depth_opaque.exr z-depth of the first opaque surface
//   labels/<view>_instance.png     16-bit instance id (0 = background)
//   labels/<view>_class.png        16-bit class id
//   labels/<view>_normal.exr       camera-frame (OpenCV) unit normal, 3 float channels
//   labels/<view>_segmentation.png 8-bit: 0 background, 1 transparent, 2 boundary
//   frame.json                     cameras, object poses, 2D centres/boxes, lights, seed, hashes
// The folder appears atomically: everything is written to a hidden sibling and renamed into
// place at the end, so an error or a kill never leaves a partial output folder. An existing
// folder is never overwritten unless `overwrite` is set and it is output of the same command.
#include <prolit/core/rig.h>
#include <prolit/io/image_io.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/scene_desc.h>

#include <nlohmann/json.hpp>

#include <string>

namespace prolit {

struct FrameWriteOptions {
  bool exr = false;        ///< also write linear EXR views
  bool overwrite = false;  ///< replace an existing output folder (only one this command wrote: io::OutputFolder)
  /// The command named in the folder's io::kOutputManifestFile, which proves prolit wrote it; "" for
  /// a frame inside a dataset, which its dataset manages (no manifest, never replaced).
  std::string command = "render";
  /// List only labelled objects (class id > 0) under "objects"; background geometry is counted in
  /// "background_objects". Environments have hundreds of background pieces nobody needs poses of.
  bool labelledObjectsOnly = false;
  nlohmann::json sample;  ///< written as frame.json "sample" when not null (scenario, seed, sampled values)
  /// Also write kChecksumFile: "sha256  relative/path" per file, sorted, coreutils format
  /// (`sha256sum -c checksums.sha256` verifies it), before the folder is renamed into place.
  bool checksums = false;
  /// zlib level of every PNG of the frame (io::writeImage): same pixels at any level. A draft
  /// frame's noise barely compresses (3.5 MB at 6, about the same at 1), and the level-6 encoder is
  /// most of the writer thread's time, which on a 2-core machine is taken from rendering.
  int pngLevel = io::kDefaultPngLevel;
};

inline constexpr const char* kChecksumFile = "checksums.sha256";

/// The frame.json document for a rendered frame.
nlohmann::json frameJson(const SceneDesc& scene, const LightFieldRig& rig, const LightFieldImage& image,
                         const RenderSettings& settings, const FrameWriteOptions& options = {});

/// Writes the frame to `outDir`. Throws prolit::Error naming the path on any I/O failure; the
/// output folder then does not exist (or is unchanged when it existed).
void writeFrame(const std::string& outDir, const SceneDesc& scene, const LightFieldRig& rig, const LightFieldImage& image,
                const RenderSettings& settings, const FrameWriteOptions& options);

/// 8-bit sRGB encoding used for PNG views (round to nearest, clamp).
uint8_t encodeSrgb8(float linear);

}  // namespace prolit
