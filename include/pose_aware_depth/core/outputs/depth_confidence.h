#pragma once
// Per-pixel confidence of a depth prediction, in [0, 1], from what the pipeline knows without ground
// truth. The product of up to six factors, each in [0, 1]:
//
//  - floor: along a ray that goes down (pose prior, CONVENTIONS.md) nothing lies beyond the floor, at
//    z-depth h / s. A prediction z beyond it is wrong by at least z / (h / s) - 1 wherever the prior is
//    right, so the factor is exp(-ln(z s / h) / floor_scale) there (1 on and above the floor). Rays
//    that do not go down, or no prior: 1.
//  - front: on the same rays, a prediction far in FRONT of the floor, exp(-ln(h / (z s)) / front_scale).
//    Most downward rays of an indoor view end on the floor or low furniture; a model whose floor is
//    wrong puts it nearer than the prior's (measured with the shipped model: this factor alone ranks
//    pixels by error with an AUROC of 0.66, test/ros/unit/test_confidence.cpp). Gentle on purpose
//    (front_scale 0.6: a point at half the floor's depth keeps 0.31): furniture is legitimately there.
//  - edge: prediction errors concentrate at depth discontinuities (object boundaries, where the
//    network blurs across the jump). The spread of ln z over the (2 r + 1)^2 neighbourhood (r =
//    edge_radius_px) gives exp(-spread / edge_scale); a plane seen at a grazing angle has a small
//    spread, a boundary a large one. Pixels are those of the map given: the nodelet computes the
//    confidence at the model's size (one network pixel per edge) and resizes it.
//  - range: the model's output is clamped to the contract's depth range [min_depth_m, max_depth_m];
//    a prediction near either end may be a saturated one (the true depth beyond the range). The factor
//    rises linearly from range_floor at the limit to 1 at a log-distance range_margin inside it.
//  - alignment (frames of a pipeline that aligns to the floor, floor_alignment.h): an aligned frame is only
//    as right as its scale, and the scale only as good as the floor that supports it. The share q of
//    the image whose pixels support the frame's fit gives align_floor + (1 - align_floor) min(1, q /
//    align_support_full), one value for the whole frame. Measured on aligned frames, it ranks pixels
//    where the per-pixel factors cannot: a frame's error is mostly its scale error
//    (docs/FLOOR_ALIGNMENT.md, "Confidence from the alignment"). The fit's residual on its own support
//    was measured too and ranks nothing (it is small by construction: the support is what fits).
//  - flip (optional): the disagreement of a second forward on the mirrored image (flip test-time
//    augmentation, flipped back): exp(-|ln z - ln z_flip| / flip_scale). It doubles the network cost.
//
// Invalid (NaN) depth has confidence 0. Core only (OpenCV, std); the flipped forward is the caller's.
#include <limits>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

struct DepthConfidenceOptions {
  double min_depth_m = 1.0;   ///< the model's depth range, m
  double max_depth_m = 10.0;
  /// Log-distance from a range limit at which the range factor reaches 1 (0.2: 22 %).
  double range_margin = 0.2;
  /// Range factor at the limit itself.
  double range_floor = 0.3;
  /// ln(z s / h) at which the floor factor has fallen to 1 / e (0.15: 16 % beyond the floor).
  double floor_scale = 0.15;
  /// |ln z - ln z_flip| at which the flip factor has fallen to 1 / e (0.15).
  double flip_scale = 0.15;
  /// Front factor: on a ray that goes down, ln(z_floor / z) (how far the prediction lies in 0.6 of
  /// the prior's floor) at which it has fallen to 1 / e; 0: off.
  double front_scale = 0.6;
  /// Edge factor: the spread (max - min) of ln z over the (2 edge_radius_px + 1)^2 neighbourhood at
  /// which it has fallen to 1 / e; 0: off.
  double edge_scale = 0.3;
  int edge_radius_px = 1;  ///< pixels of the map the confidence is computed on
  /// Alignment factor: the share of the image supporting the frame's floor fit at which it reaches 1;
  /// 0: off.
  double align_support_full = 0.2;
  /// Alignment factor of a frame whose fit has no support at all (not 0: a frame that keeps its
  /// model's own scale, or borrows a recent one, is not blanked wholesale by min_confidence).
  double align_floor = 0.3;
  /// Per frame: the share of the map's pixels that support its floor fit (FloorAlignmentResult::support
  /// over the map's pixels, refused fits included); NaN: the frame is not aligned (factor 1).
  double floor_support_fraction = std::numeric_limits<double>::quiet_NaN();
};

/// depth: CV_32FC1 m, NaN invalid, at `intrinsics`' size. prior: may be null (no floor factor).
/// flipped: may be empty; else the depth of the mirrored image, already mirrored back (same size).
/// Returns CV_32FC1 in [0, 1]. Throws InputError for wrong types or sizes, a non-finite prior or bad
/// options.
cv::Mat depthConfidence(const cv::Mat& depth, const CameraIntrinsics& intrinsics, const CameraPose* prior,
                        const cv::Mat& flipped, const DepthConfidenceOptions& options = {});

/// Sets depth to NaN where confidence < min_confidence (min_confidence <= 0: nothing). Returns the
/// number of pixels blanked (finite before). Sizes must match (InputError otherwise).
int blankLowConfidence(cv::Mat* depth, const cv::Mat& confidence, double min_confidence);

}  // namespace pose_aware_depth
