#include <prolit/core/error.h>
#include <prolit/io/files.h>
#include <prolit/io/image_io.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <memory>
#include <random>

namespace prolit::io {
namespace {

template <typename T>
OIIO::TypeDesc typeOf() {
  if constexpr (std::is_same_v<T, uint8_t>) return OIIO::TypeDesc::UINT8;
  if constexpr (std::is_same_v<T, uint16_t>) return OIIO::TypeDesc::UINT16;
  if constexpr (std::is_same_v<T, float>) return OIIO::TypeDesc::FLOAT;
}

void write(const fs::path& path, int w, int h, int channels, OIIO::TypeDesc type, const void* data, int pngLevel = kDefaultPngLevel) {
  if (pngLevel < 0 || pngLevel > kMaxPngLevel) fail(path.string(), "PNG compression level {} outside [0, {}]", pngLevel, kMaxPngLevel);
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) fail(path.string(), "cannot create image writer: {}", OIIO::geterror());
  OIIO::ImageSpec spec(w, h, channels, type);
  if (path.extension() == ".exr") spec.attribute("compression", "zip");
  if (path.extension() == ".png") spec.attribute("png:compressionLevel", pngLevel);
  // OpenEXR output stamps the current time unless DateTime is set; empty means "write none", so
  // the same image gives the same bytes on every run.
  spec.attribute("DateTime", "");
  if (!out->open(path.string(), spec)) fail(path.string(), "cannot open for writing: {}", out->geterror());
  if (!out->write_image(type, data)) fail(path.string(), "write failed: {}", out->geterror());
  if (!out->close()) fail(path.string(), "close failed: {}", out->geterror());
}

}  // namespace

namespace {

std::unique_ptr<OIIO::ImageInput> openChecked(const fs::path& path) {
  requireRegularFile(path, "image file");
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) fail(path.string(), "cannot read image: {}", OIIO::geterror());
  // The content must be what the name says: OpenImageIO opens by content, so a JPEG named .png
  // would otherwise be read (with JPEG's losses) where a lossless PNG is promised.
  const std::string ext = path.extension().string(), format = in->format_name();
  if ((ext == ".png" && format != "png") || (ext == ".exr" && format != "openexr"))
    fail(path.string(), "is named {} but holds a {} image: refused", ext, format);
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1)
    fail(path.string(), "unsupported image shape {}x{}x{} (depth {})", spec.width, spec.height, spec.nchannels, spec.depth);
  if (int64_t(spec.width) * spec.height * spec.nchannels > kMaxImagePixels * 4)
    fail(path.string(), "image of {}x{}x{} is larger than the limit", spec.width, spec.height, spec.nchannels);
  return in;
}

}  // namespace

ImageShape readImageShape(const fs::path& path) {
  const auto in = openChecked(path);
  return {in->spec().width, in->spec().height, in->spec().nchannels, int(in->spec().format.size() * 8)};
}

template <typename T>
Image<T> readImage(const fs::path& path, int channels) {
  auto in = openChecked(path);
  const OIIO::ImageSpec& spec = in->spec();
  if (channels > 0 && spec.nchannels != channels)
    fail(path.string(), "has {} channels, expected {}", spec.nchannels, channels);
  Image<T> img;
  img.width = spec.width;
  img.height = spec.height;
  img.channels = spec.nchannels;
  img.storedAsFloat = spec.format.is_floating_point();
  img.pixels.resize(size_t(img.width) * img.height * img.channels);
  if (!in->read_image(0, 0, 0, img.channels, typeOf<T>(), img.pixels.data()))
    fail(path.string(), "cannot decode image: {}", in->geterror());
  in->close();
  return img;
}

template Image<uint8_t> readImage<uint8_t>(const fs::path&, int);
template Image<uint16_t> readImage<uint16_t>(const fs::path&, int);
template Image<float> readImage<float>(const fs::path&, int);

void writeImage(const fs::path& path, int w, int h, int c, const uint8_t* p, int pngLevel) {
  write(path, w, h, c, OIIO::TypeDesc::UINT8, p, pngLevel);
}
void writeImage(const fs::path& path, int w, int h, int c, const uint16_t* p, int pngLevel) {
  write(path, w, h, c, OIIO::TypeDesc::UINT16, p, pngLevel);
}
void writeImage(const fs::path& path, int w, int h, int c, const float* p) { write(path, w, h, c, OIIO::TypeDesc::FLOAT, p); }

void writeImageAtomic(const fs::path& path, int w, int h, int c, const uint8_t* p) {
  std::random_device rd;
  // Same extension as the target: OIIO picks the format from it.
  const fs::path tmp = path.parent_path() / fmt::format(".{}.partial-{:08x}{}", path.stem().string(), rd(), path.extension().string());
  try {
    write(tmp, w, h, c, OIIO::TypeDesc::UINT8, p);
  } catch (const Error&) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail(path.string(), "cannot rename into place: {}", ec.message());
  }
}

std::vector<uint8_t> jpegRoundTrip(const std::vector<uint8_t>& rgb, int width, int height, int quality) {
  if (quality < 1 || quality > 100) fail("JPEG", "quality {} outside [1, 100]", quality);
  if (width <= 0 || height <= 0 || int64_t(width) * height > kMaxImagePixels || rgb.size() != size_t(width) * size_t(height) * 3)
    fail("JPEG", "image of {}x{} with {} values is not an RGB image", width, height, rgb.size());
  std::vector<unsigned char> encoded;
  {
    OIIO::Filesystem::IOVecOutput sink(encoded);
    auto out = OIIO::ImageOutput::create("jpg");
    if (!out) fail("JPEG", "cannot create the JPEG writer: {}", OIIO::geterror());
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("Compression", fmt::format("jpeg:{}", quality));
    spec.attribute("jpeg:subsampling", "4:2:0");
    void* proxy = &sink;
    spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
    if (!out->open("memory.jpg", spec)) fail("JPEG", "cannot start the encoder: {}", out->geterror());
    if (!out->write_image(OIIO::TypeDesc::UINT8, rgb.data())) fail("JPEG", "encoding failed: {}", out->geterror());
    if (!out->close()) fail("JPEG", "encoding failed: {}", out->geterror());
  }
  OIIO::Filesystem::IOMemReader source(encoded.data(), encoded.size());
  void* proxy = &source;
  OIIO::ImageSpec config;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  auto in = OIIO::ImageInput::open("memory.jpg", &config);
  if (!in) fail("JPEG", "cannot decode what was encoded: {}", OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width != width || spec.height != height || spec.nchannels != 3) fail("JPEG", "decoded {}x{}x{}, not the {}x{}x3 encoded", spec.width, spec.height, spec.nchannels, width, height);
  std::vector<uint8_t> decoded(rgb.size());
  if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, decoded.data())) fail("JPEG", "decoding failed: {}", in->geterror());
  in->close();
  return decoded;
}

}  // namespace prolit::io
