#include <prolit/core/error.h>
#include <prolit/io/output_folder.h>

#include <prolit/io/files.h>
#include <prolit/version.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <random>
#include <set>
#include <sstream>

namespace prolit::io {
namespace {

// Absolute, with symlinks resolved for the part that exists, so "a/../b", "./x" and a link to the
// input all compare as the folders they are.
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) r = fs::absolute(p).lexically_normal();
  // weakly_canonical keeps a trailing separator ("out/"): drop it so comparisons see components
  if (!r.has_filename() && r.has_parent_path() && r != r.root_path()) r = r.parent_path();
  return r;
}

// True if `inner` is `outer` or lies inside it (component-wise, both resolved).
bool within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i)
    if (i == inner.end() || *i != *o) return false;
  return true;
}

std::string hiddenSibling(const fs::path& target, const char* tag) {
  std::random_device rd;
  return (target.parent_path() / fmt::format(".{}.{}-{:08x}", target.filename().string(), tag, rd())).string();
}

// Every regular file under `root` (relative, generic, sorted); anything else is refused.
std::vector<std::string> listedFiles(const fs::path& root) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const fs::file_status st = e.symlink_status();
    if (fs::is_regular_file(st))
      files.push_back(e.path().lexically_relative(root).generic_string());
    else if (!fs::is_directory(st))
      fail(e.path().string(), "is not a regular file or folder (a link or special file) in an output being written");
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The staging folder's owner, in a sibling file "<staging>.owner" (outside the staging folder, whose
// content is exactly the output): this process, by pid and start time (field 22 of /proc/PID/stat,
// clock ticks since boot), so a recycled pid is not mistaken for the writer. Linux only; elsewhere
// "" (no stale staging folder is ever recognised, so none is removed).
fs::path ownerFileOf(const fs::path& staging) { return staging.string() + ".owner"; }

std::string processIdentity(long pid) {
  std::error_code ec;
  const fs::path stat = fmt::format("/proc/{}/stat", pid);
  if (!fs::is_regular_file(stat, ec)) return "";
  std::string text;
  try {
    text = readFile(stat, 1 << 16);
  } catch (const Error&) {
    return "";
  }
  const size_t close = text.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos) return "";
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  for (int k = 3; k <= 22 && rest >> field; ++k)
    if (k == 22) return fmt::format("{} {}", pid, field);
  return "";
}

// Removes hidden staging folders of `target` (".NAME.partial-XXXXXXXX") whose owner process is
// gone: what a kill -9 left. A folder without a readable owner file, a link, or one whose owner
// still runs is left alone (another prolit may be writing it now).
void removeStaleStaging(const fs::path& target) {
  std::error_code ec;
  const std::string prefix = fmt::format(".{}.partial-", target.filename().string());
  for (auto it = fs::directory_iterator(target.parent_path(), ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0 || !fs::is_directory(it->symlink_status())) continue;
    const fs::path owner = ownerFileOf(it->path());
    if (!isRegularFileNotLink(owner)) continue;
    std::string who;
    try {
      who = readFile(owner, 256);
    } catch (const Error&) {
      continue;
    }
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    long pid = 0;
    try {
      pid = std::stol(who);
    } catch (...) {
      continue;
    }
    if (pid <= 0 || processIdentity(pid) == who) continue;  // still running (or unreadable): not ours to remove
    std::error_code rm;
    fs::remove_all(it->path(), rm);
    if (!rm) fs::remove(owner, rm);
  }
}

}  // namespace

void checkWrittenBy(const fs::path& folder, const std::string& command, const std::string& shownAs) {
  using nlohmann::json;
  const fs::path manifest = folder / kOutputManifestFile;
  auto notOurs = [&](const std::string& why) {
    fail(shownAs, "is not output of `prolit {}` ({}): refusing to replace it; remove it yourself or choose another --out", command, why);
  };
  if (!isRegularFileNotLink(manifest)) notOurs(fmt::format("no {} inside", kOutputManifestFile));
  json j;
  try {
    j = json::parse(readFile(manifest, 64 << 20));
  } catch (const json::exception&) {
    notOurs(fmt::format("its {} is not JSON", kOutputManifestFile));
  }
  if (!j.is_object() || j.value("format", json()) != "prolit-output") notOurs(fmt::format("its {} is not a prolit output manifest", kOutputManifestFile));
  const json& version = j.value("format_version", json());
  if (!version.is_number_integer() || version.get<int64_t>() != kOutputManifestVersion)
    notOurs(fmt::format("its {} has format_version {}, this prolit writes {}", kOutputManifestFile, version.dump(), kOutputManifestVersion));
  const json& by = j.value("command", json());
  if (!by.is_string()) notOurs(fmt::format("its {} names no command", kOutputManifestFile));
  if (by.get<std::string>() != command) notOurs(fmt::format("it was written by `prolit {}`", by.get<std::string>()));
  const json& files = j.value("files", json());
  if (!files.is_array()) notOurs(fmt::format("its {} lists no files", kOutputManifestFile));
  std::set<std::string> listed{kOutputManifestFile}, folders;
  for (const json& f : files) {
    if (!f.is_string()) notOurs(fmt::format("its {} lists a file name that is not a string", kOutputManifestFile));
    const std::string name = f.get<std::string>();
    listed.insert(name);
    for (fs::path p = fs::path(name).parent_path(); !p.empty(); p = p.parent_path()) folders.insert(p.generic_string());
  }
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string rel = it->path().lexically_relative(folder).generic_string();
    const fs::file_status st = it->symlink_status();
    if (fs::is_directory(st) ? folders.count(rel) == 0 : !fs::is_regular_file(st) || listed.count(rel) == 0)
      notOurs(fmt::format("it holds {}, which prolit did not write", rel));
  }
  if (ec) notOurs(fmt::format("it cannot be listed: {}", ec.message()));
}

void checkReportFile(const fs::path& path, const std::string& format) {
  using nlohmann::json;
  if (!isRegularFileNotLink(path)) fail(path.string(), "exists and is not a regular file: refusing to replace it");
  json j;
  try {
    j = json::parse(readFile(path, 64 << 20));
  } catch (const json::exception&) {
    fail(path.string(), "is not a {} file prolit wrote (not JSON): refusing to replace it", format);
  }
  if (!j.is_object() || j.value("format", json()) != format)
    fail(path.string(), "is not a {} file prolit wrote (its \"format\" is not \"{}\"): refusing to replace it", format, format);
}

void checkOutputTarget(const fs::path& target, const std::vector<fs::path>& inputs) {
  const fs::path t = resolved(target);
  if (t == t.root_path() || !t.has_filename()) fail(target.string(), "refusing to write to the file-system root");
  std::error_code ec;
  const fs::path cwd = resolved(fs::current_path(ec));
  if (!ec && within(cwd, t)) fail(target.string(), "is the working directory or one of its parents: refusing to write there");
  for (const fs::path& in : inputs) {
    const fs::path i = resolved(in);
    if (within(i, t)) fail(target.string(), "contains or is the input '{}': refusing to write there", in.string());
    if (within(t, i)) fail(target.string(), "lies inside the input '{}': write the output elsewhere", in.string());
  }
}

OutputFolder::OutputFolder(const fs::path& target, bool overwrite, const std::vector<fs::path>& inputs, std::string command)
    : given_(target), inputs_(inputs), command_(std::move(command)), overwrite_(overwrite) {
  if (command_.empty() && overwrite_) fail(target.string(), "internal: an output folder without a manifest can never be replaced");
  // The folder acted on is the one the checks saw: symlinks in its parent path resolved
  // ("sym/../x" is the x beside sym's target); the last component itself stays (a link there is refused).
  fs::path given = fs::path(target);
  if (!given.has_filename()) given = given.parent_path();
  const bool dots = given.filename() == "." || given.filename() == "..";
  target_ = dots ? resolved(given) : resolved(fs::absolute(given).parent_path()) / given.filename();
  checkReplaceable();
  std::error_code ec;
  // Parent folders created here are removed again if nothing is committed (no skeleton left).
  for (fs::path p = target_.parent_path(); !p.empty() && !fs::exists(p, ec) && p != p.root_path(); p = p.parent_path()) createdParents_.push_back(p);
  fs::create_directories(target_.parent_path(), ec);
  if (ec) fail(target_.parent_path().string(), "cannot create folder: {}", ec.message());
  removeStaleStaging(target_);
  staging_ = hiddenSibling(target_, "partial");
  fs::create_directories(staging_, ec);
  if (ec) fail(staging_.string(), "cannot create folder: {}", ec.message());
  if (const std::string me = processIdentity(long(getpid())); !me.empty()) writeFileAtomic(ownerFileOf(staging_), me);
}

void OutputFolder::checkReplaceable() const {
  checkOutputTarget(target_, inputs_);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target_, ec);
  if (!fs::exists(st)) return;
  if (!overwrite_) fail(given_.string(), "exists (use --overwrite to replace it)");
  if (!fs::is_directory(st)) fail(given_.string(), "exists and is not a folder prolit wrote (a file or a link): refusing to replace it");
  checkWrittenBy(target_, command_, given_.string());
}

OutputFolder::~OutputFolder() {
  std::error_code ec;
  if (!staging_.empty()) fs::remove(ownerFileOf(staging_), ec);
  if (committed_) return;
  if (!staging_.empty()) fs::remove_all(staging_, ec);
  for (const fs::path& p : createdParents_) fs::remove(p, ec);  // deepest first; only if still empty
}

void OutputFolder::commit() {
  if (!command_.empty()) {
    const nlohmann::json manifest = {{"format", "prolit-output"},
                                     {"format_version", kOutputManifestVersion},
                                     {"command", command_},
                                     {"prolit_version", PROLIT_VERSION},
                                     {"files", listedFiles(staging_)}};
    writeFileAtomic(staging_ / kOutputManifestFile, manifest.dump(1) + "\n");
  }
  checkReplaceable();  // again: something may have appeared at the target while the output was written
  std::error_code ec;
  fs::path old;
  if (fs::exists(fs::symlink_status(target_, ec))) {
    old = hiddenSibling(target_, "replaced");
    fs::rename(target_, old, ec);
    if (ec) fail(target_.string(), "cannot move the old output aside: {}", ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ec2;
    if (!old.empty()) fs::rename(old, target_, ec2);  // put the old output back
    fail(target_.string(), "cannot rename the new output into place: {}", ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace prolit::io
