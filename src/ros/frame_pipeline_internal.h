#pragma once
// Private to src/ros/: the helpers that frame_pipeline.cpp (FramePipeline) and
// frame_pose_source.cpp (FramePoseSource) both use. It exists because the two classes were split into
// their own files and must not keep two copies of these; it is not part of the public headers.
#include <chrono>
#include <string>

namespace pose_aware_depth {
namespace frame_pipeline_internal {

using Clock = std::chrono::steady_clock;
inline double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

inline std::string stripSlash(const std::string& frame) {
  return (!frame.empty() && frame[0] == '/') ? frame.substr(1) : frame;
}

}  // namespace frame_pipeline_internal
}  // namespace pose_aware_depth
