#include "pose_aware_depth/ros/replay_evaluator.h"

#include <cmath>
#include <filesystem>

#include <std_msgs/String.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/bag_eval.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/tf_lookup.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

template <class Map>
typename Map::iterator nearestStamp(Map& m, const ros::Time& t, double tol) {
  auto best = m.end();
  double best_dt = tol;
  const ros::Time lo = t.toSec() > tol ? t - ros::Duration(tol) : ros::Time(0, 0);
  for (auto it = m.lower_bound(lo); it != m.end() && (it->first - t).toSec() <= tol; ++it) {
    const double dt = std::abs((it->first - t).toSec());
    if (dt <= best_dt) {
      best_dt = dt;
      best = it;
    }
  }
  return best;
}

PosePriorInfo priorFromMsg(const PosePrior& m) {
  PosePriorInfo p;
  p.pitch = m.pitch;
  p.roll = m.roll;
  p.height = m.height;
  p.source = m.source <= 4 ? static_cast<PriorSource>(m.source) : PriorSource::kNone;
  p.height_source = m.height_source <= 4 ? static_cast<PriorSource>(m.height_source) : PriorSource::kNone;
  p.age_s = m.age;
  p.stale = m.stale;
  p.outside_room = m.outside_room;
  return p;
}

}  // namespace

ReplayEvaluator::ReplayEvaluator(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh) {
  if (!pnh_.getParam("report_dir", report_dir_) || report_dir_.empty()) {
    throw InputError(pnh_.resolveName("report_dir") + " is not set: give the folder for metrics.json, report.md "
                                                      "and breakdown.png (replay_eval.launch report_dir:=...)");
  }
  pnh_.param<std::string>("model_path", model_path_, "");
  std::string label;
  pnh_.param<std::string>("model_label", label, "");
  label_ = label.empty() ? modelLabel(model_path_.empty() ? std::string("depth") : model_path_, {}) : label;
  pnh_.param<std::string>("gravity_frame", gravity_frame_, "odom");
  pnh_.param<std::string>("floor_frame", floor_frame_, "base_footprint");
  pnh_.param("stamp_tolerance", tolerance_s_, 0.001);
  pnh_.param("pair_timeout", pair_timeout_s_, 2.0);
  pnh_.param("idle_timeout", idle_timeout_s_, 0.0);
  pnh_.param("publish_period", publish_period_s_, 1.0);
  pnh_.param("depth_min", depth_min_m_, 1.0);
  pnh_.param("depth_max", depth_max_m_, 10.0);
  if (!(std::isfinite(depth_min_m_) && std::isfinite(depth_max_m_) && depth_min_m_ > 0.0 && depth_max_m_ > depth_min_m_)) {
    throw InputError(pnh_.resolveName("depth_min") + " and " + pnh_.resolveName("depth_max") + " must satisfy 0 < min < max (m); got " +
                     std::to_string(depth_min_m_) + " and " + std::to_string(depth_max_m_) +
                     " (replay_eval.launch depth_range_min:=0.25 depth_range_max:=1 scores the near range)");
  }
  score_.reset(new ModelScore(label_, model_path_, depth_min_m_, depth_max_m_));
  score_->info() = {{"note", "live replay: the model ran in the nodelet; see its parameters"}};

  tf_buffer_.reset(new tf2_ros::Buffer(ros::Duration(30.0)));
  tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_));
  sub_depth_ = nh_.subscribe("depth/image", 5, &ReplayEvaluator::depthCb, this);
  sub_gt_ = nh_.subscribe("depth_gt/image", 5, &ReplayEvaluator::gtCb, this);
  sub_prior_ = nh_.subscribe("pose_prior", 20, &ReplayEvaluator::priorCb, this);
  depth_topic_ = sub_depth_.getTopic();
  gt_topic_ = sub_gt_.getTopic();
  prior_topic_ = sub_prior_.getTopic();
  pub_metrics_ = pnh_.advertise<std_msgs::String>("metrics", 1, true);
  started_ = last_message_ = last_publish_ = ros::WallTime::now();
  timer_ = nh_.createWallTimer(ros::WallDuration(0.1), &ReplayEvaluator::timerCb, this);
  ROS_INFO("replay_evaluator: scoring %s against %s (true pose from tf: %s, %s); report to %s", depth_topic_.c_str(),
           gt_topic_.c_str(), gravity_frame_.c_str(), floor_frame_.c_str(), report_dir_.c_str());
}

ReplayEvaluator::~ReplayEvaluator() = default;

void ReplayEvaluator::depthCb(const sensor_msgs::ImageConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++n_depth_;
  depth_[msg->header.stamp] = msg;
  last_message_ = ros::WallTime::now();
  any_message_ = true;
}

void ReplayEvaluator::gtCb(const sensor_msgs::ImageConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++n_gt_;
  gt_[msg->header.stamp] = msg;
  last_message_ = ros::WallTime::now();
  any_message_ = true;
}

void ReplayEvaluator::priorCb(const PosePriorConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++n_prior_;
  priors_[msg->header.stamp] = msg;
  if (pose_source_ == "unknown") pose_source_ = priorSourceName(priorFromMsg(*msg).source);
}

bool ReplayEvaluator::idle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return idle_timeout_s_ > 0.0 && any_message_ && (ros::WallTime::now() - last_message_).toSec() > idle_timeout_s_;
}

void ReplayEvaluator::timerCb(const ros::WallTimerEvent&) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return;
    pairAndScore(false);
  }
  if ((ros::WallTime::now() - last_publish_).toSec() >= publish_period_s_) {
    last_publish_ = ros::WallTime::now();
    publishMetrics();
  }
}

// Called with mutex_ held.
void ReplayEvaluator::pairAndScore(bool final_pass) {
  auto warn = [&](const std::string& kind, const std::string& text) {
    if (!warnings_.count(kind)) {
      warnings_[kind] = text;
      ROS_WARN("replay_evaluator: %s", text.c_str());
    }
    ++warning_counts_[kind];
  };
  ros::Time newest(0, 0);
  if (!depth_.empty()) newest = std::max(newest, depth_.rbegin()->first);
  if (!gt_.empty()) newest = std::max(newest, gt_.rbegin()->first);
  auto expired = [&](const ros::Time& t) { return final_pass || (newest - t).toSec() > pair_timeout_s_; };
  const RosBufferLookup lookup(*tf_buffer_);

  for (auto it = depth_.begin(); it != depth_.end();) {
    const ros::Time stamp = it->first;
    auto g = nearestStamp(gt_, stamp, tolerance_s_);
    if (g == gt_.end()) {
      if (expired(stamp)) {
        ++n_depth_unmatched_;
        it = depth_.erase(it);
      } else {
        ++it;
      }
      continue;
    }
    const sensor_msgs::ImageConstPtr gt = g->second;
    const std::string cam = ros_conv::tfFrameId(gt->header.frame_id.empty() ? it->second->header.frame_id
                                                                            : gt->header.frame_id);
    const TfResult tg = lookup.lookup(gravity_frame_, cam, gt->header.stamp, 0.0);
    const TfResult th = lookup.lookup(floor_frame_, cam, gt->header.stamp, 0.0);
    if (!tg.ok || !th.ok) {
      if (expired(stamp)) {
        ++n_no_true_pose_;
        warn("no_true_pose", "no true pose from tf at " + std::to_string(gt->header.stamp.toSec()) + ": " +
                                 (tg.ok ? th.error : tg.error) + " (the frame is not scored)");
        gt_.erase(g);
        it = depth_.erase(it);
      } else {
        ++it;
      }
      continue;
    }
    const CameraPose truth = poseFromGravityAlignedTransforms(tg.transform.rotation(), th.transform);
    cv::Mat d, t;
    std::string why;
    if (!depthGroundTruthFromMsg(*it->second, &d, &why)) {
      ++n_bad_;
      warn("bad_depth", depth_topic_ + ": " + why);
    } else if (!depthGroundTruthFromMsg(*gt, &t, &why)) {
      ++n_bad_;
      warn("bad_gt", gt_topic_ + ": " + why);
    } else {
      PosePriorInfo prior;
      bool have_prior = false;
      auto p = nearestStamp(priors_, stamp, tolerance_s_);
      if (p != priors_.end()) {
        prior = priorFromMsg(*p->second);
        have_prior = true;
        priors_.erase(p);
      }
      try {
        score_->addFrame(gt->header.stamp.toSec(), d, t, truth, have_prior ? &prior : nullptr);
      } catch (const InputError& e) {
        ++n_bad_;
        warn("score", std::string("frame not scored: ") + e.what() +
                          " (depth and ground truth must have the same size: run the nodelet with "
                          "output_resolution input and a ground truth registered to the colour camera)");
      }
    }
    gt_.erase(g);
    it = depth_.erase(it);
  }
  for (auto it = gt_.begin(); it != gt_.end();) {
    if (expired(it->first)) {
      ++n_gt_unmatched_;
      it = gt_.erase(it);
    } else {
      ++it;
    }
  }
  for (auto it = priors_.begin(); it != priors_.end();) {
    it = expired(it->first) ? priors_.erase(it) : std::next(it);
  }
}

void ReplayEvaluator::publishMetrics() {
  json j;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const DepthMetricsGroup g = score_->result().overall;
    const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(); };
    j = {{"model", label_},
         {"frames_scored", score_->frameCount()},
         {"abs_rel", num(g.pooled.abs_rel)},
         {"rmse_m", num(g.pooled.rmse)},
         {"delta1", num(g.pooled.delta1)},
         {"coverage", num(g.coverage)},
         {"depth_received", n_depth_},
         {"ground_truth_received", n_gt_},
         {"depth_unmatched", n_depth_unmatched_},
         {"ground_truth_unmatched", n_gt_unmatched_}};
  }
  std_msgs::String s;
  s.data = j.dump();
  pub_metrics_.publish(s);
}

std::int64_t ReplayEvaluator::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return score_->frameCount();
  finished_ = true;
  timer_.stop();
  pairAndScore(true);
  EvalReport r;
  r.tool = "replay_evaluator";
  r.depth_min_m = depth_min_m_;
  r.depth_max_m = depth_max_m_;
  r.title = "replay_evaluator: live replay of " + depth_topic_;
  r.source = {{"kind", "live"},
              {"depth_topic", depth_topic_},
              {"gt_topic", gt_topic_},
              {"pose_prior_topic", prior_topic_},
              {"duration_s", (ros::WallTime::now() - started_).toSec()}};
  r.pose_source = pose_source_;
  r.true_pose = {{"from", "tf"},
                 {"gravity_frame", gravity_frame_},
                 {"floor_frame", floor_frame_},
                 {"description", "from tf at each ground-truth stamp: gravity = -z of " + gravity_frame_ +
                                     ", height = z of the optical origin in " + floor_frame_}};
  r.counts = {{"depth_images", n_depth_},
              {"ground_truth_images", n_gt_},
              {"pose_priors", n_prior_},
              {"frames_scored", score_->frameCount()},
              {"depth_unmatched", n_depth_unmatched_},
              {"ground_truth_unmatched", n_gt_unmatched_},
              {"frames_without_true_pose", n_no_true_pose_},
              {"bad_messages", n_bad_}};
  for (const auto& kv : warnings_) {
    const std::int64_t n = warning_counts_[kv.first];
    r.warnings.push_back(n > 1 ? kv.second + " [" + std::to_string(n) + " times]" : kv.second);
  }
  if (n_gt_unmatched_ > 0) {
    r.warnings.push_back(std::to_string(n_gt_unmatched_) + " ground-truth image(s) had no depth image with the same "
                         "stamp (frames the nodelet dropped, skipped for lack of a pose, or published before the "
                         "evaluator subscribed)");
  }
  r.wall_s = (ros::WallTime::now() - started_).toSec();
  r.models.push_back(score_.get());
  try {
    const std::vector<std::string> written = writeEvalReport(report_dir_, r);
    ROS_INFO("replay_evaluator: %lld frames scored, %lld depth images unmatched, %lld ground truths unmatched\n%s",
             static_cast<long long>(score_->frameCount()), static_cast<long long>(n_depth_unmatched_),
             static_cast<long long>(n_gt_unmatched_), evalSummaryTable(r).c_str());
    for (const std::string& w : written) ROS_INFO("replay_evaluator: wrote %s", w.c_str());
  } catch (const InputError& e) {
    ROS_ERROR("replay_evaluator: %s", e.what());
  }
  return score_->frameCount();
}

}  // namespace pose_aware_depth
