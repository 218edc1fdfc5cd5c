#include "pose_aware_depth/core/evaluation/depth_metrics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace {

// delta thresholds 1.25^k: exact in binary floating point.
constexpr double kDeltaThresholds[3] = {1.25, 1.25 * 1.25, 1.25 * 1.25 * 1.25};

// Finite and positive: ln d and d / g are defined.
inline bool isCoveringPrediction(double d) { return std::isfinite(d) && d > 0.0; }

// Plain double sums of one frame (see the header's precision note).
struct FrameSums {
  std::int64_t valid = 0;
  std::int64_t covered = 0;
  double abs_rel = 0.0, sq_rel = 0.0, sq_err = 0.0, sq_log = 0.0;
  std::int64_t delta_hits[3] = {0, 0, 0};
};

FrameSums sumFrame(const cv::Mat& prediction, const cv::Mat& ground_truth, double min_m, double max_m) {
  FrameSums frame;
  for (int v = 0; v < ground_truth.rows; ++v) {
    const float* gt_row = ground_truth.ptr<float>(v);
    const float* pred_row = prediction.ptr<float>(v);
    FrameSums row;
    for (int u = 0; u < ground_truth.cols; ++u) {
      const double g = gt_row[u];
      if (!(std::isfinite(g) && g >= min_m && g <= max_m)) continue;  // the evaluated range
      ++row.valid;
      const double d = pred_row[u];
      if (!isCoveringPrediction(d)) continue;
      ++row.covered;
      const double diff = d - g;
      const double sq = diff * diff;
      row.abs_rel += std::abs(diff) / g;
      row.sq_rel += sq / g;
      row.sq_err += sq;
      const double log_ratio = std::log(d / g);
      row.sq_log += log_ratio * log_ratio;
      const double ratio = std::max(d / g, g / d);
      for (int k = 0; k < 3; ++k) {
        if (ratio < kDeltaThresholds[k]) ++row.delta_hits[k];
      }
    }
    frame.valid += row.valid;
    frame.covered += row.covered;
    frame.abs_rel += row.abs_rel;
    frame.sq_rel += row.sq_rel;
    frame.sq_err += row.sq_err;
    frame.sq_log += row.sq_log;
    for (int k = 0; k < 3; ++k) frame.delta_hits[k] += row.delta_hits[k];
  }
  return frame;
}

DepthErrorMetrics metricsFromSums(std::int64_t n, double abs_rel, double sq_rel, double sq_err,
                                  double sq_log, const std::int64_t* delta_hits) {
  DepthErrorMetrics m;
  if (n <= 0) return m;  // all NaN
  const double count = static_cast<double>(n);
  m.abs_rel = abs_rel / count;
  m.sq_rel = sq_rel / count;
  m.rmse = std::sqrt(sq_err / count);
  m.rms_log = std::sqrt(sq_log / count);
  m.delta1 = static_cast<double>(delta_hits[0]) / count;
  m.delta2 = static_cast<double>(delta_hits[1]) / count;
  m.delta3 = static_cast<double>(delta_hits[2]) / count;
  return m;
}

std::array<double, 7> asArray(const DepthErrorMetrics& m) {
  return {m.abs_rel, m.sq_rel, m.rmse, m.rms_log, m.delta1, m.delta2, m.delta3};
}

DepthErrorMetrics fromArray(const std::array<double, 7>& a) {
  DepthErrorMetrics m;
  m.abs_rel = a[0];
  m.sq_rel = a[1];
  m.rmse = a[2];
  m.rms_log = a[3];
  m.delta1 = a[4];
  m.delta2 = a[5];
  m.delta3 = a[6];
  return m;
}

std::string sizeText(const cv::Mat& m) {
  std::ostringstream s;
  s << m.cols << "x" << m.rows;
  return s.str();
}

void checkImage(const cv::Mat& image, const char* what) {
  if (image.empty()) {
    throw InputError(std::string("depth metrics: the ") + what +
                     " image is empty; pass a CV_32FC1 depth image in metres");
  }
  if (image.type() != CV_32FC1) {
    throw InputError(std::string("depth metrics: the ") + what + " image has type " +
                     cv::typeToString(image.type()) +
                     ", expected CV_32FC1 (float metres, NaN where invalid); convert it first");
  }
}

void checkPoseField(double value, const char* name) {
  if (!std::isfinite(value)) {
    std::ostringstream s;
    s << "depth metrics: the frame's true pose has a non-finite " << name << " (" << value
      << "); every evaluated frame needs its true pitch, roll and height, which the breakdowns bin";
    throw InputError(s.str());
  }
}

using depth_metrics_detail::GroupSums;

DepthMetricsGroup groupResult(const GroupSums& sums) {
  DepthMetricsGroup g;
  const auto& p = sums.pixels;
  g.pooled = metricsFromSums(p.covered, p.abs_rel.value(), p.sq_rel.value(), p.sq_err.value(),
                             p.sq_log.value(), p.delta_hits.data());
  g.frames_used = sums.frames_used;
  g.frames_skipped = sums.frames_skipped;
  g.frames_without_coverage = sums.frames_without_coverage;
  g.frames_in_per_image_mean = sums.frames_used - sums.frames_without_coverage;
  if (g.frames_in_per_image_mean > 0) {
    std::array<double, 7> mean;
    for (std::size_t i = 0; i < mean.size(); ++i) {
      mean[i] = sums.per_image[i].value() / static_cast<double>(g.frames_in_per_image_mean);
    }
    g.per_image_mean = fromArray(mean);
  }
  g.valid_pixels = p.valid;
  g.covered_pixels = p.covered;
  if (p.valid > 0) g.coverage = static_cast<double>(p.covered) / static_cast<double>(p.valid);
  return g;
}

std::vector<DepthMetricsBin> binsResult(PoseAxis axis, const std::map<int, GroupSums>& bins) {
  std::vector<DepthMetricsBin> out;
  out.reserve(bins.size());
  for (const auto& [bin, sums] : bins) {
    DepthMetricsBin b;
    b.axis = axis;
    b.bin = bin;
    b.label = poseBinLabel(axis, bin);
    b.stats = groupResult(sums);
    out.push_back(std::move(b));
  }
  return out;
}

nlohmann::json numberOrNull(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

void mergeBins(std::map<int, GroupSums>* into, const std::map<int, GroupSums>& from) {
  for (const auto& [bin, sums] : from) (*into)[bin].add(sums);
}

}  // namespace

namespace depth_metrics_detail {

void CompensatedSum::add(double x) {
  // Neumaier's variant of Kahan summation: the lost low-order part goes into compensation_ whichever
  // operand is larger.
  const double t = sum_ + x;
  if (std::abs(sum_) >= std::abs(x)) {
    compensation_ += (sum_ - t) + x;
  } else {
    compensation_ += (x - t) + sum_;
  }
  sum_ = t;
}

void CompensatedSum::add(const CompensatedSum& other) {
  add(other.sum_);
  add(other.compensation_);
}

void PixelSums::add(const PixelSums& other) {
  valid += other.valid;
  covered += other.covered;
  abs_rel.add(other.abs_rel);
  sq_rel.add(other.sq_rel);
  sq_err.add(other.sq_err);
  sq_log.add(other.sq_log);
  for (int k = 0; k < 3; ++k) delta_hits[k] += other.delta_hits[k];
}

void GroupSums::add(const GroupSums& other) {
  pixels.add(other.pixels);
  for (std::size_t i = 0; i < per_image.size(); ++i) per_image[i].add(other.per_image[i]);
  frames_used += other.frames_used;
  frames_skipped += other.frames_skipped;
  frames_without_coverage += other.frames_without_coverage;
}

}  // namespace depth_metrics_detail

void DepthMetricsAccumulator::addFrame(const cv::Mat& prediction, const cv::Mat& ground_truth,
                                       const CameraPose& true_pose) {
  // Validate everything before touching the sums, so a throw leaves the accumulator as it was.
  checkImage(prediction, "prediction");
  checkImage(ground_truth, "ground truth");
  if (prediction.size() != ground_truth.size()) {
    throw InputError("depth metrics: prediction is " + sizeText(prediction) +
                     " (W x H) but ground truth is " + sizeText(ground_truth) +
                     "; resize the prediction back to the ground truth's resolution "
                     "(CONVENTIONS.md: evaluation at the ground truth's own resolution)");
  }
  checkPoseField(true_pose.pitch, "pitch");
  checkPoseField(true_pose.roll, "roll");
  checkPoseField(true_pose.height, "height");
  const int pitch_bin = poseBin(PoseAxis::kPitch, true_pose.pitch);
  const int roll_bin = poseBin(PoseAxis::kRoll, true_pose.roll);
  const int height_bin = poseBin(PoseAxis::kHeight, true_pose.height);

  const FrameSums f = sumFrame(prediction, ground_truth, min_m_, max_m_);
  GroupSums frame;
  if (f.valid == 0) {
    frame.frames_skipped = 1;
  } else {
    frame.frames_used = 1;
    auto& p = frame.pixels;
    p.valid = f.valid;
    p.covered = f.covered;
    p.abs_rel.add(f.abs_rel);
    p.sq_rel.add(f.sq_rel);
    p.sq_err.add(f.sq_err);
    p.sq_log.add(f.sq_log);
    for (int k = 0; k < 3; ++k) p.delta_hits[k] = f.delta_hits[k];
    if (f.covered == 0) {
      frame.frames_without_coverage = 1;
    } else {
      const auto m = asArray(
          metricsFromSums(f.covered, f.abs_rel, f.sq_rel, f.sq_err, f.sq_log, f.delta_hits));
      for (std::size_t i = 0; i < m.size(); ++i) frame.per_image[i].add(m[i]);
    }
  }
  overall_.add(frame);
  pitch_[pitch_bin].add(frame);
  roll_[roll_bin].add(frame);
  height_[height_bin].add(frame);
}

void DepthMetricsAccumulator::merge(const DepthMetricsAccumulator& other) {
  if (&other == this) {
    const DepthMetricsAccumulator copy = other;
    merge(copy);
    return;
  }
  if (other.min_m_ != min_m_ || other.max_m_ != max_m_) {
    std::ostringstream m;
    m << "cannot merge depth metrics over [" << other.min_m_ << ", " << other.max_m_ << "] m into ones over ["
      << min_m_ << ", " << max_m_ << "] m (evaluate both with the same depth range)";
    throw InputError(m.str());
  }
  overall_.add(other.overall_);
  mergeBins(&pitch_, other.pitch_);
  mergeBins(&roll_, other.roll_);
  mergeBins(&height_, other.height_);
}

DepthMetricsAccumulator::DepthMetricsAccumulator(double min_m, double max_m) : min_m_(min_m), max_m_(max_m) {
  if (!(std::isfinite(min_m) && std::isfinite(max_m) && min_m > 0 && max_m > min_m)) {
    std::ostringstream m;
    m << "depth metrics: evaluated range [" << min_m << ", " << max_m << "] m must satisfy 0 < min < max";
    throw InputError(m.str());
  }
}

std::int64_t DepthMetricsAccumulator::frameCount() const {
  return overall_.frames_used + overall_.frames_skipped;
}

DepthMetricsResult DepthMetricsAccumulator::result() const {
  DepthMetricsResult r;
  r.depth_min_m = min_m_;
  r.depth_max_m = max_m_;
  r.overall = groupResult(overall_);
  r.pitch_bins = binsResult(PoseAxis::kPitch, pitch_);
  r.roll_bins = binsResult(PoseAxis::kRoll, roll_);
  r.height_bins = binsResult(PoseAxis::kHeight, height_);
  return r;
}

const std::vector<DepthMetricsBin>& DepthMetricsResult::bins(PoseAxis axis) const {
  switch (axis) {
    case PoseAxis::kPitch: return pitch_bins;
    case PoseAxis::kRoll: return roll_bins;
    case PoseAxis::kHeight: return height_bins;
  }
  return pitch_bins;
}

nlohmann::json depthErrorMetricsToJson(const DepthErrorMetrics& m) {
  nlohmann::json j;
  j["abs_rel"] = numberOrNull(m.abs_rel);
  j["sq_rel"] = numberOrNull(m.sq_rel);
  j["rmse"] = numberOrNull(m.rmse);
  j["rms_log"] = numberOrNull(m.rms_log);
  j["delta1"] = numberOrNull(m.delta1);
  j["delta2"] = numberOrNull(m.delta2);
  j["delta3"] = numberOrNull(m.delta3);
  return j;
}

nlohmann::json depthMetricsGroupToJson(const DepthMetricsGroup& g) {
  nlohmann::json j;
  j["pooled"] = depthErrorMetricsToJson(g.pooled);
  j["per_image_mean"] = depthErrorMetricsToJson(g.per_image_mean);
  j["coverage"] = numberOrNull(g.coverage);
  j["valid_pixels"] = g.valid_pixels;
  j["covered_pixels"] = g.covered_pixels;
  j["frames_used"] = g.frames_used;
  j["frames_skipped"] = g.frames_skipped;
  j["frames_without_coverage"] = g.frames_without_coverage;
  j["frames_in_per_image_mean"] = g.frames_in_per_image_mean;
  return j;
}

nlohmann::json DepthMetricsResult::toJson() const {
  nlohmann::json j = depthMetricsGroupToJson(overall);
  j["depth_range_m"] = {depth_min_m, depth_max_m};
  j["headline"] = "pooled";
  nlohmann::json breakdown;
  breakdown["binned_by"] = "true pose";
  for (PoseAxis axis : {PoseAxis::kPitch, PoseAxis::kRoll, PoseAxis::kHeight}) {
    nlohmann::json list = nlohmann::json::array();
    for (const DepthMetricsBin& b : bins(axis)) {
      nlohmann::json e = depthMetricsGroupToJson(b.stats);
      e["bin"] = b.bin;
      e["label"] = b.label;
      e["lower"] = poseBinLowerEdge(axis, b.bin);
      e["upper"] = poseBinLowerEdge(axis, b.bin + 1);
      e["unit"] = axis == PoseAxis::kHeight ? "m" : "deg";
      list.push_back(std::move(e));
    }
    breakdown[poseAxisName(axis)] = std::move(list);
  }
  j["breakdown"] = std::move(breakdown);
  return j;
}

}  // namespace pose_aware_depth
