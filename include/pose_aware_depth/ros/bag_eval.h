#pragma once
// Offline evaluation of depth models on a recorded bag (`padepth bag-eval`, issue 6), running the
// nodelet's own per-frame pipeline (FramePipeline: pose policy, IMU / tf pose sources, predictor).
//
// The bag is streamed with rosbag::View in bag-time order (one chunk in memory at a time, never the
// whole bag). /tf_static is read first into a tf2::BufferCore (static), /tf as it streams; IMU
// messages go to every model's pipeline as they come. A frame (colour image + camera_info with the
// same stamp) is processed once the stream has moved reorder_window_s past its stamp, so that the tf
// and IMU data just after it (needed to interpolate at its stamp) have been read; then it is paired
// with the ground-truth depth of the same stamp (within stamp_tolerance_s).
//
// The true pose of a frame (binning only) comes from the bag's tf chain at the ground truth's stamp:
// gravity = the -z axis of true_gravity_frame (e.g. odom) in the camera optical frame, height = z of
// the optical origin in true_floor_frame (e.g. base_footprint), poseFromGravityAlignedTransforms.
// Frames without it are counted and not scored.
//
// Models are scored on the same frames: a frame is scored only when every model produced depth
// (a pose source still waiting for its first pose, or a stale pose with on_stale_pose skip, leaves the
// frame out for all models, and is counted).
//
// Bad bags never crash the run: a bag that cannot be opened, or lacks the image / camera_info /
// ground-truth topics (or the IMU / tf the pose source needs), is an InputError before any work; a
// read error part-way (corrupt chunk, truncated file) stops reading, keeps what was scored and says
// where it stopped (complete = false); a truncated bag without its index is reindexed into a
// temporary copy first (`rosbag reindex`), when reindex_truncated is set.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <sensor_msgs/Image.h>

#include "pose_aware_depth/inference/dataset_evaluation.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/eval_report.h"
#include "pose_aware_depth/ros/frame_pipeline.h"

namespace pose_aware_depth {

struct BagEvalTopics {
  std::string image = "/camera/color/image_raw";
  std::string info = "/camera/color/camera_info";
  std::string gt = "/camera/depth_gt/image";  ///< 32FC1 metres (NaN invalid) or 16UC1 millimetres (0 invalid)
  std::string imu = "/imu/data_raw";
  std::string tf = "/tf";
  std::string tf_static = "/tf_static";
};

struct BagEvalProgress {
  std::int64_t frames_processed = 0;  ///< frames run through the models (scored or not)
  std::int64_t frames_scored = 0;
  double bag_fraction = 0.0;          ///< position in the bag's time span, [0, 1]
};

struct BagEvalOptions {
  std::string bag_path;
  std::vector<std::string> model_paths;  ///< one FramePipeline each (config.model_path is replaced)
  FramePipelineConfig pipeline;          ///< pose policy, IMU filter, ceiling override, pose model
  /// kMedian / kLeastSquares: every model's raw output is aligned per frame from the ground truth (the
  /// per-image oracle alignments of `padepth eval`, alignedDepth: structure error only, never a
  /// deployment figure); the pipeline then runs without its floor alignment (pipeline.align is
  /// ignored). kNone: the pipeline's own alignment (pipeline.align: auto | none | floor, with its
  /// temporal filter). kFloor is not taken here: use pipeline.align = "floor".
  /// Whenever a model's scored depth is aligned (either way), an unaligned copy of its metrics is kept
  /// (metrics.json: models[i].unaligned.metrics).
  EvalAlignment oracle = EvalAlignment::kNone;
  BagEvalTopics topics;
  std::string true_gravity_frame = "odom";
  std::string true_floor_frame = "base_footprint";
  double stamp_tolerance_s = 0.001;  ///< image / camera_info / ground-truth pairing, s
  double reorder_window_s = 0.5;     ///< s of bag time read past a frame before it is processed
  std::int64_t max_frames = 0;       ///< stop after this many scored frames (0: all)
  /// Ground truth scored in [depth_min_m, depth_max_m] m, the same range for every model (1-10 m:
  /// the paper's, comparable with earlier reports; 0.25-1 m: the near range a robot collides in).
  double depth_min_m = 1.0;
  double depth_max_m = 10.0;
  /// Per model /bag_eval/<label>/{depth/image, depth/camera_info, pose_prior, cpp_map} at the image
  /// stamps (play it beside the input bag: rosbag play --clock in.bag out.bag). Empty: none.
  std::string write_bag_path;
  bool write_bag_inputs = false;     ///< also copy every input message read (a self-contained bag)
  bool reindex_truncated = true;
  std::string temp_dir;              ///< for the reindexed copy; empty: the system's temp folder
  std::function<void(const BagEvalProgress&)> progress;
  /// Called with each warning as it happens (also collected in the report), e.g. to print it.
  std::function<void(const std::string&)> warn;
};

struct BagEvalResult {
  std::vector<std::unique_ptr<ModelScore>> scores;  ///< one per model, same order as model_paths
  EvalReport report;                                ///< models point into scores
  std::int64_t frames_scored = 0;
  std::int64_t frames_processed = 0;
  std::string written_bag;                          ///< --write-bag path when written
};

/// Runs the evaluation. Throws ModelLoadError / InputError (naming the model, bag, topic or
/// parameter and the fix) for problems found before any frame is read; later problems are counted
/// and reported in result.report (warnings, counts, complete).
BagEvalResult evaluateBag(const BagEvalOptions& options);

/// depthGroundTruthFromMsg (ground-truth depth messages) is in conversions.h.

/// A valid ROS name component from a model file name ("models/cpp-pda.v2.pt" -> "cpp_pda_v2"),
/// made unique against `taken` by a _2, _3, ... suffix.
std::string modelLabel(const std::string& model_path, const std::vector<std::string>& taken);

}  // namespace pose_aware_depth
