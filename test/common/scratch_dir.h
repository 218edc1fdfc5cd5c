#pragma once
// Scratch folders of the tests: <temp>/padepth_<tag>_<pid>, empty on first use and removed when the test
// process ends, so that a run leaves nothing in the temp folder (CI machines and long-lived workstations
// run the suite many times). Set PADEPTH_KEEP_TEST_FILES=1 to keep them for a look at a failed run.
// Header-only and std-only, so any test executable can use it without linking a layer.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

namespace pose_aware_depth {
namespace test_scratch {

namespace fs = std::filesystem;

/// The folders made by scratchDir(), removed at static destruction of the process that made them.
class ScratchRegistry {
 public:
  static ScratchRegistry& instance() {
    static ScratchRegistry r;
    return r;
  }
  void add(const fs::path& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    paths_.push_back(p);
  }
  ~ScratchRegistry() {
    // A forked child that returns through exit() must not remove the folders its parent still uses.
    if (::getpid() != owner_ || std::getenv("PADEPTH_KEEP_TEST_FILES") != nullptr) return;
    std::error_code ec;
    for (const fs::path& p : paths_) fs::remove_all(p, ec);
  }
  ScratchRegistry(const ScratchRegistry&) = delete;
  ScratchRegistry& operator=(const ScratchRegistry&) = delete;

 private:
  ScratchRegistry() : owner_(::getpid()) {}
  std::mutex mutex_;
  std::vector<fs::path> paths_;
  pid_t owner_;
};

/// <temp>/padepth_<tag>_<pid>, emptied and created; removed when the process ends.
inline std::string scratchDir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("padepth_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  ScratchRegistry::instance().add(p);
  return p.string();
}

}  // namespace test_scratch
}  // namespace pose_aware_depth
