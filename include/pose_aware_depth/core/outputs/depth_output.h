#pragma once
// What a depth network's output means (the model contract's `output.kind`) and the affine alignments
// that turn a relative output into metres.
//
//   metric_depth            z-depth in metres (the project's own models, after de-normalisation)
//   relative_depth          z-depth up to an unknown scale:           z = scale * raw
//   relative_inverse_depth  inverse depth (disparity) up to an unknown scale and shift (MiDaS, DPT,
//                           Depth Anything relative): 1 / z = scale * raw + shift
// A DepthAlignment holds (scale, shift); for metric and relative depth the shift is 0 and z = scale *
// raw (for a metric model the scale is a correction factor, 1 = none). Units: scale is m per raw unit
// (depth kinds) or 1/m per raw unit (inverse kind), shift is 1/m.
//
// Core only (OpenCV, std): shared by the predictor, the floor alignment and the evaluation engine.
#include <cstddef>
#include <string>

#include <opencv2/core.hpp>

namespace pose_aware_depth {

enum class DepthOutputKind { kMetricDepth, kRelativeDepth, kRelativeInverseDepth };

/// "metric_depth", "relative_depth", "relative_inverse_depth".
const char* depthOutputKindName(DepthOutputKind kind);
/// Inverse of depthOutputKindName; throws InputError naming the three accepted values.
DepthOutputKind parseDepthOutputKind(const std::string& name);
inline bool isRelative(DepthOutputKind k) { return k != DepthOutputKind::kMetricDepth; }
/// True for the kind whose alignment has a shift (relative_inverse_depth).
inline bool alignmentHasShift(DepthOutputKind k) { return k == DepthOutputKind::kRelativeInverseDepth; }

struct DepthAlignment {
  double scale = 1.0;  ///< see the header comment for units
  double shift = 0.0;  ///< 1/m; 0 except for relative_inverse_depth
};

/// The alignment that maps raw output to metres without any fit: identity for metric and relative
/// depth, 1 / z = raw for inverse depth (a useless but well-defined "unaligned" figure).
inline DepthAlignment identityAlignment() { return DepthAlignment{}; }

/// Applies an alignment to a raw output map (CV_32FC1, any size). metric_depth: z = scale * raw, not
/// clamped (the model's own range). Relative kinds: z from the formulas above, clamped to
/// [min_depth_m, max_depth_m] (the contract's range, what they are scored on); NaN where raw is not
/// finite or the aligned depth / disparity is not positive. invalid (optional): counts the finite raw
/// pixels that became NaN (non-positive) plus the non-finite raw pixels.
cv::Mat applyDepthAlignment(const cv::Mat& raw, DepthOutputKind kind, const DepthAlignment& alignment,
                            double min_depth_m, double max_depth_m, std::size_t* invalid = nullptr);

/// Per-image oracle alignments from ground truth (the monocular-depth literature's evaluation
/// protocol; they measure structure only, never deployable):
///   kMedian: depth kinds: scale = median(gt) / median(z); inverse kind: median and mean absolute
///            deviation of disparity matched to the ground truth's (Ranftl et al., MiDaS, TPAMI 2022).
///   kLeastSquares: depth kinds: scale minimising sum (scale z - gt)^2; inverse kind: scale and shift
///            minimising sum (scale raw + shift - 1 / gt)^2.
enum class OracleAlignment { kMedian, kLeastSquares };

/// raw: the raw output at the ground truth's resolution (CV_32FC1, NaN outside the crop); gt: CV_32FC1
/// metres. Fits on pixels with gt finite in [min_depth_m, max_depth_m] and raw usable (finite, and
/// > 0 for the depth kinds). Returns false (alignment untouched) when fewer than 2 such pixels exist or
/// the fit is degenerate (no spread, non-positive scale); `reason` (optional) then says which, in words,
/// and `no_ground_truth` (optional) is set when the frame had fewer than 2 ground-truth pixels in range
/// at all (not a refusal of the fit: there was nothing to fit).
bool oracleAlignment(const cv::Mat& raw, const cv::Mat& gt, DepthOutputKind kind, OracleAlignment method,
                     double min_depth_m, double max_depth_m, DepthAlignment* alignment,
                     std::string* reason = nullptr, bool* no_ground_truth = nullptr);

}  // namespace pose_aware_depth
