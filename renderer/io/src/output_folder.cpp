#include <prolit/core/error.h>
#include <prolit/io/output_folder.h>

#include <prolit/io/files.h>
#include <prolit/version.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>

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

// Every regular file and every folder under `root` (relative, generic, sorted); anything else is
// refused. Folders are listed too: an output may hold an empty one (labels/ of --no-labels).
struct Listing {
  std::vector<std::string> files, folders;
};
Listing listedEntries(const fs::path& root) {
  Listing l;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const fs::file_status st = e.symlink_status();
    const std::string rel = e.path().lexically_relative(root).generic_string();
    if (fs::is_regular_file(st))
      l.files.push_back(rel);
    else if (fs::is_directory(st))
      l.folders.push_back(rel);
    else
      fail(e.path().string(), "is not a regular file or folder (a link or special file) in an output being written");
  }
  std::sort(l.files.begin(), l.files.end());
  std::sort(l.folders.begin(), l.folders.end());
  return l;
}

// The staging folder's owner, in a sibling file "<staging>.owner" (outside the staging folder, whose
// content is exactly the output): "HOST BOOT_ID PID START" with START the process's start time
// (field 22 of /proc/PID/stat, clock ticks since boot), so a recycled pid is not mistaken for the
// writer. "" where any part cannot be read (then no owner file is written, and such a staging
// folder is never removed by another run).
fs::path ownerFileOf(const fs::path& staging) { return staging.string() + ".owner"; }

std::string firstLine(const fs::path& p) {
  try {
    std::string s = readFile(p, 1 << 16);
    return s.substr(0, s.find('\n'));
  } catch (const Error&) {
    return "";
  }
}

std::string startTimeOf(long pid) {
  const std::string text = firstLine(fmt::format("/proc/{}/stat", pid));
  const size_t close = text.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos || close + 2 > text.size()) return "";
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  for (int k = 3; k <= 22 && rest >> field; ++k)
    if (k == 22) return field;
  return "";
}

std::string hostName() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "";
  return name;
}

std::string myIdentity() {
  const std::string host = hostName(), boot = firstLine("/proc/sys/kernel/random/boot_id"), start = startTimeOf(long(getpid()));
  if (host.empty() || boot.empty() || start.empty() || host.find(' ') != std::string::npos) return "";
  return fmt::format("{} {} {} {}", host, boot, long(getpid()), start);
}

bool isStagingName(const std::string& name, const std::string& prefix) {
  if (name.size() != prefix.size() + 8 || name.rfind(prefix, 0) != 0) return false;
  return std::all_of(name.begin() + ptrdiff_t(prefix.size()), name.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
}

// True only when the owner recorded in `owner` is certainly gone: the same host, and either another
// boot, or no process with that pid (ESRCH), or one that started at another time (a reused pid).
// Anything unreadable or on another host is treated as alive.
bool ownerIsGone(const fs::path& owner) {
  if (!isRegularFileNotLink(owner)) return false;
  std::istringstream in(firstLine(owner));
  std::string host, boot, start, extra;
  long pid = 0;
  if (!(in >> host >> boot >> pid >> start) || (in >> extra) || pid <= 0) return false;
  if (host != hostName()) return false;
  if (boot != firstLine("/proc/sys/kernel/random/boot_id")) return true;
  if (kill(pid_t(pid), 0) == -1 && errno == ESRCH) return true;
  const std::string now = startTimeOf(pid);
  return !now.empty() && now != start;
}

// Removes hidden staging folders of `target` (".NAME.partial-XXXXXXXX") whose owner is gone (what a
// kill -9 left), with their owner files. A folder without an owner file, a link, or one whose owner
// may still run is left alone (another prolit may be writing it now).
void removeStaleStaging(const fs::path& target) {
  std::error_code ec;
  const std::string prefix = fmt::format(".{}.partial-", target.filename().string());
  std::vector<fs::path> stale;
  for (auto it = fs::directory_iterator(target.parent_path(), ec); !ec && it != fs::directory_iterator(); it.increment(ec))
    if (isStagingName(it->path().filename().string(), prefix) && fs::is_directory(it->symlink_status()) && ownerIsGone(ownerFileOf(it->path())))
      stale.push_back(it->path());
  for (const fs::path& p : stale) {
    std::error_code rm;
    fs::remove_all(p, rm);
    if (!rm) fs::remove(ownerFileOf(p), rm);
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
    j = json::parse(readFile(manifest, uint64_t(1) << 30));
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
  if (j.contains("folders")) {
    if (!j["folders"].is_array()) notOurs(fmt::format("its {} has a folders entry that is not a list", kOutputManifestFile));
    for (const json& f : j["folders"]) {
      if (!f.is_string()) notOurs(fmt::format("its {} lists a folder name that is not a string", kOutputManifestFile));
      folders.insert(f.get<std::string>());
    }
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
  // Folders the caller manages (no manifest) clean up after their own runs (generate's --resume);
  // scanning a dataset's frames/ for every frame would cost O(frames^2).
  if (!command_.empty()) removeStaleStaging(target_);
  staging_ = hiddenSibling(target_, "partial");
  fs::create_directories(staging_, ec);
  if (ec) fail(staging_.string(), "cannot create folder: {}", ec.message());
  if (!command_.empty()) {
    try {
      if (const std::string me = myIdentity(); !me.empty()) writeFileAtomic(ownerFileOf(staging_), me + "\n");
    } catch (...) {
      std::error_code rm;
      fs::remove_all(staging_, rm);
      throw;
    }
  }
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
  if (committed_) return;
  // Staging first, then its owner file: a kill between the two leaves an owner file without a
  // folder (harmless), never a folder without its owner (which no later run would remove).
  if (!staging_.empty()) fs::remove_all(staging_, ec);
  if (!staging_.empty()) fs::remove(ownerFileOf(staging_), ec);
  for (const fs::path& p : createdParents_) fs::remove(p, ec);  // deepest first; only if still empty
}

void OutputFolder::commit() {
  if (!command_.empty()) {
    const Listing written = listedEntries(staging_);
    const nlohmann::json manifest = {{"format", "prolit-output"},
                                     {"format_version", kOutputManifestVersion},
                                     {"command", command_},
                                     {"prolit_version", PROLIT_VERSION},
                                     {"files", written.files},
                                     {"folders", written.folders}};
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
  fs::remove(ownerFileOf(staging_), ec);  // the staging folder is the output now
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace prolit::io
