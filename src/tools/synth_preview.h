#pragma once
// Contact sheet for `padepth synth --preview`: one row per frame with the RGB image, the depth
// (turbo colour map over [0, 10] m, black where invalid) and the CPP atan map (turbo over
// [0, pi/2]) side by side, each labelled.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/data/dataset_io.h"

namespace pose_aware_depth {
namespace cli {

/// `frames` carry rgb in R, G, B order and depth in metres; returns a BGR image ready for imwrite.
/// The CPP map uses the frame's true pose and ceiling_m (the encoder's C).
cv::Mat makeContactSheet(const std::vector<DatasetFrame>& frames, double ceiling_m = 3.0);

}  // namespace cli
}  // namespace pose_aware_depth
