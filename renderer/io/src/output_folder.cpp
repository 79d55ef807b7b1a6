#include <prolit/core/error.h>
#include <prolit/io/output_folder.h>

#include <fmt/format.h>

#include <random>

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

}  // namespace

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

OutputFolder::OutputFolder(const fs::path& target, bool overwrite, const std::vector<fs::path>& inputs, std::string marker)
    : given_(target), inputs_(inputs), marker_(std::move(marker)), overwrite_(overwrite) {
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
  staging_ = hiddenSibling(target_, "partial");
  fs::create_directories(staging_, ec);
  if (ec) fail(staging_.string(), "cannot create folder: {}", ec.message());
}

void OutputFolder::checkReplaceable() const {
  checkOutputTarget(target_, inputs_);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target_, ec);
  if (!fs::exists(st)) return;
  if (!overwrite_) fail(given_.string(), "exists (use --overwrite to replace it)");
  if (!fs::is_directory(st)) fail(given_.string(), "exists and is not a folder prolit wrote (a file or a link): refusing to replace it");
  if (!fs::is_regular_file(fs::symlink_status(target_ / marker_, ec)))
    fail(given_.string(), "does not look like prolit output (no {} inside): refusing to replace it; remove it yourself or choose another --out",
         marker_);
}

OutputFolder::~OutputFolder() {
  if (committed_) return;
  std::error_code ec;
  if (!staging_.empty()) fs::remove_all(staging_, ec);
  for (const fs::path& p : createdParents_) fs::remove(p, ec);  // deepest first; only if still empty
}

void OutputFolder::commit() {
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
