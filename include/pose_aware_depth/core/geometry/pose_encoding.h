#pragma once
// Which pose channels a depth model sees beside (or instead of) RGB. Part of the core because the
// input layout is built here (model_input.h) for the predictor and the trainer alike.
#include <string>
#include <vector>

namespace pose_aware_depth {

/// none: RGB only; cpp: RGB + atan map; clip: RGB + CPP-Clip map; naive: RGB + three constant
/// channels (pitch, roll, height); blind: the atan map alone (no RGB), for the blind predictor.
enum class PoseEncoding { kNone, kCpp, kClip, kNaive, kBlind };

const char* poseEncodingName(PoseEncoding e);
/// Throws InputError for an unknown name (lists the valid ones).
PoseEncoding parsePoseEncoding(const std::string& name);
/// Input channels: none 3, cpp 4, clip 4, naive 6, blind 1.
int channelsForEncoding(PoseEncoding e);
/// Channel names in order, e.g. {"r", "g", "b", "cpp_atan"}.
std::vector<std::string> channelLayout(PoseEncoding e);
inline bool encodingUsesRgb(PoseEncoding e) { return e != PoseEncoding::kBlind; }
inline bool encodingUsesPose(PoseEncoding e) { return e != PoseEncoding::kNone; }

}  // namespace pose_aware_depth
