#pragma once
// Text report of a set of pose rows (count, scenes, mean / sd / range per axis and the pitch, roll
// and height histograms of subset_sampler.h), printed by `padepth poses` and `padepth subset`.
#include <string>
#include <vector>

#include "pose_aware_depth/core/synth/pose_sample.h"

namespace pose_aware_depth {
namespace cli {

std::string poseReport(const std::vector<PoseSample>& rows, int bar_width = 40);

}  // namespace cli
}  // namespace pose_aware_depth
