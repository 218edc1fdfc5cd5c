#pragma once
// Private to src/ros/bag_eval*.cpp: the state of one `padepth bag-eval` run (BagEvalRun) and the
// helpers its phases share. It exists so that the phases of evaluateBag (bag_eval.h) can each have
// their own file: opening the bag (bag_eval_open.cpp), the reader loop (bag_eval_reader.cpp), one
// frame's pairing and scoring (bag_eval_scoring.cpp), the models and the report (bag_eval.cpp).
// Nothing outside those files includes it.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2/buffer_core.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/ros/bag_eval.h"
#include "pose_aware_depth/ros/tf_lookup.h"
#include "bag_convert_support.h"

namespace pose_aware_depth {
namespace bag_eval_internal {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

// Topic names, stamps and first-occurrence warnings as bag-to-dataset has them (one copy).
using bag_convert::slashed;
using bag_convert::stampText;
using bag_convert::Warnings;

struct TopicInfo {
  std::string datatype;
  std::uint32_t messages = 0;
};

/// A temporary folder removed with everything in it when this goes out of scope: on every exit path
/// of evaluateBag, an exception (a bad topic, a model error) included.
class ScopedFolder {
 public:
  ScopedFolder() = default;
  ScopedFolder(const ScopedFolder&) = delete;
  ScopedFolder& operator=(const ScopedFolder&) = delete;
  ~ScopedFolder() { remove(); }
  void set(const fs::path& p) { path_ = p; }
  void remove() {
    if (path_.empty()) return;
    std::error_code ec;
    fs::remove_all(path_, ec);
    path_.clear();
  }

 private:
  fs::path path_;
};

/// One evaluateBag run: the options, the models' pipelines, the bag, the tf buffer, the frames
/// waiting to be paired and the counts, shared by the run's phases (called in this order by
/// evaluateBag). A struct: every phase reads and writes most of it.
struct BagEvalRun {
  BagEvalRun(const BagEvalOptions& options, BagEvalResult* run_result);

  void loadModels();  ///< one FramePipeline per model, its label and score (bag_eval.cpp)
  /// Opens the bag and checks its topics, filling report.source (bag_eval_open.cpp).
  void openInput();
  void openOutput();  ///< the --write-bag bag, when asked for (bag_eval_open.cpp)
  void feedTf(const tf2_msgs::TFMessage& m, bool is_static);  ///< into buffer (bag_eval_reader.cpp)
  void readStaticTf();                                          ///< bag_eval_reader.cpp
  /// Pairs one colour image with its camera_info and ground truth, runs every model's pipeline on it
  /// and scores it (bag_eval_scoring.cpp).
  void processFrame(const ros::Time& stamp, const sensor_msgs::ImageConstPtr& img);
  /// Processes the images the stream has moved reorder_window_s past (all with flush) and forgets
  /// what can no longer be paired (bag_eval_reader.cpp).
  void processReady(const ros::Time& now, bool flush);
  void streamBag();  ///< the reader loop over the bag, then closing it (bag_eval_reader.cpp)
  void finish(Clock::time_point t_start);  ///< warnings, counts and timings into the report (bag_eval.cpp)

  const BagEvalOptions& o;
  const bool oracle;
  BagEvalResult& result;
  Warnings warnings;
  EvalReport& report;

  // ---- models ----
  std::vector<std::unique_ptr<FramePipeline>> pipes;
  std::vector<std::string> labels;
  bool need_imu = false, need_tf_for_pose = false;

  // ---- the bag and its topics ----
  rosbag::Bag bag;
  json& source;
  ScopedFolder reindex_dir;  // a reindexed copy of a damaged bag; removed on every way out
  std::string damage;
  BagEvalTopics t;
  std::map<std::string, TopicInfo> topics;
  ros::Time bag_begin, bag_end;
  bool image_compressed = false, gt_compressed = false, have_tf = false, have_static = false;

  // ---- output bag ----
  std::unique_ptr<rosbag::Bag> out;

  // ---- tf ----
  tf2::BufferCore buffer{ros::Duration(60.0)};
  const BufferCoreLookup lookup{buffer};
  std::int64_t n_tf = 0, n_tf_static = 0, n_tf_rejected = 0;
  bool complete = true;
  std::string stop_reason;

  // ---- per-frame work (the vectors hold one entry per model) ----
  std::map<ros::Time, sensor_msgs::ImageConstPtr> images, gts;
  std::map<ros::Time, sensor_msgs::CameraInfoConstPtr> infos;
  std::int64_t n_images = 0, n_infos = 0, n_gts = 0, n_imu = 0, n_frames_processed = 0, n_scored = 0;
  std::int64_t n_no_info = 0, n_no_gt = 0, n_gt_unmatched = 0, n_bad_image = 0, n_bad_info = 0, n_bad_gt = 0;
  std::int64_t n_no_true_pose = 0, n_without_depth = 0, n_predict_error = 0, n_undecodable = 0;
  std::vector<std::map<std::string, std::int64_t>> outcome;
  std::vector<double> predict_ms;
  std::vector<std::int64_t> predicted;
  std::vector<std::vector<double>> align_scales;  // per model, of the aligned scored frames
  std::vector<std::vector<double>> align_steps;   // per model, ln(scale used) of every scored frame (NaN: none)
  bool stop = false;
};

}  // namespace bag_eval_internal
}  // namespace pose_aware_depth
