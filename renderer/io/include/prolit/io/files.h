#pragma once
// Whole-file reads and atomic writes. Every file prolit reads as input goes through readFile or
// requireRegularFile: special files (/dev/zero, FIFOs, sockets, directories, symlinks to them)
// would hang or exhaust memory, so only regular files are accepted. Errors throw prolit::Error
// naming the path. Thread safety: free functions without shared state.
#include <cstdint>
#include <filesystem>
#include <string>

namespace prolit::io {

namespace fs = std::filesystem;

/// Largest input file read whole (bytes): bigger ones are refused with a message, not bad_alloc.
inline constexpr uint64_t kMaxInputFileBytes = uint64_t(4) << 30;

/// Throws unless `path` names (possibly through symlinks) an existing regular file no larger than
/// `maxBytes`. `what` describes the file for the message ("mesh file", "input file").
void requireRegularFile(const fs::path& path, const char* what = "input file", uint64_t maxBytes = kMaxInputFileBytes);

/// True if `path` itself is a regular file (a symlink is not, whatever it points to): what may be part
/// of a dataset folder. Never throws.
bool isRegularFileNotLink(const fs::path& path);

/// The bytes of a regular file (requireRegularFile first).
std::string readFile(const fs::path& path, uint64_t maxBytes = kMaxInputFileBytes);

/// Writes `bytes` to `path` through a temporary sibling and a rename: readers see the old file or
/// the new one, never a partial one. The folder must exist.
void writeFileAtomic(const fs::path& path, const std::string& bytes);

/// True if `name` is safe as one path component written by prolit: 1-64 characters of
/// [A-Za-z0-9_.-], not starting with '.' (no "..", no hidden files, no separators, no NUL).
bool isSafeFileName(const std::string& name);

}  // namespace prolit::io
