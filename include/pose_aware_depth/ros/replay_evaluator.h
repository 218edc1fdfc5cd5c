#pragma once
// The live half of issue 6: a small node that scores the nodelet's depth/image against a ground-truth
// depth topic while a bag plays (launch/replay_eval.launch), publishes running metrics and writes the
// same report as `padepth bag-eval` (eval_report.h) at the end.
//
// Subscribed (relative to the node's namespace, remappable):
//   depth/image        sensor_msgs/Image 32FC1 m (the nodelet's output)
//   depth_gt/image     sensor_msgs/Image 32FC1 m (NaN invalid) or 16UC1 mm, same stamps as the colour image
//   pose_prior         pose_aware_depth/PosePrior (optional: what the model was given, for the report)
//   tf                 the true pose: gravity from ~gravity_frame, height from ~floor_frame, at the gt stamp
// Published:
//   ~metrics           std_msgs/String, JSON of the running pooled metrics, every ~publish_period s (wall)
// Parameters (private): ~report_dir (required), ~model_path (for the report), ~model_label (default:
//   the model file's stem), ~gravity_frame (odom), ~floor_frame (base_footprint), ~stamp_tolerance (s,
//   0.001), ~pair_timeout (s of ROS time a depth or gt waits for its partner or its tf; 2.0),
//   ~idle_timeout (s of wall time without depth or gt after the first message, then the report is
//   written and the node shuts down; 0 = never, the report is written at shutdown), ~publish_period (1.0).
//
// Matching: a depth image and a ground truth pair when their stamps differ by at most stamp_tolerance;
// the pair is scored once tf can give the true pose at the gt stamp (lookups never block the callback:
// a timer retries until pair_timeout). Unpaired messages are counted, not scored.
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "pose_aware_depth/PosePrior.h"
#include "pose_aware_depth/ros/eval_report.h"

namespace tf2_ros {
class Buffer;
class TransformListener;
}

namespace pose_aware_depth {

class ReplayEvaluator {
 public:
  /// nh: topics; pnh: parameters and ~metrics. Throws InputError for a missing ~report_dir.
  ReplayEvaluator(ros::NodeHandle nh, ros::NodeHandle pnh);
  ~ReplayEvaluator();

  /// Scores what is still pairable, writes the report (once; later calls do nothing) and returns the
  /// number of scored frames.
  std::int64_t finish();
  bool finished() const { return finished_; }
  /// True once idle_timeout has passed after the last message (the node's main loop then calls finish()).
  bool idle() const;

 private:
  void depthCb(const sensor_msgs::ImageConstPtr& msg);
  void gtCb(const sensor_msgs::ImageConstPtr& msg);
  void priorCb(const PosePriorConstPtr& msg);
  void timerCb(const ros::WallTimerEvent&);
  void pairAndScore(bool final_pass);
  void publishMetrics();

  ros::NodeHandle nh_, pnh_;
  std::string report_dir_, model_path_, label_, gravity_frame_, floor_frame_;
  double tolerance_s_ = 0.001, pair_timeout_s_ = 2.0, idle_timeout_s_ = 0.0, publish_period_s_ = 1.0;
  double depth_min_m_ = 1.0, depth_max_m_ = 10.0;  ///< scored ground-truth range, m
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Subscriber sub_depth_, sub_gt_, sub_prior_;
  ros::Publisher pub_metrics_;
  ros::WallTimer timer_;

  mutable std::mutex mutex_;
  std::map<ros::Time, sensor_msgs::ImageConstPtr> depth_, gt_;
  std::map<ros::Time, PosePriorConstPtr> priors_;
  std::unique_ptr<ModelScore> score_;
  std::string depth_topic_, gt_topic_, prior_topic_;
  std::string pose_source_ = "unknown";
  std::int64_t n_depth_ = 0, n_gt_ = 0, n_prior_ = 0, n_depth_unmatched_ = 0, n_gt_unmatched_ = 0;
  std::int64_t n_no_true_pose_ = 0, n_bad_ = 0;
  std::map<std::string, std::string> warnings_;  // kind -> first text
  std::map<std::string, std::int64_t> warning_counts_;
  ros::WallTime started_, last_message_;
  bool any_message_ = false;
  ros::WallTime last_publish_;
  bool finished_ = false;
};

}  // namespace pose_aware_depth
