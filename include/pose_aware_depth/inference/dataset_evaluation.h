#pragma once
// The evaluation engine of `padepth eval` (a depth model on a dataset folder's frame list;
// CONVENTIONS.md, "Depth targets, evaluation and binning"), and the pieces `padepth bag-eval` shares:
// pose noise, the per-frame alignment of relative outputs (--align) and its description.
//
// Per frame: the pose given to the model is the true pose from frames.csv, optionally plus uniform
// noise in [-x, +x] per axis (the paper's U[-delta, delta] resilience study), or the pose regressor's
// estimate. Inputs are built by the predictor's own preprocessing (ModelInputBuilder), run in batches
// through DepthPredictor::forwardNormalised, turned into the contract's output (rawOutput), aligned
// (EvalAlignment) and brought back to the ground truth's resolution (depthToSource: NaN outside the
// centre crop). Metrics come from the core DepthMetricsAccumulator only.
//
// Blind models (pose encoding "blind": the CPP map alone) are compared with the average-depth-map
// baseline: the per-pixel mean of the training frames' valid depth (finite, in the model's range) at the
// model's input size (same centre crop and nearest-exact resize as the training targets), resized back
// to each test frame like a prediction.
//
// No Torch header here.
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/evaluation/breakdown_plot.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/evaluation/depth_metrics.h"
#include "pose_aware_depth/core/outputs/depth_output.h"
#include "pose_aware_depth/core/floor/floor_alignment.h"
#include "pose_aware_depth/core/floor/floor_scale_guard.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/core/geometry/pose_bins.h"
#include "pose_aware_depth/inference/model_contract.h"

namespace pose_aware_depth {

// ---- pose noise --------------------------------------------------------------------------------------

struct PoseNoise {
  double pitch_rad = 0.0;  ///< half ranges x: noise uniform in [-x, +x]
  double roll_rad = 0.0;
  double height_m = 0.0;
  std::uint64_t seed = 0;
  bool any() const { return pitch_rad > 0 || roll_rad > 0 || height_m > 0; }
};

/// The true pose plus noise; every (seed, frame id, axis) has its own draw, independent of list order,
/// batch size and thread count. The result may leave [0, pi] in pitch or the room in height.
CameraPose noisyPose(const CameraPose& truth, const PoseNoise& noise, std::int64_t id);

// ---- alignment of a prediction -------------------------------------------------------------------

/// --align: none (the output as the contract says; for a relative model 1 / raw or raw, useless),
/// median / lsq (per-image oracle alignments from ground truth: structure only), floor (from the pose
/// prior given to the model: deployable; a refused frame is uncovered), floor_scale (metric models
/// only: the floor's scale correction where the guard of floor_scale_guard.h lets it, else the model's
/// own scale; never uncovered).
enum class EvalAlignment { kNone, kMedian, kLeastSquares, kFloor, kFloorScale };
const char* evalAlignmentName(EvalAlignment a);  ///< "none", "median", "lsq", "floor", "floor_scale"
EvalAlignment parseEvalAlignment(const std::string& name);  ///< InputError naming the five values
/// The floor modes (kFloor, kFloorScale): they fit the prior's floor.
inline bool isFloorAlignment(EvalAlignment a) { return a == EvalAlignment::kFloor || a == EvalAlignment::kFloorScale; }
/// One sentence for reports: what the aligned figures measure.
std::string evalAlignmentDescription(EvalAlignment a, DepthOutputKind kind);

struct FrameAlignment {
  bool refused = false;        ///< no alignment: the frame's pixels are uncovered (NaN); never for kFloorScale
  /// Oracle modes: the frame had no ground truth in range to fit on (refused, but not a failed fit:
  /// such a frame is skipped by the metrics anyway and is counted apart).
  bool no_ground_truth = false;
  std::string reason;          ///< why it was refused, in words (every mode)
  DepthAlignment alignment;
  FloorAlignmentResult floor;  ///< the floor modes only
  FloorScaleDecision scale_guard;  ///< kFloorScale only
};

/// Aligns one frame's raw output (model size, contract output kind) and returns depth at the ground
/// truth's resolution (metres, NaN invalid). gt is used by the oracle modes only; prior by the floor
/// modes; guard by kFloorScale.
cv::Mat alignedDepth(const cv::Mat& raw_model, const ModelGeometry& geometry, const ModelContract& contract,
                     EvalAlignment mode, const cv::Mat& gt, const CameraPose& prior,
                     const FloorAlignmentOptions& floor_options, FrameAlignment* outcome,
                     const FloorScaleGuard& guard = FloorScaleGuard());

/// The floor alignment options for a contract (its depth range), other fields default.
FloorAlignmentOptions floorOptionsFor(const ModelContract& contract);

// ---- the dataset evaluation ----------------------------------------------------------------------

/// A problem with the options themselves (not the data), found once the model is known (e.g. a blind
/// model without --baseline-list). The verb reports it as a usage error.
class EvalOptionsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DatasetEvalOptions {
  std::string model_path;
  std::string data_dir;
  std::string list;                  ///< as given; resolved against data_dir when relative
  std::string pose_source = "true";  ///< "true" | "predicted"
  std::string pose_model_path;       ///< pose_source predicted
  PoseNoise noise;
  PoseAxis axis = PoseAxis::kPitch;  ///< the report's breakdown table
  std::string baseline_list;         ///< empty: no baseline
  std::string baseline_data;         ///< empty: data_dir
  bool no_baseline = false;
  int threads = 0;
  int batch = 8;
  std::string device = "cpu";        ///< cpu | cuda | cuda:N (DepthPredictor)
  EvalAlignment align = EvalAlignment::kNone;
  /// Scored ground-truth range: the contract's unless set (--depth-range), m.
  bool depth_range_set = false;
  double depth_min_m = 1.0;
  double depth_max_m = 10.0;
  FloorAlignmentOptions floor;       ///< depth range filled from the contract
  FloorScaleGuard floor_scale_guard; ///< --align floor_scale
  bool progress = false;             ///< progress line on stderr
  std::ostream* log = nullptr;       ///< notes and warnings ("padepth eval: ..."); null: none
};

struct DatasetEvalOutput {
  nlohmann::json json;               ///< the whole JSON document (format pose_aware_depth.eval/1)
  std::string markdown;              ///< the report
  DepthMetricsResult result;         ///< the model (aligned figures when aligning)
  DepthMetricsResult unaligned;      ///< the same without alignment (when aligning)
  DepthMetricsResult baseline;       ///< when has_baseline
  bool has_baseline = false;
  std::size_t frames_listed = 0;
  std::string list_path;             ///< resolved
  double wall_s = 0.0;
};

/// Runs the evaluation. Throws ModelLoadError / InputError (bad model or data, naming it and the fix)
/// and EvalOptionsError (options inconsistent with the model).
DatasetEvalOutput evaluateDataset(const DatasetEvalOptions& options);

}  // namespace pose_aware_depth
