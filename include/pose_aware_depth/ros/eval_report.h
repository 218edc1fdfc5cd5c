#pragma once
// Scoring and the report shared by `padepth bag-eval` (offline) and the replay evaluator node (live):
// the same per-frame records, the same metrics.json, report.md and breakdown.png.
//
// Metrics come from the core DepthMetricsAccumulator only (CONVENTIONS.md: ground truth finite and in
// [1, 10] m at its own resolution, pooled headline, per-image means, coverage, breakdowns by the TRUE
// pose); the figure is the core breakdown plot (error per pitch bin over the sequence's pitch
// histogram). Units: metres and radians inside, degrees only in the report fields named *_deg.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/evaluation/depth_metrics.h"
#include "pose_aware_depth/ros/frame_pipeline.h"

namespace pose_aware_depth {

/// Frames and pixels of one model, with the pose it was given against the true pose.
class ModelScore {
 public:
  /// label: short name for tables, topics and the legend (unique within a report); path: model file;
  /// ground truth scored in [min_m, max_m] m (DepthMetricsAccumulator; throws InputError unless
  /// 0 < min_m < max_m).
  ModelScore(std::string label, std::string path, double min_m = 1.0, double max_m = 10.0);

  const std::string& label() const { return label_; }
  const std::string& path() const { return path_; }
  /// Free-form model description for metrics.json (architecture, encoding, contract, ...).
  nlohmann::json& info() { return info_; }
  const nlohmann::json& info() const { return info_; }

  /// Scores one frame: depth (prediction) and ground_truth CV_32FC1 metres of the same size, NaN
  /// invalid; true_pose finite (binning); prior = what the model was given (null: nothing, e.g. an
  /// RGB-only model or a live run without pose_prior). Appends the per-frame record. Throws
  /// InputError (from the accumulator) for mismatched sizes or types; nothing is recorded then.
  DepthMetricsGroup addFrame(double stamp_s, const cv::Mat& depth, const cv::Mat& ground_truth,
                             const CameraPose& true_pose, const PosePriorInfo* prior);

  /// When the scored depth was aligned (floor, or an oracle alignment from ground truth): the same
  /// frame without alignment, for the report's `unaligned` copy. Call after addFrame, same arguments
  /// but the unaligned depth; alignment: {"scale", "shift", "refused", ...} of that frame, added to its
  /// record. Throws InputError as addFrame.
  void addUnalignedFrame(const cv::Mat& depth, const cv::Mat& ground_truth, const CameraPose& true_pose,
                         const nlohmann::json& alignment);
  /// The alignment the scored depth went through: {"mode", "description", ...} (null: none).
  nlohmann::json& alignment() { return alignment_; }
  const nlohmann::json& alignment() const { return alignment_; }
  bool hasUnaligned() const { return unaligned_frames_ > 0; }
  DepthMetricsResult unalignedResult() const { return unaligned_acc_.result(); }

  std::int64_t frameCount() const { return frames_; }
  DepthMetricsResult result() const { return acc_.result(); }
  /// Per-frame records: {"stamp", "true_pose", "prior", "metrics", "valid_pixels", "coverage", "skipped"}.
  const nlohmann::json& frameRecords() const { return records_; }
  /// Mean and max |prior - truth| over frames whose prior carried a pose (pitch, roll in deg; height m).
  nlohmann::json poseErrorJson() const;
  /// Extra counters for metrics.json ("counts" of the model entry); callers add to it.
  nlohmann::json& counts() { return counts_; }
  const nlohmann::json& counts() const { return counts_; }

 private:
  std::string label_, path_;
  double min_m_, max_m_;  ///< scored range, m
  nlohmann::json info_ = nlohmann::json::object();
  nlohmann::json counts_ = nlohmann::json::object();
  DepthMetricsAccumulator acc_;
  DepthMetricsAccumulator unaligned_acc_;
  std::int64_t unaligned_frames_ = 0;
  nlohmann::json alignment_;
  nlohmann::json records_ = nlohmann::json::array();
  std::int64_t frames_ = 0;
  std::int64_t pose_frames_ = 0;
  double err_sum_[3] = {0.0, 0.0, 0.0};
  double err_max_[3] = {0.0, 0.0, 0.0};
};

struct EvalReport {
  std::string tool;                     ///< "padepth bag-eval" or "replay_evaluator"
  std::string title;                    ///< first heading of report.md
  nlohmann::json source = nlohmann::json::object();  ///< bag path, topics, duration, ...
  std::string pose_source;              ///< imu | tf | fixed | predicted (what the models were given)
  nlohmann::json true_pose = nlohmann::json::object();  ///< where the binning pose came from
  nlohmann::json counts = nlohmann::json::object();     ///< messages, matched, unmatched, ...
  std::vector<std::string> warnings;    ///< problems met (partial bag, unmatched stamps, ...)
  bool complete = true;                 ///< false when reading stopped early (corrupt bag, ...)
  double wall_s = 0.0;
  double depth_min_m = 1.0;             ///< scored ground-truth range, m (the models' ModelScore range)
  double depth_max_m = 10.0;
  std::vector<const ModelScore*> models;  ///< one entry per model, scored on the same frames
};

/// The document written as metrics.json (format "pose_aware_depth.bag_eval/1").
nlohmann::json evalReportJson(const EvalReport& report);
/// report.md: models side by side (pooled and per-image tables), counts, pitch / roll / height tables.
std::string evalReportMarkdown(const EvalReport& report);
/// A few lines for stdout: one row per model (pooled AbsRel, RMSE, delta1, coverage, frames).
std::string evalSummaryTable(const EvalReport& report);

/// Writes DIR/metrics.json, DIR/report.md and DIR/breakdown.png (AbsRel per pitch bin, one series per
/// model, bars = frames per bin of the evaluated frames; left out, with a note in the report, when
/// no frame was scored). Creates DIR. Throws InputError naming the path when a file cannot be written.
/// Returns the paths written.
std::vector<std::string> writeEvalReport(const std::string& dir, const EvalReport& report);

/// The output request for a report folder (output_path.h): a folder that does not exist, is empty, or
/// holds an earlier report (metrics.json of the bag-eval format); reports are written into it, so other
/// files of an earlier report's folder (a --write-bag) stay.
OutputRequest evalReportFolderOutput(const std::string& flag, const std::string& dir);

/// One-word JSON-friendly name of a prior source ("imu", "tf", "fixed", "predicted", "none").
const char* priorSourceName(PriorSource s);

}  // namespace pose_aware_depth
