#pragma once
// What a camera does to the light after it arrives: lens (vignetting, blur), exposure, sensor noise,
// white balance, tone curve, 8-bit quantisation and JPEG. Applied to rendered light fields so that
// no property of the renderer's own images (its noise level, its perfectly sharp edges, its one tone
// curve) is a label a network can learn (docs/transfer.md), and by `prolit train` to augment the
// light fields it reads, with the same code.
//
// A light-field array is one camera model: the optics and the processing are shared by every view
// (same blur, vignetting, exposure, white balance, tone curve, JPEG quality), the noise is drawn
// independently per view, pixel and channel, as separate sensors draw it.
//
// Pixels: per view width*height*3 floats, linear RGB, row-major, top row first; 1 is the 8-bit
// writer's white. The result is again linear RGB, but quantised: every value is
// linearFromSrgb(code / 255) of the camera's 8-bit code, so encodeSrgb8 (the PNG writer) gives back
// exactly the camera's bytes and a linear EXR holds the same image.
//
// Determinism: the noise of view v is a pure function of (noiseKey, v, pixel); the result does
// not depend on the number of threads (rows and views are independent work items).
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace prolit {

struct CameraSensor {
  double exposureEv = 0.0;  ///< the radiance is scaled by 2^exposureEv before the sensor
  /// Relative light lost at the image corner by the lens: gain 1 - vignetting * (r / r_corner)^2,
  /// r measured from the image centre; [0, 1).
  double vignetting = 0.0;
  double blurSigmaPx = 0.0;  ///< standard deviation (px) of the lens's Gaussian point spread; 0 = none
  /// Photon (shot) noise: variance shotNoise * x for a signal x (a sensor whose full well holds
  /// 1 / shotNoise electrons at white), Gaussian approximation of Poisson.
  double shotNoise = 0.0;
  double readNoise = 0.0;  ///< standard deviation of the signal-independent noise (read, dark current)
  /// Gains of red, green, blue after the noise: an imperfect white balance (1, 1, 1 = exact).
  double whiteBalance[3] = {1.0, 1.0, 1.0};
  /// Tone curve from clipped linear [0, 1] to the 8-bit code: 0 = the sRGB curve, otherwise
  /// code = 255 * x^(1/gamma).
  double gamma = 0.0;
  int jpegQuality = 0;  ///< 1-100: each view saved as JPEG at this quality (4:2:0); 0 = no JPEG

  /// No change other than the 8-bit quantisation every PNG frame already has.
  bool isIdentity() const;
};

/// Where each value of a CameraSensor is drawn from (uniform in [min, max]; min == max is fixed), as
/// scenario files' appearance.sensor and `prolit train`'s sensor augmentation give them. The
/// defaults draw the identity.
struct CameraSensorRanges {
  struct Span {
    double min = 0.0, max = 0.0;
  };
  double probability = 1.0;  ///< of a draw being a sensor at all (else the identity)
  Span exposureEv, vignetting, blurSigmaPx, shotNoise, readNoise;
  Span whiteBalance{1.0, 1.0};   ///< red and blue gains, drawn apart; green stays 1
  double srgbProbability = 1.0;  ///< of the sRGB curve; otherwise gamma drawn from `gamma`
  Span gamma{2.2, 2.2};
  double jpegProbability = 0.0;
  int jpegQualityMin = 90, jpegQualityMax = 90;
};

/// One draw: calls `uniform` (values in [0, 1)) exactly kCameraSensorDraws times in a fixed order,
/// whatever comes up, so that one range's change never shifts the others' values. Unset when the
/// draw is the identity (probability not met, or every range at its identity value).
inline constexpr int kCameraSensorDraws = 12;
std::optional<CameraSensor> drawCameraSensor(const CameraSensorRanges& ranges, const std::function<double()>& uniform);

/// The record of a draw (frame.json sample.appearance.sensor, train.json): null for none, else
/// exposure_ev, vignetting, blur_sigma_px, shot_noise, read_noise, white_balance [r, g, b], tone
/// ("srgb" or "gamma"), gamma (null for sRGB), jpeg_quality (null for none).
nlohmann::json cameraSensorRecord(const std::optional<CameraSensor>& sensor);
/// The ranges as JSON with the scenario format's keys (train.json records its augmentation so).
nlohmann::json cameraSensorRangesRecord(const CameraSensorRanges& ranges);

/// Throws prolit::Error naming `where` for a value outside its documented range (NaN and
/// infinities included): exposure outside [-16, 16] EV, vignetting outside [0, 1), blur outside
/// [0, 16] px, noise outside [0, 1], white-balance gains outside [0.05, 20], gamma outside
/// {0} u [0.2, 10], JPEG quality outside {0} u [1, 100].
void validateCameraSensor(const CameraSensor& sensor, const std::string& where);

/// Applies `sensor` to every view in place (validateCameraSensor first, naming "camera sensor").
/// All views must hold width*height*3 values. Uses the calling thread and TBB's workers.
void applyCameraSensor(std::vector<std::vector<float>>& views, int width, int height, const CameraSensor& sensor, uint64_t noiseKey);
/// The same on 8-bit sRGB views (as PNG frames hold them): each code decoded to linear, the sensor
/// applied, the camera's codes written back. Same key, same pixels: the float overload's output
/// encodes to exactly these codes.
void applyCameraSensor(std::vector<std::vector<uint8_t>>& views, int width, int height, const CameraSensor& sensor, uint64_t noiseKey);

}  // namespace prolit
