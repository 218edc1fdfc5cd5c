#pragma once
// A recorded bag -> a dataset folder (docs/DATASET.md) for fine-tuning (`padepth bag-to-dataset`).
//
// Input: colour (sensor_msgs/Image, or CompressedImage jpeg / png), depth registered to the colour
// camera (Image 16UC1 mm / 32FC1 m, or CompressedImage compressedDepth / 16-bit png), the colour
// camera_info, and the IMU and / or tf the pose source needs; the topics are bag-eval's.
//
// The pose prior of each frame comes from FramePoseSource, the nodelet's own per-frame pose code
// (pose source imu / tf / fixed, height source, max_pose_age), fed in bag-time order as bag-eval
// feeds it: /tf_static first, then /tf and the IMU as they stream, and a frame is taken once the
// stream is reorder_window_s past its stamp. So training sees exactly the prior the robot will give
// at run time. The pose source runs on every colour image (its state evolves as in the nodelet);
// a frame whose pose is missing (source still waiting) or stale (older than max_pose_age, whatever
// on_stale_pose says) is skipped and counted: a stale prior is not a label.
//
// Frame selection, in this order: a pose (above); --every N keeps colour images whose index i in
// stamp order has i % N == 0; --min-motion-deg / --min-motion-m keep a frame only when the camera
// turned at least that many degrees or moved at least that many metres since the last kept frame
// (measured on the tf chain gravity_frame <- camera when tf has it, else on the prior: the change of
// the gravity direction and of the height); then camera_info and depth with the same stamp (within
// stamp_tolerance_s), decodable images, and the size of the first kept frame.
//
// Output rows: id = the colour image's index i in the bag (stamp order, so --every 1 gives the ids of
// `padepth synth-bag --dataset`), scene_id, pitch / roll / height = the prior, intrinsics from the
// camera_info (P when set, else K), T_world_cam = worldFromCameraRotation(0, pitch, roll) with
// translation (0, 0, height) (DATASET.md: yaw and x, y are not used). Splits: one bag is one scene,
// split into contiguous blocks of time (train first, then val, then test) so neighbouring frames do
// not straddle train and test.
//
// Floor check (floor_check_every > 0, `--floor-check`): on every floor_check_every-th written frame
// the core floor estimator runs on the frame's depth, guided by the prior's up, and the prior's pitch,
// roll and height are compared with the floor's (checkPoseAgainstFloor). A wrong IMU mounting tf or a
// wrong camera height shows up as a systematic disagreement (warning, naming the cause); frames where
// no floor is in view are counted, never an error. The check labels nothing: the rows keep the prior.
//
// Nothing is written half: the folder is built in a staging folder beside `out_dir` and renamed at the
// end (staging_folder.h); on any error, and when a stop signal arrives (stop_signals.h: checked between
// messages), the staging folder is removed and `out_dir` is left as it was. `out_dir` is checked first
// (output_path.h): never the bag itself or a folder holding it, and an existing folder is replaced
// only with `overwrite` and only when it is a dataset folder padepth wrote.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pose_aware_depth/core/floor/floor_pose_check.h"
#include "pose_aware_depth/ros/bag_eval.h"
#include "pose_aware_depth/ros/frame_pipeline.h"

namespace pose_aware_depth {

struct BagToDatasetOptions {
  std::string bag_path;
  std::string out_dir;
  bool overwrite = false;            ///< replace an existing out_dir (only once the new one is complete)
  /// Other inputs of the run besides the bag ((flag, path), e.g. --config): out_dir may not be one.
  std::vector<std::pair<std::string, std::string>> inputs;
  BagEvalTopics topics;              ///< image, info, gt (= depth), imu, tf, tf_static
  PosePolicy pose;                   ///< pose_source imu / tf / fixed (predicted is refused)
  ImuGravityEstimatorParams imu;
  double stamp_tolerance_s = 0.001;  ///< image / camera_info / depth pairing, s
  double reorder_window_s = 0.5;     ///< bag time read past a frame before its pose is taken, s
  std::int64_t every = 1;            ///< keep colour image i when i % every == 0 (>= 1)
  double min_motion_deg = 0.0;       ///< 0 with min_motion_m 0: no motion filter
  double min_motion_m = 0.0;
  int scene_id = 0;                  ///< scene_id of every row
  double val_fraction = 0.1;         ///< contiguous blocks: train, then val, then test
  double test_fraction = 0.1;
  /// Floor check (floor_pose_check.h): every floor_check_every-th written frame, the prior is compared
  /// with the floor the frame's own depth shows (pitch, roll, height); the summary goes into
  /// meta.json ("floor_check") and a systematic disagreement into the warnings, naming the likely
  /// cause (IMU mounting, camera height). 0: off.
  std::int64_t floor_check_every = 0;
  FloorPoseCheckThresholds floor_check_thresholds;
  std::string temp_dir;              ///< for a reindexed copy of a truncated bag
  std::function<void(const std::string&)> warn;  ///< each warning as it happens
};

struct BagToDatasetResult {
  std::int64_t frames_written = 0;
  nlohmann::json counts;             ///< every counter (also in meta.json)
  std::vector<std::string> warnings; ///< first occurrence of each kind, with repeat counts
  bool complete = true;              ///< false: reading stopped early (damaged bag)
  /// FloorPoseCheckSummary::toJson of the floor check (null when off), as in meta.json.
  nlohmann::json floor_check;
  std::string floor_check_warning;   ///< empty: the prior agrees with the depth (or the check is off)
  /// Not empty when too few checked frames showed a floor for a verdict (then no agreement is claimed).
  std::string floor_check_not_judged;
};

/// Converts the bag. InputError (naming the bag, topic or flag and the fix) for a bag that cannot be
/// opened, lacks the colour / camera_info / depth topics (or the IMU / tf the pose source needs), bad
/// options, or when no frame could be converted (the message lists why); OutputRefusedError for an
/// out_dir that may not be written (see above); StopRequested after a stop signal. Problems of single
/// frames are counted and reported.
BagToDatasetResult bagToDataset(const BagToDatasetOptions& options);

}  // namespace pose_aware_depth
