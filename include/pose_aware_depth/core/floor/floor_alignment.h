#pragma once
// Floor-prior alignment: the scale (relative_depth, metric_depth) or the scale and shift in inverse
// depth (relative_inverse_depth) that put a prediction's floor on the floor plane of the pose prior
// (pitch, roll, height; CONVENTIONS.md). Its pooling over time: alignment_filter.h.
//
// Geometry. For pixel (u, v), r = K^-1 (u, v, 1) (r_z = 1) and s = g . r with g the prior's gravity
// (gravityFromPitchRoll). A ray with s > 0 goes down and meets the floor at z-depth h / s, so the
// prior predicts the floor's disparity x = s / h (1/m) at every downward pixel. In disparity space
// every kind is affine on the floor: y = alpha x + beta, with y = 1 / raw for the depth kinds (beta = 0)
// and y = raw for relative_inverse_depth. Along a downward ray nothing lies beyond the floor: counters,
// tables, walls and objects are nearer, so their y lies ABOVE the floor's line. The fit therefore looks
// for the line with the most pixels near it (|ln rho| < inlier_band, rho = aligned depth / floor depth
// = the aligned point's drop below the camera along gravity divided by h) and few pixels beyond it
// (rho > 1 + inlier_band: the aligned point would be under the floor): hypotheses from quantiles of
// y / x (scale only) or from pixel pairs (scale and shift), scored as inliers - 3 x violators on a
// subsample, then refined by iterating the fit on the inliers and the inliers of the fit (median in
// log space for a scale, least squares weighted by 1 / x^2 for scale and shift). A table top at
// height t is a plane too, but its hypothesis puts the real floor under the floor (violators), so it
// loses. Rays going up are used only when the real ceiling height is given (ceiling_height_m; the CPP
// ceiling C is an encoding constant, not a measurement): they meet the ceiling at x = -s / (H - h).
//
// Plane test. A band in depth is not enough: a wall facing the camera at distance D, or a network
// that smears one depth over a region, meets the band in a strip of rows for some scale. On the real
// floor the prediction also RECEDES like the floor: its log-disparity changes across the image at the
// floor's rate. So a candidate supports a hypothesis only where, in addition, the prediction's
// log-disparity gradient along e (the image direction in which the prior's floor disparity falls
// fastest; s is affine in u, v, so e is one direction for the whole image) matches the floor's,
// |b - a| <= gradient_tolerance |a| + gradient_slack, a = d ln x / de, b = d ln(aligned disparity) / de,
// measured on the prediction smoothed by a box filter. It is the test in the prediction's own 3D that
// the supporting points lie on a plane perpendicular to gravity at height h, not just at the right
// distance ray by ray; a per-pixel normal from the prediction would be the other form, but the
// networks' normals were measured too noisy to use (docs/FLOOR_ALIGNMENT.md).
//
// The fit is refused (ok = false, reason and refusal set) when fewer than min_support pixels support
// it: a camera facing a wall or the ceiling, a prior far off, a prediction without a floor, or one that
// is NaN, infinite or constant where the floor should be. Limitation: when no floor is visible at all
// but a large horizontal surface is (a bed or table filling the lower view), that surface is
// indistinguishable from a floor in a relative prediction and is fitted as one (the scale is then off
// by h / (h - surface height)); temporal filtering rides out short such spells. A network that sees a
// floor-like gradient on a wall also fools it: docs/FLOOR_ALIGNMENT.md measures how often.
//
// Core only (Eigen, OpenCV, std). Cost: see docs/PERFORMANCE.md (bench/bench_floor_alignment.cpp).
#include <string>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/floor/alignment_filter.h"
#include "pose_aware_depth/core/outputs/depth_output.h"

namespace pose_aware_depth {

struct FloorAlignmentOptions {
  /// |ln(aligned depth / floor depth)| below this makes a pixel floor support (0.08: an 8 % depth
  /// error; a table 0.4 m high seen from 1.5 m is at ln(1.1 / 1.5) = -0.31, outside).
  double inlier_band = 0.08;
  /// Fewest supporting pixels, as a fraction of the map's pixels (0.02 of 160 x 120 = 384 pixels);
  /// below it the fit is refused.
  double min_support_fraction = 0.02;
  /// Depth range in which the prior's floor is used, m (the model's range: beyond it a metric output
  /// saturates). For the relative kinds only max_depth_m applies: their raw output is not clamped, and
  /// the floor nearest the camera, the best measured, is used down to any distance.
  double min_depth_m = 1.0;
  double max_depth_m = 10.0;
  /// Real ceiling height above the floor, m; NaN or <= 0: ceiling not used (the default).
  double ceiling_height_m = 0.0;
  /// Candidate pixels are taken on a grid of this step when the map is large (0: automatic, so that
  /// about 10000 candidates remain).
  int stride = 0;
  /// Relative spread (std / mean) of the supporting floor disparities below which a shift is not
  /// identifiable (all floor pixels at one distance): the scale-and-shift fit is refused.
  double min_shift_spread = 0.08;
  /// The supporting pixels' floor distances must span at least this ratio (95th / 5th percentile):
  /// a wall facing the camera fits any scale in a band of rows at one distance; a floor recedes.
  double min_distance_ratio = 1.3;
  /// Plane test (see the header comment): relative tolerance on the log-disparity gradient; 0: off.
  double gradient_tolerance = 0.7;
  /// Its absolute slack, in log-disparity per radian of view (divided by the focal length in pixels).
  double gradient_slack_per_rad = 0.45;
  /// With the plane test: the median direction of the prediction's gradient over the support may turn
  /// at most this far from the prior's (0.35 rad = 20 deg); beyond it the prior's roll is wrong.
  double max_tilt_rad = 0.52;
  /// Fill FloorAlignmentResult::support_mask (diagnostics, the confidence's floor factor).
  bool keep_support_mask = false;
};

/// Why a fit was refused, for counting (FloorAlignmentResult::refusal; names from floorRefusalName).
enum class FloorRefusal {
  kNone,              ///< "none": the fit is ok
  kNoHeight,          ///< "height": the prior's height is not positive
  kNoFloorRays,       ///< "no_floor_rays": too few usable pixels whose ray meets the floor in range
  kNoFloorLine,       ///< "no_floor_line": no hypothesis with a positive scale (inverse depth)
  kNonPositiveScale,  ///< "non_positive_scale": the refined fit's scale is not positive
  kLittleSupport,     ///< "little_support": too few pixels support the best floor
  kFacingSurface,     ///< "facing_surface": the support does not recede (a wall facing the camera)
  kNarrowSpread,      ///< "narrow_spread": too narrow a range of distances for a shift
  kTilted,            ///< "tilted": the prediction's floor is turned against the prior's horizon
  kNotFinite,         ///< "not_finite": the fit is not finite
};
const char* floorRefusalName(FloorRefusal r);

struct FloorAlignmentResult {
  bool ok = false;
  FloorRefusal refusal = FloorRefusal::kNone;
  std::string reason;          ///< why the fit was refused (empty when ok)
  DepthAlignment alignment;    ///< valid when ok
  int candidates = 0;          ///< pixels whose ray meets the floor (or ceiling) inside the depth range
  int support = 0;             ///< candidates that support the final fit (band and plane test)
  int band_support = 0;        ///< candidates within the band of the final fit, plane test or not
  int min_support = 0;         ///< the threshold in force, pixels
  double residual_m = 0.0;     ///< RMS of the supporting points' distance to the floor plane, m
  double residual_rel = 0.0;   ///< RMS of ln(aligned depth / floor depth) over the support
  double tilt_rad = 0.0;       ///< median turn of the prediction's floor gradient against the prior's, rad
  int stride = 1;              ///< candidate grid step used
  /// With keep_support_mask: CV_8UC1 at the prediction's size, 1 at the candidates that support the
  /// final fit (also when it is refused for spread or shift), 0 elsewhere; empty otherwise.
  cv::Mat support_mask;
};

/// raw: the network's raw output at model resolution (CV_32FC1), `intrinsics` of that map, prior:
/// the pose prior of the frame. Throws InputError for a wrong map type, intrinsics of another size,
/// or a non-finite prior; an unusable fit is a refusal (ok = false), not an exception.
FloorAlignmentResult alignToFloor(const cv::Mat& raw, const CameraIntrinsics& intrinsics, const CameraPose& prior,
                                  DepthOutputKind kind, const FloorAlignmentOptions& options = {});

}  // namespace pose_aware_depth
