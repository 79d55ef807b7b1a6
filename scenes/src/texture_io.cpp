#include <prolit/core/color.h>
#include <prolit/core/error.h>
#include <prolit/scenes/import.h>

#include <prolit/io/image_io.h>

#include <cmath>
#include <filesystem>
#include <vector>

namespace prolit {

TextureData loadTexture(const std::string& path, bool srgb) {
  if (!std::filesystem::exists(path)) fail(path, "image file not found");
  // OIIO (inside prolit::io) converts integer formats to [0, 1] floats; row 0 is the top row as stored.
  io::Image<float> img = io::readImage<float>(path);
  const int channels = img.channels;
  const std::vector<float>& pixels = img.pixels;
  struct {
    int width, height;
  } spec{img.width, img.height};

  // Float formats (EXR, HDR) hold linear values by convention; integer formats are display
  // encoded and only decoded when the caller says they are sRGB (colour, not data, textures).
  const bool decode = srgb && !img.storedAsFloat;
  TextureData tex;
  tex.source = path;
  tex.width = spec.width;
  tex.height = spec.height;
  tex.rgb.resize(size_t(spec.width) * spec.height * 3);
  const size_t pixelCount = size_t(spec.width) * spec.height;
  for (size_t i = 0; i < pixelCount; ++i) {
    for (int c = 0; c < 3; ++c) {
      // Grey (and grey + alpha) replicates channel 0; alpha and extra channels are dropped.
      const float v = pixels[i * channels + (channels >= 3 ? c : 0)];
      if (!std::isfinite(v))
        fail(path, "pixel ({}, {}) channel {} is NaN/Inf", i % spec.width, i / spec.width, channels >= 3 ? c : 0);
      tex.rgb[i * 3 + c] = decode ? linearFromSrgb(v) : v;
    }
  }
  return tex;
}

}  // namespace prolit
