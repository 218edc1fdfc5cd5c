#pragma once
// What keeps the nodelet from publishing, in words, for its diagnostics summary: the problems counted
// since the previous diagnostics update, grouped into causes (input rejected, model output invalid,
// pose stale, IMU sample invalid, ...), and the most frequent named with its count and its last
// message. The counts are the nodelet's own (warnInput kinds, skipped and waiting frames).
#include <cstdint>
#include <map>
#include <string>

namespace pose_aware_depth {

/// The cause a problem kind (DepthNodelet::warnInput's kind, or "pose_stale", "waiting_for_pose")
/// belongs to: "input rejected", "model output invalid", "IMU sample invalid", "pose stale", "waiting
/// for pose", "pose lookup failed", "floor alignment refused"; "" for kinds that do not stop a frame
/// (a warning about distortion, say).
std::string problemCause(const std::string& kind);

struct DominantCause {
  std::string cause;       ///< "" when no problem was counted
  std::uint64_t count = 0; ///< problems of that cause in the interval
  std::string last;        ///< the last message of its most frequent kind
  /// "input rejected (12 since the last update: <last>)", or "".
  std::string text() const;
};

/// The most frequent cause in `now` - `before` (counts by kind); `last_message` holds each kind's last
/// message. Ties go to the cause named first in problemCause's list.
DominantCause dominantCause(const std::map<std::string, std::uint64_t>& now,
                            const std::map<std::string, std::uint64_t>& before,
                            const std::map<std::string, std::string>& last_message);

}  // namespace pose_aware_depth
