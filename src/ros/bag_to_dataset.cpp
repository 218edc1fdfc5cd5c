#include "pose_aware_depth/ros/bag_to_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <ros/serialization.h>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <console_bridge/console.h>
#include <tf2/buffer_core.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/data/depth_plausibility.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/base/staging_folder.h"
#include "pose_aware_depth/core/base/stop_signals.h"
#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/tf_lookup.h"
#include "bag_convert_support.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;
using nlohmann::json;

using namespace bag_convert;

namespace {

constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedType = "sensor_msgs/CompressedImage";
/// Stamps on a topic that go back by more than this start a new pass (late tf or IMU messages stay
/// well within it; a bag loop jumps back by the bag's length).
constexpr double kTimeJumpS = 3.0;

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
  OutputRequest out_request = datasetFolderOutput("--out", o.out_dir);
  out_request.overwrite_flag = true;
  out_request.overwrite = o.overwrite;
  out_request.inputs = o.inputs;
  out_request.inputs.emplace_back("--bag", o.bag_path);
  // First, what a killed earlier run left (an output moved aside goes back): then the check sees it.
  removeStaleStaging(o.out_dir);
  const std::string out_dir = checkOutputPath(out_request);
  std::error_code ec;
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
                     " needs; record tf, or choose --pose-source fixed (the fixed pose of --config: fixed_pitch_deg, "
                     "fixed_roll_deg, fixed_height_m; default level at " + fixedText(kDefaultFixedHeightM) +
                     " m), or a --config with height_source: fixed and fixed_height_m beside pose_source: imu. "
                     "Topics in the bag:" + listing());
  }

  // ---- staging folder: renamed onto --out when complete, removed when the run fails or is stopped ----
  StagingFolder staging(out_dir);
  const fs::path tmp(staging.path());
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
  // tf2 logs every transform it rejects (TF_REPEATED_DATA on a looped bag: hundreds of lines, also
  // under --quiet); they are counted here and reported once instead.
  const console_bridge::LogLevel log_level = console_bridge::getLogLevel();
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);
  struct LogLevelGuard {
    console_bridge::LogLevel level;
    ~LogLevelGuard() { console_bridge::setLogLevel(level); }
  } log_guard{log_level};
  std::vector<tf2_msgs::TFMessage::ConstPtr> statics;
  if (have_static) {
    rosbag::View sv(bag, rosbag::TopicQuery(t.tf_static));
    for (const rosbag::MessageInstance& m : sv) {
      const tf2_msgs::TFMessage::ConstPtr msg = m.instantiate<tf2_msgs::TFMessage>();
      if (msg) statics.push_back(msg);
    }
  }
  for (const auto& msg : statics) feedTf(*msg, true);

  std::map<ros::Time, ImageMsg> images, depths;
  std::map<ros::Time, sensor_msgs::CameraInfoConstPtr> infos;
  std::map<std::string, std::int64_t> n;  // counters
  for (const char* k : {"colour_images", "camera_infos", "depth_images", "imu_messages", "tf_messages",
                        "frames_written", "skipped_waiting_for_pose", "skipped_stale_pose", "skipped_every",
                        "skipped_little_motion", "skipped_no_camera_info", "skipped_no_depth", "skipped_bad_image",
                        "skipped_bad_camera_info", "skipped_bad_depth", "skipped_size_changed",
                        "undecodable_messages", "depth_unmatched", "time_jumps"}) {
    n[k] = 0;
  }
  std::vector<FrameRecord> records;
  FloorPoseCheckSummary floor_check;
  DepthPlausibility plausibility;  // depth that cannot be right is not written
  std::int64_t image_index = 0;
  bool have_kept = false;
  Motion last_kept;
  int width = 0, height = 0;

  auto processFrame = [&](const ros::Time& stamp, const ImageMsg& img) {
    throwIfStopRequested();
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
      warnings.add("stale", "stale pose" + at + ": " + step.status + "; frame skipped (raise max_pose_age in the --config "
                            "file if the pose source is slower than that)");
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
    plausibility.add(depth);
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
  // A recording whose stamps jump back (a looped `rosbag play` recorded again, concatenated bags) is
  // converted pass by pass: the pending frames of a pass are finished, then its tf buffer and IMU state
  // are cleared (as the nodelet does on a time jump), and the new pass runs on its own clock (stamp
  // time = bag time - pass_offset), so its frames are paired and posed like the first pass's.
  ros::Duration pass_offset(0.0);
  std::map<std::string, ros::Time> pass_latest;  // newest stamp per topic in this pass
  auto newPassIf = [&](const std::string& topic, const ros::Time& stamp, const ros::Time& bag_time) {
    ros::Time& latest = pass_latest[topic];
    if (stamp + ros::Duration(kTimeJumpS) >= latest) {
      latest = std::max(latest, stamp);
      return;
    }
    const double back = (latest - stamp).toSec();
    processReady(bag_time - pass_offset, true);
    n["depth_unmatched"] += static_cast<std::int64_t>(depths.size());
    images.clear();
    depths.clear();
    infos.clear();
    buffer.clear();
    for (const auto& msg : statics) feedTf(*msg, true);
    pose_source.resetImu();
    pass_latest.clear();
    pass_latest[topic] = stamp;
    pass_offset = bag_time - stamp;
    ++n["time_jumps"];
    warnings.add("time_jump", "stamps on " + topic + " jump back by " + fixedText(back) + " s at bag time " +
                                  stampText(bag_time) + " (a looped or concatenated recording): the rest is "
                                  "converted as a new pass, with tf and the IMU filter started afresh");
  };
  auto stampOf = [](const tf2_msgs::TFMessage& m) {
    ros::Time t;
    for (const geometry_msgs::TransformStamped& tr : m.transforms) t = std::max(t, tr.header.stamp);
    return t;
  };
  try {
    rosbag::View view(bag, rosbag::TopicQuery(stream));
    for (const rosbag::MessageInstance& m : view) {
      throwIfStopRequested();
      const std::string topic = slashed(m.getTopic());
      now = std::max(now, m.getTime());
      try {
        if (topic == t.tf) {
          const tf2_msgs::TFMessage::ConstPtr msg = m.instantiate<tf2_msgs::TFMessage>();
          if (!msg) throw ros::serialization::StreamOverrunException("not a tf2_msgs/TFMessage");
          newPassIf(topic, stampOf(*msg), now);
          feedTf(*msg, false);
          ++n["tf_messages"];
        } else if (topic == t.imu) {
          const sensor_msgs::Imu::ConstPtr msg = m.instantiate<sensor_msgs::Imu>();
          if (!msg) throw ros::serialization::StreamOverrunException("not a sensor_msgs/Imu");
          ++n["imu_messages"];
          newPassIf(topic, msg->header.stamp, now);
          pose_source.addImu(ros_conv::imuFromMsg(*msg), msg->header.frame_id);
        } else if (topic == t.info) {
          const sensor_msgs::CameraInfo::ConstPtr msg = m.instantiate<sensor_msgs::CameraInfo>();
          if (!msg) throw ros::serialization::StreamOverrunException("not a sensor_msgs/CameraInfo");
          ++n["camera_infos"];
          newPassIf(topic, msg->header.stamp, now);
          infos[msg->header.stamp] = msg;
        } else {
          // The colour and depth topics may be the same only by mistake; colour wins.
          const bool is_image = topic == t.image;
          ImageMsg msg;
          if (!readImage(m, (is_image ? image_type : depth_type) == kCompressedType, &msg)) {
            throw ros::serialization::StreamOverrunException("not a " + (is_image ? image_type : depth_type));
          }
          newPassIf(topic, msg.header().stamp, now);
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
      processReady(now - pass_offset, false);
    }
  } catch (const StopRequested&) {
    throw;
  } catch (const std::exception& e) {
    complete = false;
    warnings.add("read_error", "reading the bag stopped at bag time " + stampText(now) + ": " + e.what() +
                                   "; the dataset holds the frames before that (corrupt or truncated bag?)");
  }
  processReady(now - pass_offset, true);
  n["depth_unmatched"] += static_cast<std::int64_t>(depths.size());
  bag.close();
  if (n_tf_rejected > 0) {
    warnings.add("tf_rejected", std::to_string(n_tf_rejected) + " transform(s) were rejected by tf2: a stamp "
                                                                "already in its buffer (the same transform twice), "
                                                                "NaN, an unnormalised quaternion or an empty frame id");
  }

  BagToDatasetResult result;
  if (o.floor_check_every > 0) {
    result.floor_check = floor_check.toJson(o.floor_check_thresholds);
    result.floor_check["every"] = o.floor_check_every;
    result.floor_check_warning = floor_check.warning(o.floor_check_thresholds);
    result.floor_check_not_judged = floor_check.notJudgedReason(o.floor_check_thresholds);
    if (!result.floor_check_warning.empty()) {
      warnings.add("floor_check", "floor check: " + result.floor_check_warning);
    }
    if (!result.floor_check_not_judged.empty()) {
      warnings.add("floor_check", "floor check: " + result.floor_check_not_judged);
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

  const std::string depth_problem = plausibility.problem("depth on " + t.gt);
  if (!depth_problem.empty()) {
    throw InputError("bag '" + path + "': " + depth_problem + "; nothing was written (check --gt-topic)");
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
  staging.publish();
  return result;
}

}  // namespace pose_aware_depth
