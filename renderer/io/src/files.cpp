#include <prolit/core/error.h>
#include <prolit/io/files.h>

#include <fmt/format.h>

#include <fstream>
#include <random>
#include <sstream>

namespace prolit::io {

void requireRegularFile(const fs::path& path, const char* what, uint64_t maxBytes) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // follows symlinks: a link to /dev/zero is not regular
  if (ec || !fs::exists(st)) fail(path.string(), "{} not found", what);
  if (fs::is_directory(st)) fail(path.string(), "{} is a directory, not a file", what);
  if (!fs::is_regular_file(st)) fail(path.string(), "{} is not a regular file (device, FIFO or socket): refused", what);
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) fail(path.string(), "cannot read the size of the {}: {}", what, ec.message());
  if (size > maxBytes) fail(path.string(), "{} is {} bytes, more than the limit of {} bytes", what, size, maxBytes);
}

std::string readFile(const fs::path& path, uint64_t maxBytes) {
  requireRegularFile(path, "input file", maxBytes);
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path.string(), "cannot read file");
  std::stringstream ss;
  ss << f.rdbuf();
  if (f.bad()) fail(path.string(), "read failed");
  return ss.str();
}

void writeFileAtomic(const fs::path& path, const std::string& bytes) {
  std::random_device rd;
  const fs::path tmp = path.parent_path() / fmt::format(".{}.partial-{:08x}", path.filename().string(), rd());
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) fail(tmp.string(), "cannot create file (folder missing or not writable?)");
    f << bytes;
    f.close();  // the last buffer is written here: check after it
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      fail(path.string(), "write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail(path.string(), "cannot rename into place: {}", ec.message());
  }
}

bool isSafeFileName(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '.') return false;
  for (const char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-' || ch == '.';
    if (!ok) return false;
  }
  return true;
}

bool isRegularFileNotLink(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(fs::symlink_status(path, ec));
}

}  // namespace prolit::io
