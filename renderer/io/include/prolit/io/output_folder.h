#pragma once
// An output folder that appears atomically and never replaces what the user did not name.
//
//   OutputFolder out(target, overwrite, {inputDir}, "frame.json");
//   write everything under out.staging();
//   out.commit();   // the new folder takes the old one's place; the old one is removed after
//
// The constructor refuses (prolit::Error naming the folder) a target that is the file-system root,
// the working directory or one of its ancestors, equal to / inside / containing one of `inputs`, an
// existing non-folder, or an existing folder when `overwrite` is false or when it holds no `marker`
// file (then it does not look like output prolit wrote, and is left alone). Content is staged in a
// hidden sibling; commit() renames the old folder aside, the new one into place and only then removes
// the old one, so a failure at any moment leaves the old output or the new one, never neither. A
// folder that is not committed is removed by the destructor. Not thread safe (one owner).
#include <filesystem>
#include <string>
#include <vector>

namespace prolit::io {

namespace fs = std::filesystem;

class OutputFolder {
 public:
  OutputFolder(const fs::path& target, bool overwrite, const std::vector<fs::path>& inputs, std::string marker);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const fs::path& staging() const { return staging_; }
  const fs::path& target() const { return target_; }
  /// Repeats the constructor's checks (the target may have changed meanwhile), then swaps.
  void commit();

 private:
  void checkReplaceable() const;
  fs::path given_, target_, staging_;
  std::vector<fs::path> inputs_;
  std::vector<fs::path> createdParents_;  ///< deepest first
  std::string marker_;
  bool overwrite_ = false;
  bool committed_ = false;
};

/// The checks of OutputFolder's constructor alone (for outputs that are single files' folders).
void checkOutputTarget(const fs::path& target, const std::vector<fs::path>& inputs);

}  // namespace prolit::io
