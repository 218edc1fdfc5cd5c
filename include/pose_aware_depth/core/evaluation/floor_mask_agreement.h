#pragma once
// How well the pixels a floor fit took for the floor (FloorAlignmentResult::support_mask) match the
// true floor, for diagnosing the fit against ground truth (`padepth eval --align floor|floor_scale`).
//
// The true floor from ground truth and the TRUE pose: pixel (u, v) of a downward ray (s = g . K^-1 (u,
// v, 1) > 0, CONVENTIONS.md) is floor where |ln(z s / h)| < tolerance, z the ground-truth z-depth: the
// point lies on the plane h below the camera (for generated data the renderer's depth is exact, so a
// tolerance of 1 % separates the floor from anything standing on it by more than 1 % of h).
//
// Core only (OpenCV, Eigen, std).
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

struct FloorMaskAgreement {
  int floor_pixels = 0;     ///< true floor pixels in the map
  int mask_pixels = 0;      ///< pixels in the mask
  int both = 0;             ///< mask pixels on the true floor
  double floor_fraction = 0.0;  ///< floor_pixels / all pixels
  double precision = 0.0;   ///< both / mask_pixels (NaN without mask pixels)
  double recall = 0.0;      ///< both / floor_pixels (NaN without floor pixels)
};

/// mask: CV_8UC1 (non-zero = taken for floor), may be empty (no pixel taken); gt: CV_32FC1 z-depth, m
/// (NaN invalid), at `intrinsics`' size, the size of a non-empty mask. floor (optional): set to the
/// true floor, CV_8UC1, 1 on floor pixels. Throws InputError for wrong types or sizes, a non-finite
/// pose or a tolerance <= 0.
FloorMaskAgreement floorMaskAgreement(const cv::Mat& mask, const cv::Mat& gt, const CameraIntrinsics& intrinsics,
                                      const CameraPose& truth, double tolerance = 0.01, cv::Mat* floor = nullptr);

}  // namespace pose_aware_depth
