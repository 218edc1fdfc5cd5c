#pragma once
// Outputs that are complete or absent. A tool writes each output under a temporary name in the
// output's own folder (so the final rename stays on one file system and is atomic) and renames it
// onto the final path only when everything it promised has been written: a run that fails half-way,
// or a second output that cannot be written, leaves no partial or orphaned file behind, and a reader
// never sees a half-written one.
#include <string>
#include <utility>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

class StagedFile {
 public:
  /// The temporary name is "<folder>/.<name>.partial-<pid>-<n><ext>": hidden, unique per process
  /// and call, and it keeps the final path's extension for writers that pick the format by it.
  explicit StagedFile(std::string final_path);
  /// Removes the temporary file unless commit() succeeded.
  ~StagedFile();
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;

  /// Where to write.
  const std::string& path() const { return temp_; }
  const std::string& finalPath() const { return final_; }

  /// Runs write(path()); an InputError it throws is rethrown with the temporary name replaced by the
  /// final one, so messages name the output the user asked for.
  template <class Write>
  void write(Write&& write) {
    try {
      std::forward<Write>(write)(temp_);
    } catch (const InputError& e) {
      throw InputError(renamed(e.what()));
    }
  }

  /// Renames the temporary file onto the final path (replacing a file there). InputError naming the
  /// final path when it fails (the temporary file is then removed).
  void commit();

 private:
  std::string renamed(const std::string& message) const;
  std::string final_;
  std::string temp_;
  bool committed_ = false;
};

}  // namespace pose_aware_depth
