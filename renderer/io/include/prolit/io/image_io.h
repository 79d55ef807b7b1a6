#pragma once
// The one image read/write wrapper (OpenImageIO stays private to prolit::io). Pixels are row-major,
// interleaved, top row first. Writes are deterministic: the same pixels give the same bytes (no
// time stamp in EXR headers). Errors throw prolit::Error naming the file. Thread safe.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace prolit::io {

namespace fs = std::filesystem;

template <typename T>
struct Image {
  int width = 0, height = 0, channels = 0;
  bool storedAsFloat = false;  ///< the file holds floating-point values (EXR, HDR): linear by convention
  std::vector<T> pixels;  ///< width * height * channels values
  T at(int x, int y, int c = 0) const { return pixels[(size_t(y) * width + x) * channels + c]; }
};

/// Largest image read (pixels): a hostile header cannot make the reader allocate more.
inline constexpr int64_t kMaxImagePixels = int64_t(1) << 28;

/// Reads an image converted to T (uint8_t, uint16_t or float; integer formats are not rescaled when
/// they already are T; read as float they are scaled to [0, 1]). `channels` > 0 requires exactly that many channels.
template <typename T>
Image<T> readImage(const fs::path& path, int channels = 0);

/// Width, height and channels from the file's header alone (nothing decoded), with readImage's checks.
struct ImageShape {
  int width = 0, height = 0, channels = 0;
  int bitsPerChannel = 0;  ///< as stored: 8 or 16 for PNG, 16 or 32 for EXR
};
ImageShape readImageShape(const fs::path& path);

/// zlib level of written PNGs: 0 (stored) .. 9 (smallest). The pixels are the same at every level;
/// only the bytes and the time to write them differ. 6 is libpng's own default, what prolit wrote
/// before the level was an option.
inline constexpr int kDefaultPngLevel = 6;
inline constexpr int kMaxPngLevel = 9;

/// `pngLevel` applies to .png files (outside [0, kMaxPngLevel] it throws prolit::Error).
void writeImage(const fs::path& path, int width, int height, int channels, const uint8_t* pixels, int pngLevel = kDefaultPngLevel);
void writeImage(const fs::path& path, int width, int height, int channels, const uint16_t* pixels, int pngLevel = kDefaultPngLevel);
/// .exr files are written ZIP-compressed; float pixels.
void writeImage(const fs::path& path, int width, int height, int channels, const float* pixels);
/// writeImage through a hidden temporary sibling and a rename: readers see the old file or the new
/// one, never a partial one (a failed write leaves no file behind).
void writeImageAtomic(const fs::path& path, int width, int height, int channels, const uint8_t* pixels);

/// Compresses 8-bit RGB pixels to JPEG at `quality` (1-100, libjpeg's scale; 4:2:0 chroma
/// subsampling, as cameras write) and decodes them again, in memory: what a camera that saves JPEG
/// does to an image. Deterministic (libjpeg's integer DCT). Throws prolit::Error naming "JPEG" for
/// a quality outside 1-100, an empty or mis-sized image, or a codec failure.
std::vector<uint8_t> jpegRoundTrip(const std::vector<uint8_t>& rgb, int width, int height, int quality);

}  // namespace prolit::io
