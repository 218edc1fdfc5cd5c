#pragma once
// Perspective-aware data augmentation (PDA; Zhao et al., "Camera Pose Matters: Improving Depth Prediction
// by Mitigating Pose Distribution Bias", CVPR 2021): rotate the camera about its own centre by a small
// random rotation and re-render the image and the depth of the rotated view exactly, so that the new
// sample shows a camera pose (pitch, roll) the data set may lack. Translation is never perturbed, so
// nothing that was hidden becomes visible; only the field of view moves.
//
// Geometry (CONVENTIONS.md, "Perspective-aware data augmentation"):
//   R = Rx(a) Ry(b) Rz(c), rotations about the camera's own optical axes (x right, y down, z forward),
//   with p_old = R p_new for a point seen in the old and the new camera frame. The intrinsics K stay.
//   Target pixel q' (homogeneous) samples the source at q ~ K R K^-1 q'.
//   Gravity in the new frame is g' = R^T g: pitch and roll change, height does not.
//   Sign checks: +a raises the view (pitch 90 deg becomes 95.73 deg at a = 0.1 rad); +c increases roll.
//
// Sampling:
//   RGB: bilinear (cv::remap INTER_LINEAR, which quantises sample positions to 1/32 pixel),
//   cv::BORDER_REFLECT_101 outside the source.
//   Depth: the ray distance d = z ||K^-1 q|| does not change under a rotation about the camera centre,
//   so the source distance map is sampled at q and z' = d / ||K^-1 q'||. d is interpolated bilinearly
//   only where all four neighbours are valid and max <= 1.05 min ("within 5 %"), so depth is never
//   blended across an occlusion edge or into an invalid pixel; otherwise the nearest source pixel is
//   used if it is valid, otherwise the pixel is invalid (NaN).
//   A source depth value is valid when finite and > 0; NaN, +-inf, 0 and negatives come out as NaN.
//   "Inside the source" means q in [-0.5, W - 0.5) x [-0.5, H - 0.5), the image's pixel area (pixel
//   centres are integers). Target pixels whose q lies outside, or behind the source camera, get NaN
//   depth and valid = 0 (their RGB is the reflected border, kept so the image has no hard black edge).
//   With an input mask (RgbdSample::valid), masked-out source pixels count as invalid depth, and a
//   target pixel whose nearest source pixel is masked out gets valid = 0. Wherever valid = 0 the depth
//   is NaN. Near the source border (the outer half pixel) the nearest pixel stands in for bilinear, so
//   depth there can be off by up to half a pixel's depth change.
//
// Exactness: a rotation that is exactly the identity (e.g. a = b = c = 0, or a maximum angle of 0)
// returns the input unchanged, bit for bit (except that non-NaN invalid depth, and depth under a 0 of
// the input mask, become NaN as above). Any other rotation takes the general path.
//
// Cost: each thread keeps scratch buffers between calls (the source map and ray-norm tables for the last
// intrinsics seen, ~1 MB at 320x240), so repeated calls allocate only their outputs. Thread-safe.
//
// Determinism: the random variant draws a, b, c in that order from the caller's std::mt19937_64 with
// uniformDraw() (random_draws.h), three engine outputs per sample, identical on every platform.
#include <random>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pose_aware_depth {

/// Paper default for the half-width s of the uniform angle ranges, rad.
constexpr double kPdaDefaultMaxAngleRad = 0.1;
/// The largest accepted s: beyond it the rotated view can look entirely past the source.
constexpr double kPdaMaxAngleLimitRad = 0.7853981633974483;  // pi / 4

/// The three angles of one PDA rotation, rad.
struct PdaAngles {
  double a = 0.0;  ///< about the camera x axis (right); + raises the view (pitch increases)
  double b = 0.0;  ///< about the camera y axis (down); + turns the view to the right
  double c = 0.0;  ///< about the camera z axis (forward); + increases the roll
};

/// R = Rx(a) Ry(b) Rz(c) (p_old = R p_new). Throws InputError for non-finite angles.
Eigen::Matrix3d pdaRotation(const PdaAngles& angles);

/// a, b, c each uniform in [-max_angle, max_angle) (three engine outputs, in that order).
/// Throws InputError unless max_angle is finite and in [0, kPdaMaxAngleLimitRad].
PdaAngles samplePdaAngles(std::mt19937_64& rng, double max_angle = kPdaDefaultMaxAngleRad);

/// The pose of the rotated view: g' = R^T g, height unchanged (exactly the input for R = I).
/// Throws InputError for a non-finite pose or a matrix that is not a rotation (|R^T R - I| > 1e-6 or
/// det R <= 0).
CameraPose rotatedPose(const CameraPose& pose, const Eigen::Matrix3d& R);

/// The source position q = K R K^-1 q' for every target pixel q': CV_32FC2, width x height of the
/// intrinsics, channel 0 = column u, channel 1 = row v. Where the ray points behind the source camera
/// the entry is (-1, -1), which lies outside the source; positions further than one image size outside
/// are clamped to [-W, 2W] x [-H, 2H] (still outside). Use it to warp further per-pixel channels
/// consistently (e.g. with cv::remap). Throws InputError for bad intrinsics or a non-rotation R.
cv::Mat pdaSourceMap(const CameraIntrinsics& intrinsics, const Eigen::Matrix3d& R);

struct PdaResult {
  /// The rotated view: rgb, depth (NaN outside the source and where the source depth was invalid),
  /// valid (always set: 255 where q fell inside the source and the input's own mask, if any, was 255
  /// at the nearest source pixel), the same intrinsics, and the rotated pose.
  RgbdSample sample;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< R, p_old = R p_new
  PdaAngles angles;  ///< the angles R was built from (zero when R was given directly)
};

/// Warps `sample` by the rotation R (p_old = R p_new). Throws InputError for an invalid sample
/// (validateRgbdSample) or a non-rotation R.
PdaResult applyPerspectiveAugmentation(const RgbdSample& sample, const Eigen::Matrix3d& R);

/// Warps `sample` by pdaRotation(angles).
PdaResult applyPerspectiveAugmentation(const RgbdSample& sample, const PdaAngles& angles);

/// Draws the angles from `rng` (samplePdaAngles) and warps. The sample is validated before anything is
/// drawn, so a bad input does not advance the engine.
PdaResult randomPerspectiveAugmentation(const RgbdSample& sample, std::mt19937_64& rng,
                                        double max_angle = kPdaDefaultMaxAngleRad);

/// The same three operations writing into `*out`, whose image buffers are reused when their size and
/// type already match (a training loop keeps one PdaResult per worker). Fresh buffers for every sample
/// cost ~0.6 MB of newly faulted pages at 320x240, which measured as much as the warp itself (see
/// bench/bench_pda.cpp). The buffers are overwritten in place, so do not keep other cv::Mat headers
/// of them across calls; a buffer that overlaps the input is re-allocated rather than overwritten.
/// Throws InputError for a null `out` and as the functions above.
void applyPerspectiveAugmentation(const RgbdSample& sample, const Eigen::Matrix3d& R, PdaResult* out);
void applyPerspectiveAugmentation(const RgbdSample& sample, const PdaAngles& angles, PdaResult* out);
void randomPerspectiveAugmentation(const RgbdSample& sample, std::mt19937_64& rng, PdaResult* out,
                                   double max_angle = kPdaDefaultMaxAngleRad);

}  // namespace pose_aware_depth
