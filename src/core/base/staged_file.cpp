#include "pose_aware_depth/core/base/staged_file.h"

#include <atomic>
#include <filesystem>
#include <system_error>

#include <unistd.h>

namespace pose_aware_depth {

namespace fs = std::filesystem;

StagedFile::StagedFile(std::string final_path) : final_(std::move(final_path)) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(final_);
  temp_ = (p.parent_path() / ("." + p.filename().string() + ".partial-" + std::to_string(::getpid()) + "-" +
                              std::to_string(counter++) + p.extension().string()))
              .string();
}

StagedFile::~StagedFile() {
  if (committed_) return;
  std::error_code ec;
  fs::remove(temp_, ec);
}

void StagedFile::commit() {
  std::error_code ec;
  fs::rename(temp_, final_, ec);
  if (ec) {
    fs::remove(temp_, ec);
    throw InputError("cannot write '" + final_ + "': renaming the finished temporary file onto it failed (" +
                     ec.message() + ")");
  }
  committed_ = true;
}

std::string StagedFile::renamed(const std::string& message) const {
  std::string out = message;
  for (std::size_t at = out.find(temp_); at != std::string::npos; at = out.find(temp_, at + final_.size())) {
    out.replace(at, temp_.size(), final_);
  }
  return out;
}

}  // namespace pose_aware_depth
