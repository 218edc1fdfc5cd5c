#pragma once
// Depth targets (CONVENTIONS.md "Depth targets, evaluation and binning"): models are trained on depth in
// [kMinDepthM, kMaxDepthM] = [1, 10] m, normalised affinely to [-1, 1] (the network ends in tanh):
//   y' = ((y - 1) / 9 - 0.5) * 2        and back   y = (y' / 2 + 0.5) * 9 + 1.
// So 1 m -> -1, 5.5 m -> 0, 10 m -> 1. Depth outside [1, 10] m cannot be predicted: tell users so.
// Depth here is z-depth in metres, NaN where invalid.
//
// Those free functions are the paper's contract and stay as they are (the shipped demonstrators and
// the paper reproduction use them). A model's contract may record another range and normalisation
// (DepthRange below); the robot models predict [kRobotMinDepthM, kRobotMaxDepthM] = [0.25, 10] m with
// LOG normalisation:
//   y' = ((ln y - ln min) / (ln max - ln min) - 0.5) * 2   and back   y = min * (max / min)^(y' / 2 + 0.5).
// Why log: a mobile robot collides at 0.3-1 m, and an L1 loss on log depth is a relative error, so
// a 10 % error at 0.3 m costs as much as one at 8 m. Linear over [0.25, 10] m would give 0.25-1 m only
// 7.7 % of the output range [-1, 1] (log: 37.6 %) and make a 0.3 m error at 0.5 m cost as little as
// one at 9.5 m.
#include <string>

#include <opencv2/core.hpp>

namespace pose_aware_depth {

constexpr double kMinDepthM = 1.0;   ///< nearest trainable / evaluated depth, m
constexpr double kMaxDepthM = 10.0;  ///< farthest trainable / evaluated depth, m

/// y' = ((y - kMinDepthM) / (kMaxDepthM - kMinDepthM) - 0.5) * 2. Applied as is outside the range
/// (values beyond [-1, 1]); NaN stays NaN, +-inf maps to +-inf.
double normaliseDepth(double depth_m);
/// y = (y' / 2 + 0.5) * (kMaxDepthM - kMinDepthM) + kMinDepthM; NaN stays NaN. Not clamped.
double denormaliseDepth(double normalised);

/// True when a ground-truth depth takes part in the loss and in evaluation: finite and in
/// [kMinDepthM, kMaxDepthM] (both ends included).
bool isValidDepthTarget(double depth_m);

/// Pixel-wise normaliseDepth of a CV_32FC1 image (computed in double, stored as float); NaN stays NaN.
/// Throws InputError naming the image for an empty or non-CV_32FC1 input.
cv::Mat normaliseDepthImage(const cv::Mat& depth_m);
/// Pixel-wise denormaliseDepth of a CV_32FC1 image; NaN stays NaN. Same errors.
cv::Mat denormaliseDepthImage(const cv::Mat& normalised);
/// CV_8UC1 mask, 255 where isValidDepthTarget(depth), 0 elsewhere. Same errors.
cv::Mat depthTargetMask(const cv::Mat& depth_m);

constexpr double kRobotMinDepthM = 0.25;  ///< nearest depth of the robot models, m
constexpr double kRobotMaxDepthM = 10.0;  ///< farthest depth of the robot models, m

/// How metres map to the network's [-1, 1] output over [min, max].
enum class DepthNormalisation {
  kLinear,  ///< y' = ((y - min) / (max - min) - 0.5) * 2 (the paper's)
  kLog,     ///< y' = ((ln y - ln min) / (ln max - ln min) - 0.5) * 2
};
/// "linear" | "log".
const char* depthNormalisationName(DepthNormalisation n);
/// Accepts "linear", "log" and the contract spellings "linear_to_tanh_range", "log_to_tanh_range".
/// Throws InputError naming the valid names.
DepthNormalisation parseDepthNormalisation(const std::string& name);
/// The contract's spelling: "linear_to_tanh_range" | "log_to_tanh_range".
const char* depthNormalisationContractName(DepthNormalisation n);

/// A model's depth range and normalisation. The default is the paper's [1, 10] m, linear (so it
/// equals normaliseDepth / denormaliseDepth / isValidDepthTarget to the last bit).
struct DepthRange {
  double min_m = kMinDepthM;
  double max_m = kMaxDepthM;
  DepthNormalisation normalisation = DepthNormalisation::kLinear;

  static DepthRange paper() { return DepthRange(); }
  /// [0.25, 10] m, log: the robot models' range.
  static DepthRange robot() { return {kRobotMinDepthM, kRobotMaxDepthM, DepthNormalisation::kLog}; }

  /// Metres -> normalised (applied as is outside the range; NaN stays NaN; log of y <= 0 is -inf / NaN).
  double normalise(double depth_m) const;
  /// Normalised -> metres; NaN stays NaN; not clamped.
  double denormalise(double normalised) const;
  /// Finite and in [min_m, max_m], both ends included.
  bool isValidTarget(double depth_m) const;
  /// Throws InputError "<what>: ..." unless 0 < min_m < max_m, both finite.
  void check(const std::string& what) const;
  /// e.g. "[0.25, 10] m, log".
  std::string describe() const;
  bool operator==(const DepthRange& o) const {
    return min_m == o.min_m && max_m == o.max_m && normalisation == o.normalisation;
  }
  bool operator!=(const DepthRange& o) const { return !(*this == o); }
};

/// Parses "MIN,MAX" (metres, e.g. "0.25,10"); throws InputError naming `what` and the expected form
/// for anything else (not two numbers, min <= 0, max <= min, non-finite).
DepthRange parseDepthRangeText(const std::string& text, DepthNormalisation normalisation,
                               const std::string& what);

}  // namespace pose_aware_depth
