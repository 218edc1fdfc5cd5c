#pragma once
// The pose-breakdown figure of `padepth eval` and `padepth bag-eval`, in the manner of Figure 4 of
// "Camera Pose Matters" (Zhao, Kong, Fowlkes, CVPR 2021): the test set's pose histogram as grey bars
// (frames per bin, right axis) with one line + marker series per model showing an error metric per
// bin (left axis). Drawn with OpenCV only (imgproc, imgcodecs); no plotting library.
//
// The input is plain data so any tool can draw it: bins in display order, one label and one count per
// bin, and per series one value per bin. A NaN value means "no value in this bin" (nothing scored
// there): the marker is left out and the line is broken at that bin.
//
// Layout at the default 1000 x 600: title on top, legend in the top-left of the plot area, bin labels
// under the x axis (turned vertical when they do not fit side by side, thinned when even that is too
// tight), "nice" ticks (1, 2, 5 x 10^k) on both y axes. The left axis starts at 0 unless a value is
// negative. Everything scales with the image height, so a 2000 x 1200 figure is the same picture.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/evaluation/depth_metrics.h"
#include "pose_aware_depth/core/geometry/pose_bins.h"

namespace pose_aware_depth {

struct BreakdownSeries {
  std::string name;            ///< legend entry, e.g. the model's file name
  std::vector<double> values;  ///< one per bin (BreakdownPlotData::bin_labels order); NaN = none
};

struct BreakdownPlotData {
  std::string title;                   ///< e.g. "AbsRel per pitch bin (binned by the true pose)"
  std::string x_label;                 ///< e.g. "camera pitch (deg)"
  std::string y_label;                 ///< the metric, e.g. "AbsRel" or "RMSE (m)"
  std::string count_label = "frames";  ///< right axis, and the bars' legend entry
  std::vector<std::string> bin_labels; ///< one per bin, left to right, e.g. "[90, 100)"
  std::vector<double> counts;          ///< bar heights (frames per bin), finite and >= 0
  std::vector<BreakdownSeries> series; ///< zero or more; at most kMaxBreakdownSeries
};

/// Distinct colours available; more series than this is an error (the figure would be unreadable).
constexpr int kMaxBreakdownSeries = 8;

struct BreakdownPlotOptions {
  int width = 1000;   ///< pixels, >= 400
  int height = 600;   ///< pixels, >= 300
};

/// Throws InputError naming the field and the fix unless: at least one bin, counts and every series'
/// values have one entry per bin, counts finite and >= 0, values finite or NaN (never +-inf), at most
/// kMaxBreakdownSeries series, and the options' size within the limits above.
void validateBreakdownPlotData(const BreakdownPlotData& data, const BreakdownPlotOptions& options = {});

/// Draws the figure: CV_8UC3 in OpenCV's BGR order (ready for cv::imwrite), white background.
cv::Mat renderBreakdownPlot(const BreakdownPlotData& data, const BreakdownPlotOptions& options = {});

/// Draws the figure and writes it as PNG. `path` must end in ".png"; throws InputError naming the path
/// when it does not, or when the file cannot be written (missing folder, permissions).
void writeBreakdownPlot(const std::string& path, const BreakdownPlotData& data,
                        const BreakdownPlotOptions& options = {});

/// The metrics a breakdown figure can show (pooled figures of each bin).
enum class BreakdownMetric { kAbsRel, kSqRel, kRmse, kRmsLog, kDelta1, kDelta2, kDelta3 };

/// "abs_rel", "sq_rel", "rmse", "rms_log", "delta1", "delta2", "delta3" (the keys of
/// depthErrorMetricsToJson) and their parse (InputError listing the names otherwise).
const char* breakdownMetricName(BreakdownMetric metric);
BreakdownMetric parseBreakdownMetric(const std::string& name);
/// Axis text: "AbsRel", "SqRel (m)", "RMSE (m)", "RMSlog", "delta < 1.25", ...
std::string breakdownMetricAxisLabel(BreakdownMetric metric);
/// The pooled value of `metric` in a group.
double breakdownMetricValue(const DepthErrorMetrics& metrics, BreakdownMetric metric);

/// Plot data from evaluation results of the same test set (one series per result, named by `names`):
/// bins run contiguously from the lowest to the highest bin any result has on `axis` (empty ones
/// included, count 0); a series has NaN where its result has no such bin or the metric is undefined
/// there. No bin at all (no frames) gives empty bin_labels, which the renderer rejects. Counts (bars) are the frames (used + skipped) of the
/// first result, the reference test set. Bin labels are poseBinLabel() without the unit, which goes to
/// the x label. Throws InputError when names and results differ in length or no result is given.
BreakdownPlotData breakdownPlotData(PoseAxis axis, BreakdownMetric metric,
                                    const std::vector<std::string>& names,
                                    const std::vector<const DepthMetricsResult*>& results);

}  // namespace pose_aware_depth
