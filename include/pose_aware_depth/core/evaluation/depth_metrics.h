#pragma once
// Depth evaluation metrics (CONVENTIONS.md, "Depth targets, evaluation and binning"), accumulated
// one image at a time and mergeable across threads.
//
// Per image: prediction d and ground truth g, both CV_32FC1 in metres at the ground truth's own
// resolution (resize the prediction back first), ground truth NaN where invalid.
//   valid pixel    : g finite and within the evaluated range [min, max], ends included; by default
//                    [kMinDepthM, kMaxDepthM] = [1, 10] m (isValidDepthTarget, the paper's training
//                    range); `padepth eval --depth-range` scores another one (e.g. a model's own
//                    [0.25, 10] m, or its near range 0.25-1 m on its own).
//   covered pixel  : a valid pixel whose d is finite AND > 0. Non-finite predictions are uncovered
//                    (CONVENTIONS.md); so are non-positive finite ones, because ln d and d / g are
//                    undefined or meaningless for them (a de-normalised model output is >= 1 m, so
//                    this only happens with broken input). Uncovered pixels lower the coverage figure
//                    and are excluded from every error metric.
//   frame skipped  : no valid pixel at all; counted, contributes nothing else.
//   frame used     : at least one valid pixel. A used frame without any covered pixel has undefined
//                    per-image metrics: it counts in coverage and in frames_without_coverage, and is
//                    left out of the per-image means (frames_in_per_image_mean says how many remain).
// Metrics over covered pixels (n of them):
//   AbsRel = mean |d - g| / g            SqRel  = mean (d - g)^2 / g
//   RMSE   = sqrt(mean (d - g)^2)        RMSlog = sqrt(mean (ln d - ln g)^2)
//   delta_k = fraction with max(d / g, g / d) < 1.25^k, k = 1, 2, 3 (a fraction in [0, 1]).
// Pooled ("pooled", the headline, as in the paper): every covered pixel of every frame weighs the
// same. Per-image mean ("per_image_mean"): each frame's metric computed on its own pixels, then the
// plain mean over frames (so RMSE there is the mean of per-frame RMSEs).
// Breakdowns: the same figures per pitch, roll and height bin (pose_bins.h) of the frame's TRUE pose.
//
// Precision: all arithmetic is in double. Inside a frame each row is summed on its own and the row
// sums are added into the frame's sums (rows are at most a few thousand pixels, so a plain sum is far
// below float resolution of the inputs). Across frames, and in merge(), the frame sums are added with
// Neumaier compensated summation, so the result does not depend on how frames were split over
// accumulators or in which order partial accumulators were merged, up to ~1 ulp of the totals
// (test_depth_metrics.cpp measures it). Pixel and frame counts are exact 64-bit integers.
//
// Undefined values (no covered pixel in a group) are NaN in the structs and null in the JSON.
//
// Thread use: one accumulator per thread, then merge(); an accumulator itself is not synchronised.
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/geometry/pose_bins.h"

namespace pose_aware_depth {

namespace depth_metrics_detail {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

/// The seven error metrics of one group of pixels; NaN where undefined (no covered pixel).
struct DepthErrorMetrics {
  double abs_rel = depth_metrics_detail::kNaN;
  double sq_rel = depth_metrics_detail::kNaN;
  double rmse = depth_metrics_detail::kNaN;     ///< m
  double rms_log = depth_metrics_detail::kNaN;
  double delta1 = depth_metrics_detail::kNaN;   ///< fraction in [0, 1], threshold 1.25
  double delta2 = depth_metrics_detail::kNaN;   ///< threshold 1.25^2
  double delta3 = depth_metrics_detail::kNaN;   ///< threshold 1.25^3
};

/// Everything reported for one set of frames (the whole test set, or one pose bin).
struct DepthMetricsGroup {
  DepthErrorMetrics pooled;          ///< over all covered pixels of the group (headline)
  DepthErrorMetrics per_image_mean;  ///< mean over frames_in_per_image_mean frames
  std::int64_t valid_pixels = 0;     ///< finite ground truth in [1, 10] m
  std::int64_t covered_pixels = 0;   ///< valid and with a finite, positive prediction
  double coverage = depth_metrics_detail::kNaN;  ///< covered / valid; NaN when valid_pixels == 0
  std::int64_t frames_used = 0;      ///< frames with at least one valid pixel
  std::int64_t frames_skipped = 0;   ///< frames with no valid pixel
  std::int64_t frames_without_coverage = 0;   ///< used frames with no covered pixel
  std::int64_t frames_in_per_image_mean = 0;  ///< frames_used - frames_without_coverage
};

/// One pose bin of a breakdown.
struct DepthMetricsBin {
  PoseAxis axis = PoseAxis::kPitch;
  int bin = 0;                ///< poseBin(axis, true value)
  std::string label;          ///< poseBinLabel(axis, bin), e.g. "[90, 100) deg"
  DepthMetricsGroup stats;
};

struct DepthMetricsResult {
  double depth_min_m = 1.0;   ///< the evaluated range, m (the accumulator's)
  double depth_max_m = 10.0;
  DepthMetricsGroup overall;
  /// Bins that received at least one frame (used or skipped), ascending bin index.
  std::vector<DepthMetricsBin> pitch_bins;
  std::vector<DepthMetricsBin> roll_bins;
  std::vector<DepthMetricsBin> height_bins;

  const std::vector<DepthMetricsBin>& bins(PoseAxis axis) const;

  /// Labelled JSON:
  /// { "depth_range_m": [min, max] (the evaluated range), "headline": "pooled",
  ///   "pooled": {"abs_rel", "sq_rel", "rmse" (m), "rms_log", "delta1", "delta2", "delta3"},
  ///   "per_image_mean": {same keys}, "coverage", "valid_pixels", "covered_pixels",
  ///   "frames_used", "frames_skipped", "frames_without_coverage", "frames_in_per_image_mean",
  ///   "breakdown": {"binned_by": "true pose",
  ///                 "pitch": [{"bin": 9, "label": "[90, 100) deg", "lower": 90, "upper": 100,
  ///                            "unit": "deg", "pooled": {...}, "per_image_mean": {...},
  ///                            "coverage", ..., "frames_used", ...}, ...],
  ///                 "roll": [...], "height": [...] } }
  /// NaN values are written as null.
  nlohmann::json toJson() const;
};

/// Labelled JSON of one group / one metrics set (the building blocks of toJson()).
nlohmann::json depthErrorMetricsToJson(const DepthErrorMetrics& m);
nlohmann::json depthMetricsGroupToJson(const DepthMetricsGroup& g);

/// Implementation detail of DepthMetricsAccumulator (its members); not part of the API.
namespace depth_metrics_detail {
/// Neumaier compensated sum: adding partial sums in any grouping gives the same total to ~1 ulp.
class CompensatedSum {
 public:
  void add(double x);
  void add(const CompensatedSum& other);
  double value() const { return sum_ + compensation_; }

 private:
  double sum_ = 0.0;
  double compensation_ = 0.0;
};
struct PixelSums {
  std::int64_t valid = 0;
  std::int64_t covered = 0;
  CompensatedSum abs_rel, sq_rel, sq_err, sq_log;  ///< sums over covered pixels
  std::array<std::int64_t, 3> delta_hits{{0, 0, 0}};
  void add(const PixelSums& other);
};
struct GroupSums {
  PixelSums pixels;
  /// Sums, over frames with coverage, of each frame's own metric (DepthErrorMetrics order).
  std::array<CompensatedSum, 7> per_image;
  std::int64_t frames_used = 0;
  std::int64_t frames_skipped = 0;
  std::int64_t frames_without_coverage = 0;
  void add(const GroupSums& other);
};
}  // namespace depth_metrics_detail

class DepthMetricsAccumulator {
 public:
  /// Scores ground truth in [1, 10] m (isValidDepthTarget).
  DepthMetricsAccumulator() = default;
  /// Scores ground truth in [min_m, max_m] m. Throws InputError unless 0 < min_m < max_m (finite).
  DepthMetricsAccumulator(double min_m, double max_m);

  /// Adds one frame. prediction and ground_truth: CV_32FC1, metres, same size, non-empty;
  /// true_pose: the frame's true pitch, roll (rad) and height (m), finite, used only for binning.
  /// Throws InputError (naming both sizes / the type / the pose field) and leaves the accumulator
  /// unchanged on bad input.
  void addFrame(const cv::Mat& prediction, const cv::Mat& ground_truth, const CameraPose& true_pose);

  /// Adds another accumulator's frames: afterwards this equals one accumulator fed both frame sets
  /// (up to the summation rounding described above). `other` may be *this. Throws InputError when
  /// the two score different depth ranges.
  void merge(const DepthMetricsAccumulator& other);

  /// Frames seen so far (used + skipped).
  std::int64_t frameCount() const;

  DepthMetricsResult result() const;

 private:
  double min_m_ = 1.0;   ///< evaluated range, m
  double max_m_ = 10.0;
  depth_metrics_detail::GroupSums overall_;
  std::map<int, depth_metrics_detail::GroupSums> pitch_, roll_, height_;
};

}  // namespace pose_aware_depth
