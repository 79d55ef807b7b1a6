#pragma once
// A scratch folder of one test (tests only): a new, empty folder under the system's temporary
// folder (TMPDIR), made by mkdtemp so that two tests, or two runs of the suite on one machine,
// never share or delete each other's files; removed with everything in it when the object goes
// (a test that fails an ASSERT still cleans up). Not copyable: one owner removes it.
// Thread safety: path() may be read from any thread; creation and removal belong to the owner.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

namespace prolit::testing {

class TempDir {
 public:
  /// `prefix`: a readable name for the folder (e.g. the test's), without '/'.
  explicit TempDir(std::string_view prefix) {
    std::string pattern = (std::filesystem::temp_directory_path() / ("prolit_" + std::string(prefix) + "_XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr) ADD_FAILURE() << "mkdtemp " << pattern << " failed";
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& child) const { return path_ / child; }

 private:
  std::filesystem::path path_;
};

}  // namespace prolit::testing
