#pragma once
// SHA-256 (FIPS 180-4) for dataset checksums: every frame folder carries a checksums.sha256 in
// coreutils format (`sha256sum -c` verifies it without prolit) and the manifest records the digest
// of that file. Incremental; not thread-safe per instance.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace prolit {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t size);
  void update(std::string_view s) { update(s.data(), s.size()); }
  /// Finishes and returns the lowercase hex digest; the object must not be updated afterwards.
  /// A second call returns the same digest (it used to hash the padding again and give another).
  std::string hexDigest();

 private:
  void block(const uint8_t* p);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buffer_{};
  size_t buffered_ = 0;
  std::string digest_;  ///< set by the first hexDigest
  uint64_t length_ = 0;
};

/// Hex SHA-256 of a file's bytes; throws prolit::Error naming the file if it cannot be read.
std::string sha256File(const std::string& path);

}  // namespace prolit
