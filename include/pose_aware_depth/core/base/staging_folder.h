#pragma once
// Folders that are complete or absent: a tool that writes a whole folder (import, bag-to-dataset)
// writes it under a hidden staging name beside the output, ".<name>.partial-<pid>", and renames it
// onto the output only when it is complete. The staging folder goes away when the run fails or is
// stopped by SIGINT / SIGTERM (the guard's destructor, reached by unwinding: stop_signals.h); one left
// by a run killed outright (SIGKILL, a power cut) is removed by the next run for the same output once
// the process that made it is gone. The single-file stages of staged_file.h share the naming and the
// sweep.
#include <cstddef>
#include <string>

namespace pose_aware_depth {

class StagingFolder {
 public:
  /// Removes stale staging entries of `out` (removeStaleStaging), then creates the staging folder
  /// (and `out`'s parent folders) with a marker naming this process. InputError when it cannot.
  explicit StagingFolder(const std::string& out);
  /// Removes the staging folder unless publish() succeeded.
  ~StagingFolder();
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  /// Where to write.
  const std::string& path() const { return path_; }

  /// Renames the finished folder onto `out`. A folder already at `out` (one checkOutputPath allowed
  /// replacing) is moved aside first and removed only once the new one is in place; when the rename
  /// fails it is put back. InputError naming `out`.
  void publish();

 private:
  std::string out_;
  std::string path_;
  bool published_ = false;
};

/// Removes the staging folders and files of `out` (".<name>.partial-<pid>...", ".<name>.old-<pid>")
/// whose process has ended; an ".old-<pid>" folder (the earlier output, moved aside by publish()) is
/// renamed back onto `out` instead when nothing is there. Returns how many it removed or put back.
std::size_t removeStaleStaging(const std::string& out);

}  // namespace pose_aware_depth
