#pragma once
// Horizontal flip augmentation: mirror image, depth and mask left-right, and keep the geometry consistent
// (CONVENTIONS.md "Frames and units"): the principal point maps to cx' = W - 1 - cx (exact for any cx,
// CameraIntrinsics::flippedHorizontally) and the roll to -roll; pitch and height do not change.
// Mirroring x -> -x in the camera frame turns gravity (g_x, g_y, g_z) into (-g_x, g_y, g_z), hence the
// roll atan2(g_x, g_y) changes sign. The flip is exact: no resampling, so flipping twice gives the input
// back bit for bit.
#include <random>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pose_aware_depth {

/// -roll, kept in (-pi, pi] (a roll of pi stays pi). Non-finite values pass through unchanged.
double flipRoll(double roll);

/// The pose of the mirrored view: roll -> flipRoll(roll), pitch and height unchanged.
CameraPose flippedPose(const CameraPose& pose);

/// Mirrors rgb, depth and (if set) valid; intrinsics via flippedHorizontally(), pose via flippedPose().
/// Throws InputError for an invalid sample (validateRgbdSample).
RgbdSample flipHorizontally(const RgbdSample& sample);

/// Flips with the given probability (one engine output: flip when unitDraw(rng) < probability) and
/// reports whether it did through `flipped` (may be null). Without a flip the result shares the input's
/// pixel buffers (cv::Mat reference semantics); clone it before writing into it. Throws InputError
/// unless probability is in [0, 1]; the sample is validated before drawing.
RgbdSample randomFlip(const RgbdSample& sample, std::mt19937_64& rng, double probability = 0.5,
                      bool* flipped = nullptr);

}  // namespace pose_aware_depth
