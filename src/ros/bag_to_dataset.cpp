#include "pose_aware_depth/ros/bag_to_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <unistd.h>

#include <ros/serialization.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2/buffer_core.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/tf_lookup.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedType = "sensor_msgs/CompressedImage";

std::string slashed(const std::string& topic) { return topic.empty() || topic[0] == '/' ? topic : "/" + topic; }

std::string stampText(const ros::Time& t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", t.toSec());
  return buf;
}

/// Each kind of warning once (the sink sees the first), with a count.
class Warnings {
 public:
  explicit Warnings(std::function<void(const std::string&)> sink) : sink_(std::move(sink)) {}
  void add(const std::string& kind, const std::string& text) {
    auto it = seen_.find(kind);
    if (it != seen_.end()) {
      ++it->second.second;
      return;
    }
    order_.push_back(kind);
    seen_[kind] = {text, 1};
    if (sink_) sink_(text);
  }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    for (const std::string& k : order_) {
      const auto& e = seen_.at(k);
      out.push_back(e.second > 1 ? e.first + " [" + std::to_string(e.second) + " times]" : e.first);
    }
    return out;
  }

 private:
  std::function<void(const std::string&)> sink_;
  std::map<std::string, std::pair<std::string, std::int64_t>> seen_;
  std::vector<std::string> order_;
};

/// The entry with the stamp nearest to t within tol, or end().
template <class Map>
typename Map::iterator nearestStamp(Map& m, const ros::Time& t, double tol) {
  auto best = m.end();
  double best_dt = tol;
  const ros::Time lo = t.toSec() > tol ? t - ros::Duration(tol) : ros::Time(0, 0);
  for (auto it = m.lower_bound(lo); it != m.end() && it->first <= t + ros::Duration(tol); ++it) {
    const double dt = std::abs((it->first - t).toSec());
    if (dt <= best_dt) {
      best_dt = dt;
      best = it;
    }
  }
  return best;
}

/// A colour or depth message of either type (one of the pointers is set).
struct ImageMsg {
  sensor_msgs::ImageConstPtr raw;
  sensor_msgs::CompressedImageConstPtr compressed;
  const std_msgs::Header& header() const { return raw ? raw->header : compressed->header; }
};

/// Angle (deg) and distance (m) between two camera poses.
struct Motion {
  bool from_tf = false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // gravity_frame <- camera (from_tf)
  CameraPose prior;
};

void motionBetween(const Motion& a, const Motion& b, double* deg, double* m) {
  if (a.from_tf && b.from_tf) {
    const Eigen::AngleAxisd d(a.T.linear().transpose() * b.T.linear());
    *deg = std::abs(d.angle()) * 180.0 / M_PI;
    *m = (a.T.translation() - b.T.translation()).norm();
    return;
  }
  const Eigen::Vector3d ga = gravityFromPitchRoll(a.prior.pitch, a.prior.roll);
  const Eigen::Vector3d gb = gravityFromPitchRoll(b.prior.pitch, b.prior.roll);
  *deg = std::acos(std::max(-1.0, std::min(1.0, ga.dot(gb)))) * 180.0 / M_PI;
  *m = std::abs(a.prior.height - b.prior.height);
}

bool hasBagMagic(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char buf[13] = {0};
  f.read(buf, 13);
  return f.gcount() == 13 && std::memcmp(buf, "#ROSBAG V2.0\n", 13) == 0;
}

}  // namespace

BagToDatasetResult bagToDataset(const BagToDatasetOptions& o) {
  // ---- options ----
  if (o.every < 1) throw InputError("--every " + std::to_string(o.every) + " must be >= 1");
  if (!(o.min_motion_deg >= 0.0) || !(o.min_motion_m >= 0.0)) {
    throw InputError("--min-motion-deg and --min-motion-m must be >= 0");
  }
  if (!(o.stamp_tolerance_s >= 0.0) || !(o.reorder_window_s >= 0.0)) {
    throw InputError("--stamp-tolerance and --reorder-window must be >= 0");
  }
  if (!(o.val_fraction >= 0.0 && o.test_fraction >= 0.0 && o.val_fraction + o.test_fraction < 1.0)) {
    throw InputError("--val-fraction and --test-fraction must be >= 0 and add up to less than 1");
  }
  if (o.scene_id < 0) throw InputError("--scene-id must be >= 0");
  if (o.floor_check_every < 0) throw InputError("--floor-check-every must be >= 1 (0: no floor check)");
  if (o.pose.source == PoseSourceKind::kPredicted) {
    throw InputError("--pose-source predicted cannot label training data (the labels would be the network's own "
                     "guess): use imu, tf or fixed");
  }
  if (o.out_dir.empty()) throw InputError("--out: no output folder given");
  std::error_code ec;
  const fs::path out(o.out_dir);
  if (fs::exists(out, ec) && !o.overwrite) {
    throw InputError("--out '" + o.out_dir + "' exists already: choose a new folder, or pass --overwrite to replace it");
  }
  PosePolicy policy = o.pose;
  policy.imu_wait_s = 0.0;  // offline: the IMU data is already there
  policy.tf_timeout_s = 0.0;
  FramePoseSource pose_source(policy, o.imu, nullptr);

  // ---- the bag and its topics ----
  const std::string& path = o.bag_path;
  if (!fs::exists(path, ec)) throw InputError("bag '" + path + "' does not exist");
  if (!fs::is_regular_file(path, ec) || !hasBagMagic(path)) {
    throw InputError("'" + path + "' is not a ROS bag (no '#ROSBAG V2.0' header): give a bag recorded with "
                     "rosbag record");
  }
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw InputError("bag '" + path + "' cannot be opened (" + e.what() + "): if the recording was cut short, run "
                     "`rosbag reindex " + path + "` and try again");
  }
  const BagEvalTopics t{slashed(o.topics.image), slashed(o.topics.info), slashed(o.topics.gt),
                        slashed(o.topics.imu),   slashed(o.topics.tf),   slashed(o.topics.tf_static)};
  std::map<std::string, std::pair<std::string, std::uint32_t>> topics;  // type, messages
  ros::Time bag_begin;
  {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) topics[slashed(c->topic)].first = c->datatype;
    for (auto& kv : topics) kv.second.second = rosbag::View(bag, rosbag::TopicQuery(kv.first)).size();
    if (all.size() > 0) bag_begin = all.getBeginTime();
  }
  auto listing = [&] {
    std::string s;
    for (const auto& kv : topics) {
      s += "\n  " + kv.first + " (" + kv.second.first + ", " + std::to_string(kv.second.second) + " messages)";
    }
    return s.empty() ? std::string(" (none: the bag is empty)") : s;
  };
  auto require = [&](const std::string& topic, const std::vector<std::string>& types, const std::string& flag,
                     const std::string& what) {
    const auto it = topics.find(topic);
    if (it == topics.end() || it->second.second == 0) {
      throw InputError("bag '" + path + "' has no messages on " + topic + " (" + what + "); choose the topic with " +
                       flag + ". Topics in the bag:" + listing());
    }
    if (std::find(types.begin(), types.end(), it->second.first) == types.end()) {
      std::string expected;
      for (const std::string& ty : types) expected += (expected.empty() ? "" : " or ") + ty;
      throw InputError("bag '" + path + "': " + topic + " carries " + it->second.first + ", expected " + expected +
                       " (" + what + "); choose another topic with " + flag);
    }
    return it->second.first;
  };
  const std::string image_type = require(t.image, {kImageType, kCompressedType}, "--image-topic",
                                         "the rectified colour images");
  require(t.info, {"sensor_msgs/CameraInfo"}, "--info-topic", "the colour camera's intrinsics");
  const std::string depth_type = require(t.gt, {kImageType, kCompressedType}, "--gt-topic",
                                         "the depth, registered to the colour camera");
  if (pose_source.needsImu()) require(t.imu, {"sensor_msgs/Imu"}, "--imu-topic", "pose source imu");
  const bool have_tf = topics.count(t.tf) && topics[t.tf].second > 0;
  const bool have_static = topics.count(t.tf_static) && topics[t.tf_static].second > 0;
  const bool tf_needed = pose_source.policy().source == PoseSourceKind::kTf ||
                         pose_source.policy().height_source == HeightSourceKind::kTf;
  if (tf_needed && !have_tf && !have_static) {
    throw InputError("bag '" + path + "' has no tf (" + t.tf + ", " + t.tf_static + "), which pose source " +
                     poseSourceName(pose_source.policy().source) + " / height source " +
                     heightSourceName(pose_source.policy().height_source) +
                     " needs; choose --pose-source / --height-source fixed with --fixed-height, or record tf. "
                     "Topics in the bag:" + listing());
  }

  // ---- temporary output folder ----
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  const fs::path tmp = parent / (out.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  struct TmpGuard {
    fs::path p;
    bool keep = false;
    ~TmpGuard() {
      std::error_code e;
      if (!keep) fs::remove_all(p, e);
    }
  } guard{tmp};
  createDatasetFolder(tmp.string(), /*overwrite=*/false);

  // ---- streaming ----
  Warnings warnings(o.warn);
  tf2::BufferCore buffer(ros::Duration(60.0));
  const BufferCoreLookup lookup(buffer);
  std::int64_t n_tf_rejected = 0;
  auto feedTf = [&](const tf2_msgs::TFMessage& m, bool is_static) {
    for (const geometry_msgs::TransformStamped& tr : m.transforms) {
      geometry_msgs::TransformStamped x = tr;
      x.header.frame_id = ros_conv::tfFrameId(x.header.frame_id);
      x.child_frame_id = ros_conv::tfFrameId(x.child_frame_id);
      if (!buffer.setTransform(x, "bag", is_static)) ++n_tf_rejected;
    }
  };
  if (have_static) {
    rosbag::View sv(bag, rosbag::TopicQuery(t.tf_static));
    for (const rosbag::MessageInstance& m : sv) {
      const tf2_msgs::TFMessage::ConstPtr msg = m.instantiate<tf2_msgs::TFMessage>();
      if (msg) feedTf(*msg, true);
    }
  }

  std::map<ros::Time, ImageMsg> images, depths;
  std::map<ros::Time, sensor_msgs::CameraInfoConstPtr> infos;
  std::map<std::string, std::int64_t> n;  // counters
  for (const char* k : {"colour_images", "camera_infos", "depth_images", "imu_messages", "tf_messages",
                        "frames_written", "skipped_waiting_for_pose", "skipped_stale_pose", "skipped_every",
                        "skipped_little_motion", "skipped_no_camera_info", "skipped_no_depth", "skipped_bad_image",
                        "skipped_bad_camera_info", "skipped_bad_depth", "skipped_size_changed",
                        "undecodable_messages", "depth_unmatched"}) {
    n[k] = 0;
  }
  std::vector<FrameRecord> records;
  FloorPoseCheckSummary floor_check;
  std::int64_t image_index = 0;
  bool have_kept = false;
  Motion last_kept;
  int width = 0, height = 0;

  auto processFrame = [&](const ros::Time& stamp, const ImageMsg& img) {
    const std::int64_t index = image_index++;
    const std::string at = " (image " + std::to_string(index) + ", stamp " + stampText(stamp) + ")";
    FrameInput in;
    in.stamp = img.header().stamp;
    in.frame_id = ros_conv::tfFrameId(img.header().frame_id);
    const PoseStep step = pose_source.estimate(in, &lookup);
    if (!step.issue.empty()) {
      warnings.add("pose:" + step.issue.kind, step.issue.what + at + ". Fix: " + step.issue.fix);
    }
    if (step.outcome == FrameOutcome::kWaitingForPose) {
      ++n["skipped_waiting_for_pose"];
      warnings.add("waiting", "no pose yet" + at + ": " + step.status + "; frames are skipped until the pose source "
                              "has data");
      return;
    }
    if (step.outcome == FrameOutcome::kSkippedStale || step.prior.stale) {
      ++n["skipped_stale_pose"];
      warnings.add("stale", "stale pose" + at + ": " + step.status + "; frame skipped (raise --max-pose-age if the "
                            "pose source is slower than that)");
      return;
    }
    if (index % o.every != 0) {
      ++n["skipped_every"];
      return;
    }
    Motion here;
    here.prior = step.pose;
    {
      const TfResult g = lookup.lookup(pose_source.policy().gravity_frame, in.frame_id, in.stamp, 0.0);
      if (g.ok) {
        here.from_tf = true;
        here.T = g.transform;
      }
    }
    if (have_kept && (o.min_motion_deg > 0.0 || o.min_motion_m > 0.0)) {
      double deg = 0.0, m = 0.0;
      motionBetween(last_kept, here, &deg, &m);
      const bool moved = (o.min_motion_deg > 0.0 && deg >= o.min_motion_deg) ||
                         (o.min_motion_m > 0.0 && m >= o.min_motion_m);
      if (!moved) {
        ++n["skipped_little_motion"];
        return;
      }
    }
    const auto info_it = nearestStamp(infos, stamp, o.stamp_tolerance_s);
    if (info_it == infos.end()) {
      ++n["skipped_no_camera_info"];
      warnings.add("no_info", t.image + ": no camera_info on " + t.info + " within " +
                                  std::to_string(o.stamp_tolerance_s) + " s" + at +
                                  "; frame skipped (raise --stamp-tolerance if the driver stamps them apart)");
      return;
    }
    const auto depth_it = nearestStamp(depths, stamp, o.stamp_tolerance_s);
    if (depth_it == depths.end()) {
      ++n["skipped_no_depth"];
      warnings.add("no_depth", t.image + ": no depth on " + t.gt + " within " + std::to_string(o.stamp_tolerance_s) +
                                   " s" + at + "; frame skipped (check --gt-topic, or raise --stamp-tolerance)");
      return;
    }
    const ImageMsg depth_msg = depth_it->second;
    depths.erase(depth_it);
    cv::Mat rgb;
    const ros_conv::InputProblem ip =
        img.raw ? ros_conv::rgbFromImage(img.raw, &rgb) : ros_conv::rgbFromCompressed(*img.compressed, &rgb);
    if (!ip.ok()) {
      ++n["skipped_bad_image"];
      warnings.add("bad_image:" + ip.what, t.image + ": " + ip.what + at + "; frame skipped. Fix: " + ip.fix);
      return;
    }
    cv::Mat depth;
    std::string why;
    if (depth_msg.raw) {
      if (!depthGroundTruthFromMsg(*depth_msg.raw, &depth, &why)) depth.release();
    } else {
      const ros_conv::InputProblem dp = ros_conv::depthFromCompressed(*depth_msg.compressed, &depth);
      if (!dp.ok()) {
        why = dp.what + ". Fix: " + dp.fix;
        depth.release();
      }
    }
    if (depth.empty()) {
      ++n["skipped_bad_depth"];
      warnings.add("bad_depth:" + why, t.gt + ": " + why + at + "; frame skipped");
      return;
    }
    if (depth.size() != rgb.size()) {
      ++n["skipped_bad_depth"];
      warnings.add("depth_size", t.gt + ": depth " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                                     " differs from the colour image " + std::to_string(rgb.cols) + "x" +
                                     std::to_string(rgb.rows) + at +
                                     "; depth must be registered to the colour camera (depth_image_proc/register, "
                                     "or the driver's aligned-depth topic); frame skipped");
      return;
    }
    const ros_conv::CameraInfoResult ci = ros_conv::intrinsicsFromCameraInfo(*info_it->second, rgb.cols, rgb.rows);
    if (!ci.problem.ok()) {
      ++n["skipped_bad_camera_info"];
      warnings.add("bad_info:" + ci.problem.what,
                   t.info + ": " + ci.problem.what + at + "; frame skipped. Fix: " + ci.problem.fix);
      return;
    }
    if (ci.distortion_nonzero) {
      warnings.add("distortion", t.info + ": non-zero distortion coefficients; the dataset format needs rectified "
                                          "images (record image_proc's image_rect_color)");
    }
    if (width == 0) {
      width = rgb.cols;
      height = rgb.rows;
    } else if (rgb.cols != width || rgb.rows != height) {
      ++n["skipped_size_changed"];
      warnings.add("size_changed", t.image + ": image size changed from " + std::to_string(width) + "x" +
                                       std::to_string(height) + " to " + std::to_string(rgb.cols) + "x" +
                                       std::to_string(rgb.rows) + at + "; frames of the new size are skipped (a "
                                       "dataset has one image size: convert each part of the bag separately)");
      return;
    }
    FrameRecord rec;
    rec.id = index;
    rec.scene_id = o.scene_id;
    rec.pose = step.pose;
    rec.intrinsics = ci.intrinsics;
    rec.T_world_cam = Eigen::Isometry3d::Identity();
    rec.T_world_cam.linear() = worldFromCameraRotation(0.0, step.pose.pitch, step.pose.roll);
    rec.T_world_cam.translation() = Eigen::Vector3d(0.0, 0.0, step.pose.height);
    writeFrameImages(tmp.string(), rec.id, rgb, depth);
    if (o.floor_check_every > 0 && static_cast<std::int64_t>(records.size()) % o.floor_check_every == 0) {
      floor_check.add(checkPoseAgainstFloor(depth, ci.intrinsics, step.pose));
    }
    records.push_back(rec);
    ++n["frames_written"];
    have_kept = true;
    last_kept = here;
  };

  auto processReady = [&](const ros::Time& now, bool flush) {
    while (!images.empty() && (flush || images.begin()->first + ros::Duration(o.reorder_window_s) <= now)) {
      const auto it = images.begin();
      const ros::Time stamp = it->first;
      const ImageMsg img = it->second;
      images.erase(it);
      processFrame(stamp, img);
    }
    const double keep_s = o.reorder_window_s + o.stamp_tolerance_s + 1.0;
    const ros::Time horizon = now.toSec() > keep_s ? now - ros::Duration(keep_s) : ros::Time(0, 0);
    const ros::Time oldest = images.empty() ? horizon : std::min(horizon, images.begin()->first);
    const ros::Time cut = oldest.toSec() > o.stamp_tolerance_s ? oldest - ros::Duration(o.stamp_tolerance_s)
                                                               : ros::Time(0, 0);
    while (!depths.empty() && depths.begin()->first < cut) {
      ++n["depth_unmatched"];
      depths.erase(depths.begin());
    }
    while (!infos.empty() && infos.begin()->first < cut) infos.erase(infos.begin());
  };

  bool complete = true;
  std::vector<std::string> stream = {t.image, t.info, t.gt};
  if (have_tf) stream.push_back(t.tf);
  if (pose_source.needsImu()) stream.push_back(t.imu);
  ros::Time now = bag_begin;
  auto readImage = [&](const rosbag::MessageInstance& m, bool compressed, ImageMsg* out) {
    if (compressed) {
      out->compressed = m.instantiate<sensor_msgs::CompressedImage>();
      return static_cast<bool>(out->compressed);
    }
    out->raw = m.instantiate<sensor_msgs::Image>();
    return static_cast<bool>(out->raw);
  };
  try {
    rosbag::View view(bag, rosbag::TopicQuery(stream));
    for (const rosbag::MessageInstance& m : view) {
      const std::string topic = slashed(m.getTopic());
      now = std::max(now, m.getTime());
      try {
        if (topic == t.tf) {
          const tf2_msgs::TFMessage::ConstPtr msg = m.instantiate<tf2_msgs::TFMessage>();
          if (!msg) throw ros::serialization::StreamOverrunException("not a tf2_msgs/TFMessage");
          feedTf(*msg, false);
          ++n["tf_messages"];
        } else if (topic == t.imu) {
          const sensor_msgs::Imu::ConstPtr msg = m.instantiate<sensor_msgs::Imu>();
          if (!msg) throw ros::serialization::StreamOverrunException("not a sensor_msgs/Imu");
          ++n["imu_messages"];
          pose_source.addImu(ros_conv::imuFromMsg(*msg), msg->header.frame_id);
        } else if (topic == t.info) {
          const sensor_msgs::CameraInfo::ConstPtr msg = m.instantiate<sensor_msgs::CameraInfo>();
          if (!msg) throw ros::serialization::StreamOverrunException("not a sensor_msgs/CameraInfo");
          ++n["camera_infos"];
          infos[msg->header.stamp] = msg;
        } else {
          // The colour and depth topics may be the same only by mistake; colour wins.
          const bool is_image = topic == t.image;
          ImageMsg msg;
          if (!readImage(m, (is_image ? image_type : depth_type) == kCompressedType, &msg)) {
            throw ros::serialization::StreamOverrunException("not a " + (is_image ? image_type : depth_type));
          }
          if (is_image) {
            ++n["colour_images"];
            images[msg.header().stamp] = msg;
          } else {
            ++n["depth_images"];
            depths[msg.header().stamp] = msg;
          }
        }
      } catch (const ros::serialization::StreamOverrunException& e) {
        ++n["undecodable_messages"];
        warnings.add("undecodable:" + topic, "a message on " + topic + " at bag time " + stampText(m.getTime()) +
                                                 " cannot be decoded (" + e.what() + "); skipped");
      }
      processReady(now, false);
    }
  } catch (const std::exception& e) {
    complete = false;
    warnings.add("read_error", "reading the bag stopped at bag time " + stampText(now) + ": " + e.what() +
                                   "; the dataset holds the frames before that (corrupt or truncated bag?)");
  }
  processReady(now, true);
  n["depth_unmatched"] += static_cast<std::int64_t>(depths.size());
  bag.close();
  if (n_tf_rejected > 0) {
    warnings.add("tf_rejected", std::to_string(n_tf_rejected) + " transform(s) were rejected by tf2 (NaN, "
                                                                "unnormalised quaternion or empty frame ids)");
  }

  BagToDatasetResult result;
  if (o.floor_check_every > 0) {
    result.floor_check = floor_check.toJson(o.floor_check_thresholds);
    result.floor_check["every"] = o.floor_check_every;
    result.floor_check_warning = floor_check.warning(o.floor_check_thresholds);
    if (!result.floor_check_warning.empty()) {
      warnings.add("floor_check", "floor check: " + result.floor_check_warning);
    }
  }
  result.complete = complete;
  result.counts = json(n);
  result.counts["tf_rejected"] = n_tf_rejected;
  result.warnings = warnings.lines();
  result.frames_written = n["frames_written"];
  if (records.empty()) {
    std::string why;
    for (const std::string& w : result.warnings) why += "\n  - " + w;
    throw InputError("bag '" + path + "': no frame could be converted, nothing was written (" +
                     std::to_string(n["colour_images"]) + " colour images read)" +
                     (why.empty() ? std::string() : ". Reasons:" + why));
  }

  // ---- splits: contiguous blocks of time ----
  const std::size_t count = records.size();
  const std::size_t n_test = static_cast<std::size_t>(std::floor(o.test_fraction * count));
  const std::size_t n_val = static_cast<std::size_t>(std::floor(o.val_fraction * count));
  const std::size_t n_train = count - n_val - n_test;
  std::vector<std::int64_t> train, val, test;
  for (std::size_t i = 0; i < count; ++i) {
    (i < n_train ? train : i < n_train + n_val ? val : test).push_back(records[i].id);
  }
  writeFramesCsv((tmp / "frames.csv").string(), records);
  fs::create_directories(tmp / "splits", ec);
  const std::string bag_name = fs::path(path).filename().string();
  writeFrameList((tmp / "splits" / "train.txt").string(), train, "first block of " + bag_name);
  writeFrameList((tmp / "splits" / "val.txt").string(), val, "middle block of " + bag_name);
  writeFrameList((tmp / "splits" / "test.txt").string(), test, "last block of " + bag_name);
  const PosePolicy& pp = pose_source.policy();
  json meta = {{"format_version", kDatasetFormatVersion},
               {"dataset_id", "bag-" + fs::path(path).stem().string()},
               {"generator", "padepth bag-to-dataset"},
               {"bag", bag_name},
               {"complete", complete},
               {"topics",
                {{"image", t.image}, {"image_type", image_type}, {"info", t.info}, {"depth", t.gt},
                 {"depth_type", depth_type}, {"imu", pose_source.needsImu() ? json(t.imu) : json()},
                 {"tf", {t.tf, t.tf_static}}}},
               {"pose",
                {{"source", poseSourceName(pp.source)},
                 {"height_source", heightSourceName(pp.height_source)},
                 {"gravity_frame", pp.gravity_frame},
                 {"floor_frame", pp.floor_frame},
                 {"max_pose_age_s", pp.max_pose_age_s},
                 {"description", "pitch, roll and height are the nodelet's pose prior at each image stamp "
                                 "(FramePoseSource); T_world_cam carries no yaw or x, y"}}},
               {"every", o.every},
               {"min_motion_deg", o.min_motion_deg},
               {"min_motion_m", o.min_motion_m},
               {"frame_ids", "index of the colour image in the bag, in stamp order"},
               {"splits", "contiguous blocks of time: train, val, test"},
               {"scenes", 1},
               {"frames", static_cast<std::int64_t>(count)},
               {"width_px", width},
               {"height_px", height},
               {"counts", result.counts},
               {"warnings", result.warnings}};
  if (o.floor_check_every > 0) meta["floor_check"] = result.floor_check;
  writeMetaJson((tmp / "meta.json").string(), meta);

  // ---- publish: the old folder goes only once the new one is complete ----
  if (fs::exists(out, ec)) {
    const fs::path old = parent / (out.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::rename(out, old, ec);
    if (ec) throw InputError("--out '" + o.out_dir + "' cannot be replaced: " + ec.message());
    fs::rename(tmp, out, ec);
    if (ec) {
      std::error_code e2;
      fs::rename(old, out, e2);
      throw InputError("--out '" + o.out_dir + "' cannot be written: " + ec.message());
    }
    fs::remove_all(old, ec);
  } else {
    fs::rename(tmp, out, ec);
    if (ec) throw InputError("--out '" + o.out_dir + "' cannot be written: " + ec.message());
  }
  guard.keep = true;
  return result;
}

}  // namespace pose_aware_depth
