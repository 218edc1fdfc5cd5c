#pragma once
// Pinhole intrinsics of a rectified image and the image operations that change them.
//
// Conventions (CONVENTIONS.md): pixel (u, v) = (column, row) with integer pixel centres,
// K = [fx 0 cx; 0 fy cy; 0 0 1] in pixels, camera frame = ROS optical frame (x right, y down, z fwd).
#include <string>

#include <Eigen/Core>

namespace pose_aware_depth {

/// An axis-aligned pixel rectangle: columns [x, x + width), rows [y, y + height).
struct PixelRect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

struct CameraIntrinsics {
  double fx = 0.0;  ///< focal length along u, pixels
  double fy = 0.0;  ///< focal length along v, pixels
  double cx = 0.0;  ///< principal point column, pixels
  double cy = 0.0;  ///< principal point row, pixels
  int width = 0;    ///< image width, pixels
  int height = 0;   ///< image height, pixels

  /// Square pixels (fx = fy = f) and a centred principal point cx = (W - 1) / 2, cy = (H - 1) / 2.
  static CameraIntrinsics centred(int width, int height, double f);

  /// Empty when usable; otherwise a sentence naming the offending field (fx, fy > 0 and finite,
  /// cx, cy finite, width, height > 0).
  std::string problem() const;
  /// Throws InputError "<what>: <problem>" unless problem() is empty.
  void validate(const std::string& what = "camera intrinsics") const;

  Eigen::Matrix3d K() const;
  Eigen::Matrix3d Kinv() const;

  /// Intrinsics after resizing to new_width x new_height with pixel-centre alignment
  /// (cv::resize INTER_LINEAR / INTER_AREA / INTER_NEAREST_EXACT):
  /// fx' = fx * sx, cx' = (cx + 0.5) * sx - 0.5, sx = W' / W; the same along v.
  CameraIntrinsics resized(int new_width, int new_height) const;

  /// Intrinsics of the sub-image `rect` (principal point shifted by the crop offset).
  CameraIntrinsics cropped(const PixelRect& rect) const;

  /// Intrinsics after mirroring the image left-right: cx' = W - 1 - cx (exact for any cx).
  /// The camera's roll changes sign as well: see flipRoll() in flip_augmentation.h.
  CameraIntrinsics flippedHorizontally() const;
};

/// The largest centred rectangle of a width x height image whose aspect ratio is
/// aspect_width : aspect_height. Throws InputError for non-positive sizes.
/// Odd leftovers go to the right / bottom (the offset is floor(excess / 2)).
PixelRect centreCropToAspect(int width, int height, int aspect_width, int aspect_height);

}  // namespace pose_aware_depth
