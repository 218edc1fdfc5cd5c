#include "pose_aware_depth/core/geometry/pose_encoding.h"

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"

namespace pose_aware_depth {

const char* poseEncodingName(PoseEncoding e) {
  switch (e) {
    case PoseEncoding::kNone: return "none";
    case PoseEncoding::kCpp: return "cpp";
    case PoseEncoding::kClip: return "clip";
    case PoseEncoding::kNaive: return "naive";
    case PoseEncoding::kBlind: return "blind";
  }
  return "?";
}

PoseEncoding parsePoseEncoding(const std::string& name) {
  for (PoseEncoding e : {PoseEncoding::kNone, PoseEncoding::kCpp, PoseEncoding::kClip,
                         PoseEncoding::kNaive, PoseEncoding::kBlind}) {
    if (name == poseEncodingName(e)) return e;
  }
  throw InputError("pose encoding '" + printable(name) + "' is not one of none, cpp, clip, naive, blind");
}

int channelsForEncoding(PoseEncoding e) { return static_cast<int>(channelLayout(e).size()); }

std::vector<std::string> channelLayout(PoseEncoding e) {
  switch (e) {
    case PoseEncoding::kNone: return {"r", "g", "b"};
    case PoseEncoding::kCpp: return {"r", "g", "b", "cpp_atan"};
    case PoseEncoding::kClip: return {"r", "g", "b", "cpp_clip"};
    case PoseEncoding::kNaive: return {"r", "g", "b", "naive_pitch", "naive_roll", "naive_height"};
    case PoseEncoding::kBlind: return {"cpp_atan"};
  }
  return {};
}

}  // namespace pose_aware_depth
