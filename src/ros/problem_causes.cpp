#include "pose_aware_depth/ros/problem_causes.h"

#include <algorithm>
#include <utility>
#include <vector>

namespace pose_aware_depth {

namespace {

const std::vector<std::string>& causeOrder() {
  static const std::vector<std::string> order = {"model output invalid", "input rejected", "IMU sample invalid",
                                                 "pose stale", "pose lookup failed", "floor alignment refused",
                                                 "waiting for pose"};
  return order;
}

}  // namespace

std::string problemCause(const std::string& kind) {
  if (kind == "processing_error" || kind == "model_output_invalid") return "model output invalid";
  if (kind == "bad_image" || kind == "bad_compressed_image" || kind == "bad_camera_info" ||
      kind == "camera_info_size" || kind == "empty_frame_id") {
    return "input rejected";
  }
  if (kind == "imu_non_finite" || kind == "imu_implausible" || kind == "imu_out_of_order") return "IMU sample invalid";
  if (kind == "pose_stale") return "pose stale";
  if (kind == "waiting_for_pose") return "waiting for pose";
  if (kind == "align_refused") return "floor alignment refused";
  if (kind.compare(0, 3, "tf_") == 0 || kind.compare(0, 4, "imu_") == 0) return "pose lookup failed";
  return "";
}

std::string DominantCause::text() const {
  if (cause.empty()) return "";
  return cause + " (" + std::to_string(count) + " since the last update" + (last.empty() ? "" : ": " + last) + ")";
}

DominantCause dominantCause(const std::map<std::string, std::uint64_t>& now,
                            const std::map<std::string, std::uint64_t>& before,
                            const std::map<std::string, std::string>& last_message) {
  std::map<std::string, std::uint64_t> by_cause;
  std::map<std::string, std::pair<std::uint64_t, std::string>> top_kind;  // cause -> (count, kind)
  for (const auto& kv : now) {
    const std::string cause = problemCause(kv.first);
    if (cause.empty()) continue;
    const auto b = before.find(kv.first);
    const std::uint64_t d = kv.second - (b == before.end() ? 0 : std::min(b->second, kv.second));
    if (d == 0) continue;
    by_cause[cause] += d;
    auto& top = top_kind[cause];
    if (d > top.first) top = {d, kv.first};
  }
  DominantCause out;
  for (const std::string& cause : causeOrder()) {
    const auto it = by_cause.find(cause);
    if (it == by_cause.end() || it->second <= out.count) continue;
    out.cause = cause;
    out.count = it->second;
    const auto msg = last_message.find(top_kind[cause].second);
    out.last = msg == last_message.end() ? "" : msg->second;
  }
  return out;
}

}  // namespace pose_aware_depth
