#pragma once
// One training sample as the augmentations see it: an image, its depth, its intrinsics and its 3-DoF pose,
// plus an optional mask of pixels whose content is real (not padding). The augmentations (PDA, CDA, flip)
// take and return this, so they can be chained in any order and keep image, depth, intrinsics, pose and
// mask consistent.
//
// Conventions (CONVENTIONS.md): depth is z-depth in metres along the optical axis, NaN where invalid
// (never 0); camera frame = ROS optical frame; pose = pitch, roll (rad) and height (m) of camera_pose.h.
#include <string>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

struct RgbdSample {
  cv::Mat rgb;    ///< CV_8UC3, H x W; any channel order (the augmentations never mix channels)
  cv::Mat depth;  ///< CV_32FC1, H x W, z-depth in metres, NaN where invalid
  /// Optional CV_8UC1, H x W: 255 where the pixel shows real content, 0 where it is padding (after PDA,
  /// where the rotated view looks past the source image). Empty means every pixel is real.
  cv::Mat valid;
  CameraIntrinsics intrinsics;  ///< width x height must equal the images' size
  CameraPose pose;              ///< true pose of this view
};

/// Throws InputError naming `what` and the offending part unless: rgb is a non-empty CV_8UC3 image,
/// depth a CV_32FC1 image of the same size, valid empty or CV_8UC1 of that size, intrinsics valid and of
/// that size, and pitch, roll and height finite.
void validateRgbdSample(const RgbdSample& sample, const std::string& what = "RGB-D sample");

/// "CV_8UC3"-style name of an OpenCV type, for error messages.
std::string matTypeName(int type);

}  // namespace pose_aware_depth
