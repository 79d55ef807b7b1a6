#include "export_dataset.h"

#include <prolit/io/files.h>

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace prolit::exporters {

// WebDataset: POSIX ustar shards, one sample (all files of one frame) per key; deterministic bytes.
namespace {
class TarWriter {
 public:
  explicit TarWriter(const fs::path& p) : path_(p), out_(p, std::ios::binary) {
    if (!out_) fail(p.string(), "cannot create tar file");
  }
  void add(const std::string& name, const std::string& data) {
    if (name.size() > 99) fail(path_.string(), "member name '{}' longer than 99 characters", name);
    char h[512] = {};
    std::memcpy(h, name.data(), name.size());
    std::snprintf(h + 100, 8, "%07o", 0644);
    std::snprintf(h + 108, 8, "%07o", 0);
    std::snprintf(h + 116, 8, "%07o", 0);
    std::snprintf(h + 124, 12, "%011llo", static_cast<unsigned long long>(data.size()));
    std::snprintf(h + 136, 12, "%011o", 0);
    std::memset(h + 148, ' ', 8);
    h[156] = '0';
    std::memcpy(h + 257, "ustar", 6);
    std::memcpy(h + 263, "00", 2);
    unsigned sum = 0;
    for (unsigned char c : h) sum += c;
    std::snprintf(h + 148, 8, "%06o", sum);
    h[155] = ' ';
    out_.write(h, 512);
    out_.write(data.data(), std::streamsize(data.size()));
    static const char zeros[512] = {};
    if (data.size() % 512) out_.write(zeros, std::streamsize(512 - data.size() % 512));
  }
  void close() {
    static const char zeros[1024] = {};
    out_.write(zeros, 1024);
    out_.close();
    if (!out_) fail(path_.string(), "write failed (disk full?)");
  }

 private:
  fs::path path_;
  std::ofstream out_;
};

// A 2D little-endian uint16 array as NumPy's .npy format version 1.0 (numpy/lib/format.py): magic,
// version, header length, the header dict padded with spaces to a multiple of 64 bytes, the data.
std::string npyUint16(const std::vector<uint16_t>& px, int w, int h) {
  std::string header = fmt::format("{{'descr': '<u2', 'fortran_order': False, 'shape': ({}, {}), }}", h, w);
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += char(header.size() & 0xff);
  out += char(header.size() >> 8);
  out += header;
  for (uint16_t v : px) {
    out += char(v & 0xff);
    out += char(v >> 8);
  }
  return out;
}

}  // namespace

void writeWebDataset(const ExportDataset& ds, const fs::path& out, const ExportOptions& opt) {
  fs::create_directories(out);
  for (int64_t s0 = 0; s0 < ds.frames(); s0 += opt.framesPerShard) {
    TarWriter tar(out / fmt::format("prolit-{:06d}.tar", s0 / opt.framesPerShard));
    for (int64_t k = s0; k < std::min<int64_t>(ds.frames(), s0 + opt.framesPerShard); ++k) {
      const fs::path fd = ds.frame(k).dir;
      std::vector<std::string> files;
      for (const auto& e : fs::recursive_directory_iterator(fd))
        if (e.is_regular_file()) files.push_back(fs::relative(e.path(), fd).generic_string());
      std::sort(files.begin(), files.end());
      for (const std::string& rel : files) {
        // key "NNNNNN", extension = the file's path with '/' -> '.' (labels/view_r2_c2_depth.exr -> labels.view_r2_c2_depth.exr)
        std::string ext = rel;
        std::replace(ext.begin(), ext.end(), '/', '.');
        tar.add(io::frameFolderName(k) + "." + ext, io::readFile(fd / rel));
        // webdataset's image decoders turn 16-bit PNGs into 8 bits: instance ids also go as .npy,
        // which its decoders load exactly (right after the PNG: a sample's members stay together).
        if (rel.size() > 13 && rel.ends_with("_instance.png")) {
          const io::Image<uint16_t> inst = io::readImage<uint16_t>(fd / rel, 1);
          tar.add(io::frameFolderName(k) + "." + ext.substr(0, ext.size() - 4) + ".npy", npyUint16(inst.pixels, inst.width, inst.height));
        }
      }
    }
    tar.close();
  }
}

}  // namespace prolit::exporters
