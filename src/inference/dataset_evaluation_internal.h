#pragma once
// Private to the dataset evaluation (evaluateDataset, dataset_evaluation.h): what its translation units
// share. The evaluation is split by concern (dataset_evaluation.cpp: pose noise and the evaluation
// loop; dataset_evaluation_input.cpp: the dataset, its frame lists and the average-depth-map baseline;
// dataset_evaluation_alignment.cpp: the alignment modes; dataset_evaluation_report.cpp: the Markdown
// report), and this header is what they share.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/inference/dataset_evaluation.h"

namespace pose_aware_depth {
namespace dataset_eval_internal {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kDeg = M_PI / 180.0;

// ---- input (dataset_evaluation_input.cpp) ---------------------------------------------------------

std::string resolveList(const std::string& dir, const std::string& list, const std::string& flag);
std::shared_ptr<const DatasetReader> openDataset(const std::string& dir, const std::string& flag);
std::vector<std::size_t> listedRows(const DatasetReader& reader, const std::vector<std::int64_t>& ids,
                                    const std::string& list_path);
DatasetFrame readListedFrame(const DatasetReader& reader, std::size_t row, const std::string& list_path);

struct Baseline {
  cv::Mat mean_depth;           ///< CV_32FC1 at the model size, m; NaN where no training frame was valid
  std::size_t frames = 0;
  std::string list_path;
  std::string data_dir;
  double valid_fraction = 0.0;  ///< pixels of the mean map with at least one valid training value
};

Baseline averageDepthMap(const DatasetReader& reader, const std::vector<std::size_t>& rows, const ModelInputSpec& spec,
                         const DepthRange& range, const std::string& list_path);

// ---- floor diagnostics (dataset_evaluation_floor.cpp) ------------------------------------------------

/// One frame of a floor mode: the fit (kind, support, residual, tilt), the floor_scale verdict, the
/// support mask against the true floor at the model's size (floor_fraction, precision, recall), the
/// median ln(depth / lsq oracle's depth) over the scored pixels [min_depth_m, max_depth_m], and for a
/// metric model its own median ln(true / predicted depth) on the true floor and elsewhere. depth: the
/// frame's aligned depth at the ground truth's size.
json floorFrameDiagnostics(const FrameAlignment& fa, EvalAlignment mode, const cv::Mat& raw_model,
                           const ModelGeometry& geometry, const ModelContract& contract, const cv::Mat& gt,
                           const CameraPose& truth, const cv::Mat& depth, double min_depth_m, double max_depth_m);

/// The run's summary of floorFrameDiagnostics: fits by kind, frames with the floor in view (at least
/// kFloorInView of the pixels) refused and frames without it accepted, median precision and recall of
/// the floor mask on accepted frames with the floor in view, the scale against the oracle.
struct FloorDiagnosticsSummary {
  static constexpr double kFloorInView = 0.02;
  std::map<std::string, std::int64_t> fits, scale_verdicts;
  std::int64_t floor_in_view_frames = 0, accepted_without_floor = 0, refused_with_floor = 0;
  std::vector<double> precision, recall, log_ratio, model_floor, model_elsewhere;
  void add(const json& frame_diagnostics);
  json toJson() const;
};

// ---- reporting (dataset_evaluation_report.cpp) -----------------------------------------------------

json poseJson(const CameraPose& p);

struct EvalRun {
  std::string model_path;
  double depth_min_m = 1.0;          // the scored ground-truth range, m
  double depth_max_m = 10.0;
  std::string depth_range_source;    // "contract" | "--depth-range"
  std::string data_dir;
  std::string list_path;
  std::string dataset_id;
  std::string pose_source;  // "true" | "predicted"
  std::string pose_model_path;
  PoseNoise noise;
  PoseAxis axis = PoseAxis::kPitch;
  BreakdownMetric plot_metric = BreakdownMetric::kAbsRel;
  std::size_t frames_listed = 0;
  std::int64_t pose_outside_room = 0;
  double wall_s = 0.0;
  int threads = 0;
  int batch = 0;
  EvalAlignment align = EvalAlignment::kNone;
  std::int64_t frames_refused = 0;         ///< frames with ground truth whose alignment failed (uncovered)
  std::int64_t frames_without_ground_truth = 0;  ///< oracle modes: nothing to fit on (skipped anyway)
  std::map<std::string, std::int64_t> refusal_reasons;  ///< failed alignments by reason (up to its first ':')
  std::int64_t invalid_output_pixels = 0;  ///< relative outputs that were NaN or non-positive
  // Pose regressor errors against the truth (predicted source only): sums of |error|.
  double pose_err_pitch = 0.0, pose_err_roll = 0.0, pose_err_height = 0.0;
};

std::string markdownReport(const EvalRun& run, const ModelContract& contract, const DepthMetricsResult& r,
                           const DepthMetricsResult* unaligned, const Baseline* baseline, const DepthMetricsResult* br,
                           const std::vector<std::string>& warnings);

}  // namespace dataset_eval_internal
}  // namespace pose_aware_depth
