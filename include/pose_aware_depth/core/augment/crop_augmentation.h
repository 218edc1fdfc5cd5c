#pragma once
// Crop data augmentation (CDA), the baseline that "Camera Pose Matters" (Zhao et al., CVPR 2021) compares
// PDA against: crop a random window of 80-100 % of each side at a random position and resize it back to
// the full image size.
//
// THE FLAW, ON PURPOSE: the intrinsics (and the pose) are left unchanged. Cropping and zooming really
// changes the focal length and the principal point (the consistent intrinsics are
// intrinsics.cropped(crop).resized(W, H), returned beside the result for reference), so a model trained
// on CDA samples with the original K and a pose map computed from it sees image content that no longer
// matches its geometry. That mismatch is what the paper points at; keep it to reproduce the baseline,
// and do not "fix" it here.
//
// Resampling (CONVENTIONS.md "Frames and units"): RGB with cv::INTER_LINEAR, depth and the valid mask
// with cv::INTER_NEAREST_EXACT (pixel-centre aligned; never INTER_NEAREST), so depth values are copied,
// never interpolated, and NaN stays NaN.
//
// Determinism: the random variant draws from the caller's std::mt19937_64 with random_draws.h, in this
// order: width fraction, height fraction (uniformDraw), then column and row offsets (indexDraw).
#include <random>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pose_aware_depth {

struct CdaParams {
  /// Each side of the crop is round(side * f) pixels (at least 1) with f uniform in
  /// [min_side_fraction, max_side_fraction), drawn independently for width and height (so the aspect
  /// ratio changes a little too, as in the baseline). 0 < min <= max <= 1.
  double min_side_fraction = 0.8;
  double max_side_fraction = 1.0;
};

/// Throws InputError naming the field unless 0 < min_side_fraction <= max_side_fraction <= 1.
void validateCdaParams(const CdaParams& params);

/// A random crop rectangle inside a width x height image (see CdaParams); the offsets are uniform over
/// every position where the crop fits. Throws InputError for a non-positive size or bad parameters.
PixelRect sampleCdaCrop(int width, int height, std::mt19937_64& rng, const CdaParams& params = {});

struct CdaResult {
  RgbdSample sample;  ///< resized back to full size; intrinsics and pose unchanged (see the flaw above)
  PixelRect crop;     ///< the window taken from the input
  /// What the intrinsics would be if they followed the image: intrinsics.cropped(crop).resized(W, H).
  /// CDA does not use them.
  CameraIntrinsics consistent_intrinsics;
};

/// Crops `crop` out of the sample and resizes it back to the sample's size. Throws InputError for an
/// invalid sample or a rectangle that does not lie inside the image.
CdaResult applyCropAugmentation(const RgbdSample& sample, const PixelRect& crop);

/// sampleCdaCrop + applyCropAugmentation. Inputs are validated before anything is drawn.
CdaResult randomCropAugmentation(const RgbdSample& sample, std::mt19937_64& rng,
                                 const CdaParams& params = {});

}  // namespace pose_aware_depth
