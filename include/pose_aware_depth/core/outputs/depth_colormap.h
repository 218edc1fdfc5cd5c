#pragma once
// Depth as a colour image for people (rviz, previews): a perceptual colour map (OpenCV's turbo) over a
// fixed range, so a colour means the same distance in every frame. Invalid depth is black.
#include <string>

#include <opencv2/core.hpp>

namespace pose_aware_depth {

/// depth: CV_32FC1, metres, NaN (or any non-finite or non-positive value) where invalid. Returns
/// CV_8UC3 in B, G, R order (sensor_msgs bgr8), same size: turbo from dark blue at min_m to dark red at
/// max_m, depth outside [min_m, max_m] clamped to the ends, invalid pixels (0, 0, 0). Throws InputError
/// for another type or unless 0 <= min_m < max_m, both finite.
cv::Mat colorizeDepth(const cv::Mat& depth, double min_m, double max_m);

/// Empty when (min_m, max_m) is a usable range; else a sentence naming the parameters.
std::string colorizeRangeProblem(double min_m, double max_m);

}  // namespace pose_aware_depth
