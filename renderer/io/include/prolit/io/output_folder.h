#pragma once
// An output folder that appears atomically and never replaces what the user did not name.
//
//   OutputFolder out(target, overwrite, {inputDir}, "segment");
//   write everything under out.staging();
//   out.commit();   // the new folder takes the old one's place; the old one is removed after
//
// The constructor refuses (prolit::Error naming the folder) a target that is the file-system root,
// the working directory or one of its ancestors, equal to / inside / containing one of `inputs`, an
// existing non-folder, or an existing folder when `overwrite` is false or when it is not output of
// the same command. Authorship is proved by content, not by a file name: commit() writes
// kOutputManifestFile (format "prolit-output", its format_version, the command, the prolit version
// and the sorted lists of every file and folder the command wrote), and a folder is replaced only if
// that file is a regular file (not a link) in exactly this format, names the same command, and the
// folder holds nothing but the files and folders it lists: a file a user added, a link or a FIFO
// inside makes the folder not ours to delete. (A listed file the user edited is replaced: contents
// are not hashed.) A staging folder has an owner file beside it (host, boot, pid, start time); the
// next run of the same output removes staging folders whose owner is certainly gone (a kill -9). A `command` of "" writes no manifest and never replaces
// anything (overwrite must be false): for folders managed by their owner, e.g. a dataset's frames.
// Content is staged in a hidden sibling; commit() renames the old folder aside, the new one into
// place and only then removes the old one, so a failure at any moment leaves the old output or the
// new one, never neither. A folder that is not committed is removed by the destructor. Not thread
// safe (one owner).
#include <filesystem>
#include <string>
#include <vector>

namespace prolit::io {

namespace fs = std::filesystem;

/// The file in every replaceable output folder that proves prolit wrote it (see OutputFolder).
inline constexpr const char* kOutputManifestFile = "prolit-output.json";
inline constexpr int kOutputManifestVersion = 1;

class OutputFolder {
 public:
  OutputFolder(const fs::path& target, bool overwrite, const std::vector<fs::path>& inputs, std::string command);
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
  std::string command_;
  bool overwrite_ = false;
  bool committed_ = false;
};

/// The checks of OutputFolder's constructor alone (for outputs that are single files' folders).
void checkOutputTarget(const fs::path& target, const std::vector<fs::path>& inputs);

/// Throws (naming `folder`) unless `folder` holds a valid kOutputManifestFile of `command` and
/// nothing it does not list: the test OutputFolder applies before replacing a folder.
void checkWrittenBy(const fs::path& folder, const std::string& command, const std::string& shownAs);

/// Throws (naming `path`) unless `path` is a JSON file of at most 64 MB whose top-level "format" is
/// `format`: the test a command applies before replacing a single report file it wrote.
void checkReportFile(const fs::path& path, const std::string& format);

}  // namespace prolit::io
