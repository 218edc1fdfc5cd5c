#include "pose_aware_depth/core/base/staging_folder.h"

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include <signal.h>
#include <unistd.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/output_path.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMarker = ".padepth-staging";

/// The start time of a process (clock ticks since boot, /proc/<pid>/stat field 22), "" when unknown.
/// With the pid it tells a live owner from a later process that got the same pid.
std::string startTimeOf(long pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t close = stat.rfind(')');
  if (close == std::string::npos) return "";
  std::istringstream rest(stat.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22 && rest >> field; ++i) {
    if (i == 22) return field;
  }
  return "";
}

bool processAlive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

/// The pid in "<prefix><digits>[...]", or -1.
long pidAfter(const std::string& name, const std::string& prefix) {
  if (name.compare(0, prefix.size(), prefix) != 0) return -1;
  std::size_t i = prefix.size(), j = i;
  while (j < name.size() && name[j] >= '0' && name[j] <= '9') ++j;
  if (j == i || j - i > 9) return -1;
  return std::stol(name.substr(i, j - i));
}

fs::path parentOf(const fs::path& out) { return out.has_parent_path() ? out.parent_path() : fs::path("."); }

}  // namespace

std::size_t removeStaleStaging(const std::string& out_in) {
  const fs::path out(withoutTrailingSlash(out_in));
  const std::string name = out.filename().string();
  const std::string partial = "." + name + ".partial-", old = "." + name + ".old-";
  std::size_t removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(parentOf(out), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string entry = it->path().filename().string();
    long pid = pidAfter(entry, partial);
    if (pid < 0) pid = pidAfter(entry, old);
    if (pid < 0 || pid == ::getpid()) continue;
    bool stale = !processAlive(pid);
    if (!stale) {
      // A live process with that pid: stale only when the marker names another start time.
      std::ifstream m(it->path() / kMarker);
      std::string marker_pid, marker_start;
      if (m >> marker_pid >> marker_start) stale = marker_start != startTimeOf(pid);
    }
    if (!stale) continue;
    std::error_code e2;
    // An earlier output moved aside by a run killed before its new folder was in place (publish()):
    // with nothing at `out`, it is the only copy, so it goes back rather than away.
    const bool aside = entry.compare(0, old.size(), old) == 0;
    if (aside && !fs::exists(out, e2)) {
      fs::rename(it->path(), out, e2);
      if (!e2) {
        ++removed;
        continue;
      }
    }
    if (fs::remove_all(it->path(), e2) > 0 && !e2) ++removed;
  }
  return removed;
}

StagingFolder::StagingFolder(const std::string& out) : out_(withoutTrailingSlash(out)) {
  const fs::path o(out_);
  std::error_code ec;
  fs::create_directories(parentOf(o), ec);
  removeStaleStaging(out_);
  const long pid = ::getpid();
  path_ = (parentOf(o) / ("." + o.filename().string() + ".partial-" + std::to_string(pid))).string();
  fs::remove_all(path_, ec);
  fs::create_directories(path_, ec);
  if (ec || !fs::is_directory(path_)) {
    throw InputError(out_ + ": cannot create the staging folder " + path_ + " beside it (" + ec.message() + ")");
  }
  std::ofstream m(fs::path(path_) / kMarker);
  m << pid << " " << startTimeOf(pid) << "\n";
}

StagingFolder::~StagingFolder() {
  if (published_) return;
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void StagingFolder::publish() {
  std::error_code ec;
  fs::remove(fs::path(path_) / kMarker, ec);
  const fs::path o(out_);
  if (fs::exists(o, ec)) {
    const fs::path aside = parentOf(o) / ("." + o.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::remove_all(aside, ec);
    fs::rename(o, aside, ec);
    if (ec) throw InputError(out_ + ": cannot be replaced (" + ec.message() + ")");
    fs::rename(path_, o, ec);
    if (ec) {
      std::error_code e2;
      fs::rename(aside, o, e2);
      throw InputError(out_ + ": cannot be written (" + ec.message() + ")");
    }
    fs::remove_all(aside, ec);
  } else {
    fs::rename(path_, o, ec);
    if (ec) throw InputError(out_ + ": cannot move the finished folder into place (" + ec.message() + ")");
  }
  published_ = true;
}

}  // namespace pose_aware_depth
