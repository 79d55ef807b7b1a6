#pragma once
// Training examples of the stage-1 network, read from prolit frames through prolit::io, and the
// light-field-consistent augmentation of estimator-spec 3.6: one crop for all views, photometric
// jitter shared by all views, flips and a transpose that remap the view grid and the offset
// targets together, never a per-view warp (that would break the EPI geometry).
//
// Targets (spec 3.2, prolit's labels): segmentation 0 background, 1 transparent, 2 boundary from
// labels/<centre view>_segmentation.png; the centre g of a transparent pixel is the projected
// bounding-box centre (centre_2d_per_view of the centre view) of the labelled object whose
// instance id the pixel carries; pixels of unlisted instances get no centre target. The class
// target of the optional class head is, at every glass pixel (transparent or boundary) of a
// labelled object, that object's class; elsewhere there is none (the loss ignores the pixel).
// Units: pixels (OpenCV: integer u is the centre of pixel column u). Thread safety: plain data;
// the functions share no state.
#include <prolit/estimator/segmentation.h>
#include <prolit/io/frame_record.h>
#include <prolit/sensor/camera_sensor.h>

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace prolit::lit {

/// One object class a model or classifier names: the dataset's class name and id (>= 1).
struct ObjectClass {
  std::string name;
  int classId = 0;
};

/// Every labelled class of the frames, by class id. Throws prolit::Error naming the frame when one
/// id carries two names, or naming `where` when there is no labelled object.
std::vector<ObjectClass> labelledClasses(const std::vector<io::FrameRecord>& frames, const std::string& where);


/// One light field with its centre-view targets, kept as 8-bit pixels (a 5x5x224x224 example is
/// 3.8 MB). Views are row-major (k = row * cols + col).
struct LightFieldExample {
  int rows = 0, cols = 0, width = 0, height = 0;
  std::vector<uint8_t> rgb;          ///< [view][y][x][3]
  std::vector<uint8_t> seg;          ///< [y][x] label; empty for an unlabelled input
  std::vector<float> centre;         ///< [y][x][2] target centre g (px), NaN where there is none
  std::vector<uint16_t> classId;     ///< [y][x] class id of a labelled object's glass pixel, 0 elsewhere
  int views() const { return rows * cols; }
};

/// Views of a frame folder (every view image) plus, when the centre view is labelled, its targets.
/// Throws prolit::Error naming the file for a missing view, a wrong size or bad labels.
LightFieldExample readExample(const io::FrameRecord& frame, bool withTargets = true);

/// Pixel counts per segmentation class over examples.
std::array<int64_t, kSegClasses> classCounts(const std::vector<const LightFieldExample*>& examples);

/// Class weights of the cross-entropy (spec 3.3, the authors' rule): w_c = 1 / p_c with the
/// boundary count replaced by background / 50; scaled to mean 1. Throws prolit::Error when there
/// are no transparent pixels (nothing to learn).
std::array<float, kSegClasses> classWeights(const std::array<int64_t, kSegClasses>& counts);
/// The class weighting of `prolit train --class-weights`: "authors" (classWeights), "sqrt" (their
/// square roots, rescaled to mean 1: a milder balance) or "none" (all 1). Throws for another name.
std::array<float, kSegClasses> classWeights(const std::array<int64_t, kSegClasses>& counts, const std::string& rule);

/// One draw of the augmentation. `crop` is the side of the square crop (the whole image when it
/// is 0 or at least the image size).
struct Augmentation {
  int cropX = 0, cropY = 0, cropWidth = 0, cropHeight = 0;
  bool flipX = false, flipY = false, transpose = false;
  std::array<float, 3> gain{1, 1, 1};  ///< per colour channel, the same for every view
  float offset = 0.0f;                 ///< added after the gain (value / 255 units)
  /// A second camera over the views (prolit::CameraSensor, one for all views, noise per view from
  /// sensorNoiseKey), applied to the cropped views before the jitter: the network must not rely on
  /// one renderer's noise, sharpness or tone curve. Vignetting is then the crop's own.
  std::optional<CameraSensor> sensor;
  uint64_t sensorNoiseKey = 0;

  /// Draws crop position, flips, transpose (only for square rigs) and jitter, then, with
  /// `sensorRanges`, a sensor (after every other draw, so the others are what they were without).
  static Augmentation draw(const LightFieldExample& ex, int crop, bool geometric, bool photometric, std::mt19937_64& rng,
                           const CameraSensorRanges* sensorRanges = nullptr);
  /// The whole image, unchanged.
  static Augmentation identity(const LightFieldExample& ex);
};

/// The sensor augmentation `prolit train` applies unless --sensor-augment off (docs/estimator.md):
/// 80 % of light fields get a camera with exposure within +-0.5 EV, vignetting to 0.3, blur to
/// 0.8 px, shot noise to 0.003, read noise to 0.008, white-balance gains 0.9-1.1, sRGB or gamma
/// 1.8-2.6 (half each), JPEG at quality 50-95 for 30 %.
CameraSensorRanges defaultSensorAugmentation();

/// Network input [3, V, h, w] (value / 255 after jitter, clamped to [0, 1]) of one augmented
/// example: output view (r, c) pixel (x, y) is source view/pixel after the inverse flips and the
/// transpose (see the .cpp). A transpose swaps rows/cols and needs a square rig.
torch::Tensor augmentedInput(const LightFieldExample& ex, const Augmentation& a);

/// Targets of one augmented example: seg [h, w] int64, offset [2, h, w] float = (g - c) / S with
/// S = (imageWidth, imageHeight) of the model, and mask [h, w] bool (transparent pixels with a
/// centre target). Offsets are transformed with the pixels (flips negate, transpose swaps).
/// With `classes` (a class head's list), objectClass [h, w] int64 is the index k of the pixel's
/// class in it, kNoClassTarget where there is none (or the class is not in the list).
inline constexpr int64_t kNoClassTarget = -100;  ///< torch's cross-entropy ignore_index default
struct Targets {
  torch::Tensor seg, offset, mask;
  torch::Tensor objectClass;  ///< undefined without `classes`
};
Targets augmentedTargets(const LightFieldExample& ex, const Augmentation& a, int imageWidth, int imageHeight,
                         const std::vector<ObjectClass>& classes = {});

}  // namespace prolit::lit
