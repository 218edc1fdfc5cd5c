#pragma once
// The CPP encoder ("Camera Pose Matters", Zhao et al., CVPR 2021): turns a camera pose prior
// (pitch, roll, height) into a per-pixel pose map that the depth network reads beside the RGB image.
//
// Definition (CONVENTIONS.md, "CPP encoding"): the camera sits in an empty room, an infinite floor h
// below it and an infinite ceiling at height C above the floor. For pixel (u, v) (integer pixel
// centres, u = column, v = row) let r = K^-1 (u, v, 1)^T (r_z = 1) and s = g . r, g = unit gravity
// in the camera optical frame (x right, y down, z forward). Then
//   s > 0 (ray hits the floor):   M = h / s          s < 0 (ray hits the ceiling): M = (C - h) / (-s)
//   s = 0:                        M = +inf
// M is the z-depth (metres) at which the ray meets the room.
//   atan  (default): CPP = atan(M), radians in [0, pi/2]; atan(+inf) = pi/2.
//   clip:            CPP = 2 * min(M, tau) / tau - 1, in [-1, 1]; M = +inf gives 1.
//   naive:           three constant planes 2 * theta / pi - 1, omega / (pi / 2), 2 * h / C - 1
//                    (theta in [-1, 1]; omega spans (-2, 2] for roll in (-pi, pi]; h in [-1, 1] inside).
// Where M would not be positive (h <= 0 on floor rays, h >= C on ceiling rays) the pixel gets the
// fallback value 0 (atan) or -1 (clip) and the status reports the pose as outside the room. Rays with
// s = 0 keep M = +inf (pi/2, resp. 1) even then, as the definition says; but next to the horizon of
// such a pose the value jumps between the two on the last bit of s, so a pixel within rounding of
// s = 0 (|s| ~ 1e-16) may get either.
//
// Layout: planar and channel-major (C x H x W, rows of W floats), i.e. the layout of a CHW tensor:
// 1 plane for atan and clip, 3 planes (theta, omega, h) for naive.
//
// Precision and speed: what depends only on the intrinsics ((v - cy) / fy per row) is cached at
// construction. Per row, s(u) = A (u - u0) is affine in u, so the encoder finds the horizon column u0
// (in double) and works with d = u - u0 in float, which keeps the exact sign of s and a relative error
// of one float ulp (also next to the horizon, where a float s would have an absolute error of ~1e-7).
// The row splits at u0 into a floor side and a ceiling side, and each side into the three intervals of
// a range-reduced float atan (a polynomial fitted for this encoder), so the row loops have neither
// branches nor selects and auto-vectorise (plain SSE2, no -ffast-math). Rows along which s varies by
// less than 1e-17 of itself (always when g_x = 0: roll 0, or pitch exactly 0) are filled from one
// double-precision value.
// Measured maximum |encoder - cppReferenceValue| (double) over sweeps of poses and cameras: 1.4e-7 rad
// for atan and 2.6e-7 for clip, i.e. about the float rounding of the output itself
// (bench/bench_cpp_encoder.cpp prints it; test CppEncoder.FullMapsMatchTheDoubleReference bounds it
// by 5e-7). 320x240 takes ~55 us (atan) and ~18 us (clip) of CPU time on one core of a 2.1 GHz AMD
// EPYC (vCPU).
//
// Thread safety: encode() and encodeInto() are const and use no shared scratch, so one encoder may
// serve several threads.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

enum class CppVariant { kAtan, kClip, kNaive };

/// "atan", "clip", "naive".
const char* cppVariantName(CppVariant variant);
/// Parses "atan", "clip" or "naive"; throws InputError naming the accepted names otherwise.
CppVariant parseCppVariant(const std::string& name);
/// Number of planes the variant produces: 1 (atan, clip) or 3 (naive).
int cppVariantChannels(CppVariant variant);

struct CppEncoderOptions {
  CppVariant variant = CppVariant::kAtan;
  double ceiling_m = 3.0;    ///< C: ceiling height above the floor, metres; finite and > 0
  double clip_tau_m = 20.0;  ///< tau of the clip variant, metres; finite and > 0 (checked for every variant)
};

/// What an encode found out about the pose (not an error: the map is still written).
struct CppEncodeStatus {
  /// The camera height is not strictly inside (0, C): h <= 0 or h >= C. For atan and clip the rays that
  /// would hit the plane on the wrong side got the fallback value; naive planes are written unclamped
  /// (the height plane is then outside [-1, 1]).
  bool outside_room = false;
  /// Pixels that got the fallback value (0 for atan, -1 for clip) because their M was not positive.
  /// Always 0 for naive and whenever outside_room is false.
  std::int64_t fallback_pixels = 0;
};

/// The result of CppEncoder::encode().
struct CppMap {
  /// cppVariantChannels() planes, each CV_32FC1 of height x width. They are views into one contiguous
  /// C x H x W block (plane c starts at planes[0].ptr<float>() + c * H * W), so the whole map can be
  /// copied into a CHW tensor with one memcpy.
  std::vector<cv::Mat> planes;
  CppEncodeStatus status;
};

class CppEncoder {
 public:
  /// Validates the intrinsics and options (InputError naming the input when something is non-finite
  /// or not positive where it must be) and caches the per-column and per-row ray components.
  explicit CppEncoder(const CameraIntrinsics& intrinsics, const CppEncoderOptions& options = {});

  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  const CppEncoderOptions& options() const { return options_; }
  int width() const { return intrinsics_.width; }
  int height() const { return intrinsics_.height; }
  int channels() const { return cppVariantChannels(options_.variant); }
  /// channels() * height() * width(): the number of floats encodeInto() writes.
  std::size_t floatCount() const;

  /// Encodes the pose into a newly allocated map. Any finite pitch and roll (radians) is accepted
  /// (only g matters for atan and clip; naive uses the canonical pitch in [0, pi] and roll in
  /// (-pi, pi] of that g, roll 0 where sin(pitch) < 1e-9, as pitchRollFromGravity() gives them); the
  /// height is in metres above the floor. Throws InputError when pitch, roll or height is non-finite.
  CppMap encode(const CameraPose& pose) const;

  /// The same into a caller-provided buffer (e.g. a tensor's storage) of dst_floats floats, which must
  /// equal floatCount(); layout C x H x W, rows of width() floats, no padding. Throws InputError for a
  /// null buffer or a size mismatch (nothing is written then).
  CppEncodeStatus encodeInto(const CameraPose& pose, float* dst, std::size_t dst_floats) const;

 private:
  CameraIntrinsics intrinsics_;
  CppEncoderOptions options_;
  std::vector<double> ray_y_;   ///< (v - cy) / fy for every row v
  double max_abs_ray_x_ = 0.0;  ///< max over columns of |u - cx| / fx
};

/// The definition evaluated literally in double precision for one pixel (u, v) (plane `channel` for
/// naive): r = K^-1 (u, v, 1) with Eigen, s = g . r, M and the variant's formula. Slow; it is the
/// reference the tests and the benchmark compare the encoder against. Sets *fallback (if given) when
/// the pixel got the outside-the-room fallback value. Same input checks as the encoder.
double cppReferenceValue(const CameraIntrinsics& intrinsics, const CppEncoderOptions& options,
                         const CameraPose& pose, double u, double v, int channel = 0,
                         bool* fallback = nullptr);

}  // namespace pose_aware_depth
