#include "pose_aware_depth/ros/depth_nodelet.h"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <boost/bind/bind.hpp>
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/camera_common.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/package.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "pose_aware_depth/DepthNodeletConfig.h"
#include "pose_aware_depth/PoseCheck.h"
#include "pose_aware_depth/PosePrior.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/model_contract.h"
#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {

namespace {
constexpr double kDeg = M_PI / 180.0;
using SteadyClock = std::chrono::steady_clock;

std::string fixed3(double v) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << v;
  return s.str();
}
}  // namespace

DepthNodelet::~DepthNodelet() {
  reconfigure_.reset();  // no reconfigureCb from here on
  // Stop the worker first: its waits are all timed (slot take 0.1 s, tf / IMU waits of tf_timeout /
  // imu_wait), so the join ends after at most one forward.
  stop_ = true;
  slot_.close();
  if (worker_.joinable()) worker_.join();
}

bool DepthNodelet::readParameters(FramePipelineConfig* c) {
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  const std::string share = ros::package::getPath("pose_aware_depth");
  const std::string default_model = (share.empty() ? std::string(".") : share) + "/models/default_cpp_pda.pt";
  pnh.param<std::string>("model_path", c->model_path, default_model);
  pnh.param<std::string>("pose_model_path", c->pose_model_path, "");
  pnh.param<std::string>("device", c->device, "cpu");
  pnh.param("num_threads", num_threads_, 0);

  std::string pose_source, height_source, on_stale, output_resolution;
  pnh.param<std::string>("pose_source", pose_source, "imu");
  pnh.param<std::string>("height_source", height_source, "");
  pnh.param<std::string>("on_stale_pose", on_stale, "skip");
  pnh.param<std::string>("output_resolution", output_resolution, "input");
  pnh.param<std::string>("gravity_frame", c->pose.gravity_frame, "odom");
  pnh.param<std::string>("floor_frame", c->pose.floor_frame, "base_footprint");
  double pitch_deg = 90.0, roll_deg = 0.0, ceiling = 0.0;
  pnh.param("fixed_pitch_deg", pitch_deg, 90.0);
  pnh.param("fixed_roll_deg", roll_deg, 0.0);
  pnh.param("fixed_height_m", c->pose.fixed.height, 1.5);
  c->pose.fixed.pitch = pitch_deg * kDeg;
  c->pose.fixed.roll = roll_deg * kDeg;
  pnh.param("ceiling_height", ceiling, 0.0);
  c->ceiling_m = ceiling > 0.0 ? ceiling : std::numeric_limits<double>::quiet_NaN();
  pnh.param<std::string>("align", c->align, "auto");
  pnh.param("align_smoothing_s", c->align_smoothing_s, 1.0);
  pnh.param("align_ceiling_height", c->align_ceiling_m, 0.0);
  pnh.param("min_confidence", c->min_confidence, 0.0);
  pnh.param("confidence_flip", c->confidence_flip, false);
  pnh.param("confidence_front_scale", c->confidence.front_scale, c->confidence.front_scale);
  pnh.param("confidence_edge_scale", c->confidence.edge_scale, c->confidence.edge_scale);
  pnh.param("pose_check", c->pose_check, false);
  pnh.param("pose_check_window_s", c->pose_check_options.window_s, 1.5);
  pnh.param("pose_check_min_frames", c->pose_check_options.min_frames, 5);
  pnh.param("pose_check_max_height_error_m", c->pose_check_options.max_height_error_m, 0.15);
  pnh.param("pose_check_max_pitch_error_deg", c->pose_check_options.max_pitch_error_deg, 5.0);
  pnh.param("pose_check_max_roll_error_deg", c->pose_check_options.max_roll_error_deg, 5.0);
  pnh.param("max_pose_age", c->pose.max_pose_age_s, 0.2);
  pnh.param("tf_timeout", c->pose.tf_timeout_s, 0.05);
  pnh.param("imu_wait", c->pose.imu_wait_s, 0.05);
  pnh.param("imu_use_orientation", c->pose.imu_use_orientation, true);
  pnh.param("imu_time_constant", c->imu.time_constant_s, 1.5);
  pnh.param("imu_accel_gate_sigma", c->imu.accel_gate_sigma, 0.5);
  pnh.param("imu_gravity", c->imu.gravity, 9.80665);
  pnh.param("imu_history", c->imu.history_s, 5.0);
  pnh.param("imu_max_gap", c->imu.max_gap_s, 0.5);
  pnh.param("publish_cpp_map", publish_cpp_map_, true);
  pnh.param("queue_size", queue_size_, 5);
  pnh.param("imu_queue_size", imu_queue_size_, 400);
  pnh.param("warn_period", warn_period_s_, 5.0);
  double max_rate = 0.0;
  pnh.param("max_output_rate", max_rate, 0.0);
  try {
    if (!(std::isfinite(max_rate) && max_rate >= 0.0)) {
      throw InputError("max_output_rate " + std::to_string(max_rate) + " Hz must be finite and >= 0 (0 = unlimited)");
    }
    max_output_rate_ = max_rate;
    c->pose.source = parsePoseSource(pose_source);
    c->pose.height_source = parseHeightSource(height_source, c->pose.source);
    c->pose.on_stale = parseStalePolicy(on_stale);
    c->output_resolution = parseOutputResolution(output_resolution);
    c->pose.validate();
    c->imu.validate();
    if (!(std::isfinite(c->min_confidence) && c->min_confidence >= 0.0 && c->min_confidence <= 1.0)) {
      throw InputError("min_confidence " + std::to_string(c->min_confidence) + " must be in [0, 1] (0 = off)");
    }
    if (!(std::isfinite(c->confidence.front_scale) && c->confidence.front_scale >= 0.0 &&
          std::isfinite(c->confidence.edge_scale) && c->confidence.edge_scale >= 0.0)) {
      throw InputError("confidence_front_scale and confidence_edge_scale must be >= 0 (0 = that factor off)");
    }
    if (queue_size_ < 1 || imu_queue_size_ < 1) throw InputError("queue_size and imu_queue_size must be >= 1");
    const std::string outputs_problem = outputs_.readParameters(pnh);
    if (!outputs_problem.empty()) throw InputError(outputs_problem);
  } catch (const InputError& e) {
    init_error_ = std::string("parameter error: ") + e.what();
    return false;
  }
  return true;
}

void DepthNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  image_topic_ = nh.resolveName("image");
  info_topic_ = image_transport::getCameraInfoTopic(image_topic_);
  imu_topic_ = nh.resolveName("imu");
  compressed_topic_ = image_topic_ + "/compressed";
  std::string transport;
  pnh.param<std::string>("image_transport", transport, "raw");
  compressed_input_ = transport == "compressed";

  // Nothing below may throw out of onInit: a bad model or parameter leaves the nodelet loaded, idle
  // and reporting ERROR, and the manager (and its other nodelets) untouched.
  if (readParameters(&config_)) {
    try {
      const int threads = setTorchThreads(num_threads_);
      NODELET_INFO_STREAM("LibTorch intra-op threads: " << threads
                          << " (process-wide: every nodelet in this manager shares them)");
      pipeline_.reset(new FramePipeline(config_));
      pipeline_->setMinConfidence(config_.min_confidence);
    } catch (const std::exception& e) {
      init_error_ = e.what();
      pipeline_.reset();
    }
  }
  if (pipeline_) {
    const ModelContract& c = pipeline_->predictor().contract();
    NODELET_INFO_STREAM("loaded depth model '" << config_.model_path << "' (" << c.architecture << ", "
                        << poseEncodingName(c.pose_encoding) << ", " << c.input_width << "x" << c.input_height
                        << ", depth " << c.depth_min_m << "-" << c.depth_max_m << " m)");
    if (!pipeline_->needsPrior()) {
      NODELET_INFO_STREAM("model '" << config_.model_path
                          << "' takes no pose (RGB-only): running without a pose; pose_source "
                          << poseSourceName(config_.pose.source) << " is ignored");
    } else {
      if (pipeline_->aligning()) {
        NODELET_INFO_STREAM("output " << depthOutputKindName(c.output_kind) << ": aligned to the pose prior's floor"
                            << " (align " << config_.align << ", align_smoothing_s " << config_.align_smoothing_s
                            << " s)");
      }
      NODELET_INFO_STREAM("pose_source " << poseSourceName(config_.pose.source) << ", height_source "
                          << heightSourceName(config_.pose.height_source) << ", on_stale_pose "
                          << stalePolicyName(config_.pose.on_stale) << ", max_pose_age "
                          << config_.pose.max_pose_age_s << " s");
    }
    if (pipeline_->ceilingOverridden()) {
      NODELET_WARN_STREAM("ceiling_height " << pipeline_->ceiling() << " m overrides the model's contract ("
                          << c.ceiling_m << " m); the model was trained with the contract's value");
    }
    if (pipeline_->needsTf()) {
      tf_buffer_.reset(new tf2_ros::Buffer());
      tf_listener_.reset(new tf2_ros::TransformListener(*tf_buffer_, nh));
      tf_lookup_.reset(new RosBufferLookup(*tf_buffer_));
    }
  } else {
    NODELET_ERROR_STREAM(init_error_ << " -- the nodelet stays loaded but publishes no depth");
  }

  updater_.reset(new diagnostic_updater::Updater(nh, pnh, getName()));
  updater_->setHardwareID("none");
  updater_->add("pose_aware_depth", this, &DepthNodelet::diagnose);
  double period = 1.0;
  pnh.param("diagnostic_period", period, 1.0);
  if (!(period > 0.0)) period = 1.0;
  rate_time_ = ros::WallTime::now();
  diag_timer_ = nh.createWallTimer(ros::WallDuration(period), &DepthNodelet::diagnosticsTimerCb, this);

  it_.reset(new image_transport::ImageTransport(nh));
  image_transport::SubscriberStatusCallback it_cb = boost::bind(&DepthNodelet::connectCb, this);
  ros::SubscriberStatusCallback ros_cb = boost::bind(&DepthNodelet::connectCb, this);
  {
    // Under the connect mutex so a connectCb cannot see half-advertised publishers.
    std::lock_guard<std::mutex> lock(connect_mutex_);
    pub_depth_ = it_->advertiseCamera("depth/image", 1, it_cb, it_cb, ros_cb, ros_cb);
    pub_prior_ = nh.advertise<PosePrior>("pose_prior", 5, ros_cb, ros_cb);
    // A monitor, latched: it never makes the node subscribe its inputs by itself.
    pub_pose_check_ = pnh.advertise<PoseCheck>("pose_check", 1, true);
    if (publish_cpp_map_) pub_cpp_ = it_->advertise("cpp_map", 1, it_cb, it_cb);
    pub_confidence_ = it_->advertise("depth/confidence", 1, it_cb, it_cb);
    if (pipeline_) outputs_.advertise(nh, *it_, it_cb, ros_cb);
  }
  if (pipeline_) {
    // Compressed input: the two subscribers stay unsubscribed until an output is (connectCb).
    compressed_sync_.reset(new message_filters::TimeSynchronizer<sensor_msgs::CompressedImage, sensor_msgs::CameraInfo>(
        sub_compressed_, sub_compressed_info_, static_cast<uint32_t>(queue_size_)));
    compressed_sync_->registerCallback(boost::bind(&DepthNodelet::compressedCb, this, boost::placeholders::_1,
                                                   boost::placeholders::_2));
    // Starts from the parameters readParameters() read (the server takes them from the parameter
    // server) and calls reconfigureCb once with them.
    reconfigure_.reset(new dynamic_reconfigure::Server<DepthNodeletConfig>(reconfigure_mutex_, pnh));
    reconfigure_->setCallback(boost::bind(&DepthNodelet::reconfigureCb, this, boost::placeholders::_1,
                                          boost::placeholders::_2));
    worker_ = std::thread(&DepthNodelet::workerLoop, this);
  }
}

void DepthNodelet::reconfigureCb(DepthNodeletConfig& c, uint32_t /*level*/) {
  const PoseTunables now = pipeline_->poseTunables();
  PoseTunables t = now;
  t.fixed.pitch = c.fixed_pitch_deg * kDeg;
  t.fixed.roll = c.fixed_roll_deg * kDeg;
  t.fixed.height = c.fixed_height_m;
  t.max_pose_age_s = c.max_pose_age;
  bool ok = true;
  try {
    t.on_stale = parseStalePolicy(c.on_stale_pose);
    pipeline_->setPoseTunables(t);
  } catch (const InputError& e) {
    ok = false;
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; the pose parameters keep their values");
  }
  if (!ok) {
    c.fixed_pitch_deg = now.fixed.pitch / kDeg;
    c.fixed_roll_deg = now.fixed.roll / kDeg;
    c.fixed_height_m = now.fixed.height;
    c.on_stale_pose = stalePolicyName(now.on_stale);
    c.max_pose_age = now.max_pose_age_s;
  }
  try {
    pipeline_->setAlign(c.align);
  } catch (const InputError& e) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; align stays " << pipeline_->align());
    c.align = pipeline_->align();
  }
  try {
    pipeline_->setAlignSmoothing(c.align_smoothing_s);
  } catch (const InputError& e) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; align_smoothing_s keeps its value");
    c.align_smoothing_s = pipeline_->alignSmoothing();
  }
  try {
    pipeline_->setMinConfidence(c.min_confidence);
  } catch (const InputError& e) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; min_confidence keeps its value");
    c.min_confidence = pipeline_->minConfidence();
  }
  if (std::isfinite(c.max_output_rate) && c.max_output_rate >= 0.0) {
    max_output_rate_ = c.max_output_rate;
  } else {
    c.max_output_rate = max_output_rate_;
  }
  const std::string view_problem = outputs_.setTunables(c.colorized_min_m, c.colorized_max_m,
                                                       c.obstacle_min_height_m, c.obstacle_max_height_m);
  if (!view_problem.empty()) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << view_problem << "; the colour range and obstacle band keep their values");
    const DepthOutputsConfig v = outputs_.config();
    c.colorized_min_m = v.colorized_min_m;
    c.colorized_max_m = v.colorized_max_m;
    c.obstacle_min_height_m = v.band.min_height_m;
    c.obstacle_max_height_m = v.band.max_height_m;
  }
  NODELET_INFO_STREAM("parameters: fixed pose " << c.fixed_pitch_deg << " deg, " << c.fixed_roll_deg << " deg, "
                      << c.fixed_height_m << " m; on_stale_pose " << c.on_stale_pose << ", max_pose_age "
                      << c.max_pose_age << " s; max_output_rate " << c.max_output_rate << " Hz"
                      << (c.max_output_rate > 0.0 ? "" : " (unlimited)") << "; align " << c.align
                      << ", align_smoothing_s " << c.align_smoothing_s << " s, min_confidence " << c.min_confidence);
}

bool DepthNodelet::anyOutputSubscribed() const {
  return pub_depth_.getNumSubscribers() > 0 || pub_prior_.getNumSubscribers() > 0 ||
         pub_confidence_.getNumSubscribers() > 0 ||
         (pub_cpp_ && pub_cpp_.getNumSubscribers() > 0) || outputs_.anySubscribed();
}

void DepthNodelet::connectCb() {
  std::lock_guard<std::mutex> lock(connect_mutex_);
  if (!pipeline_) return;  // nothing to compute: never subscribe the inputs
  if (!anyOutputSubscribed()) {
    if (subscribed_) {
      sub_camera_.shutdown();
      sub_compressed_.unsubscribe();
      sub_compressed_info_.unsubscribe();
      sub_imu_.shutdown();
      slot_.clear();
      subscribed_ = false;
      NODELET_DEBUG("no output subscribers: unsubscribed the inputs");
    }
    return;
  }
  if (subscribed_ || !subscribe_error_.empty()) return;
  ros::NodeHandle& nh = getNodeHandle();
  image_transport::TransportHints hints("raw", ros::TransportHints(), getPrivateNodeHandle(), "image_transport");
  try {
    if (compressed_input_) {
      const uint32_t q = static_cast<uint32_t>(queue_size_);
      sub_compressed_.subscribe(nh, compressed_topic_, q);
      sub_compressed_info_.subscribe(nh, info_topic_, q);
    } else {
      sub_camera_ = it_->subscribeCamera("image", static_cast<uint32_t>(queue_size_), &DepthNodelet::cameraCb, this, hints);
    }
  } catch (const std::exception& e) {
    // An unknown transport (plugin not installed) must not escape into the manager's threads.
    subscribe_error_ = "cannot subscribe " + image_topic_ + " with image_transport '" + hints.getTransport() +
                       "': " + e.what();
    NODELET_ERROR_STREAM(subscribe_error_ << ". Fix: set the image_transport parameter to an installed "
                                             "transport (raw always is; `rosrun image_transport list_transports`)");
    return;
  }
  if (pipeline_->needsImu()) {
    sub_imu_ = nh.subscribe("imu", static_cast<uint32_t>(imu_queue_size_), &DepthNodelet::imuCb, this,
                            ros::TransportHints().tcpNoDelay());
  }
  subscribed_ = true;
  NODELET_DEBUG_STREAM("output subscribed: subscribing " << image_topic_ << " (" << hints.getTransport() << ")");
}

void DepthNodelet::cameraCb(const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.received;
  }
  slot_.put(Frame{image, nullptr, info, ros::WallTime::now()});  // replaces (and counts) an unprocessed frame
}

void DepthNodelet::compressedCb(const sensor_msgs::CompressedImageConstPtr& image,
                                const sensor_msgs::CameraInfoConstPtr& info) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.received;
  }
  slot_.put(Frame{nullptr, image, info, ros::WallTime::now()});
}

void DepthNodelet::imuCb(const sensor_msgs::ImuConstPtr& msg) {
  const ImuAddResult r = pipeline_->addImu(ros_conv::imuFromMsg(*msg), msg->header.frame_id);
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.imu_received;
  }
  switch (r) {
    case ImuAddResult::kRejectedNonFinite:
    case ImuAddResult::kRejectedImplausible: {
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.imu_rejected;
      }
      std::ostringstream s;
      s << "IMU sample " << describe(r) << " (angular_velocity " << msg->angular_velocity.x << " "
        << msg->angular_velocity.y << " " << msg->angular_velocity.z << " rad/s, linear_acceleration "
        << msg->linear_acceleration.x << " " << msg->linear_acceleration.y << " " << msg->linear_acceleration.z
        << " m/s^2)";
      warnInput(r == ImuAddResult::kRejectedNonFinite ? "imu_non_finite" : "imu_implausible", imu_topic_, s.str(),
                "publish finite angular velocity (rad/s) and specific force (m/s^2, REP 145: +9.81 up at rest); "
                "check the driver's units");
      break;
    }
    case ImuAddResult::kRejectedOutOfOrder: {
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.imu_rejected;
      }
      const ImuGravityStatus st = pipeline_->imuStatus();
      if (st.consecutive_out_of_order > 50) {
        // A clock that jumped backwards (a bag restarted): start over rather than reject forever.
        pipeline_->resetImu();
        warnInput("imu_clock_jump", imu_topic_, "IMU stamps jumped backwards; the gravity estimate was reset",
                  "nothing to do if a bag was restarted; otherwise check the IMU driver's clock");
      } else {
        warnInput("imu_out_of_order", imu_topic_,
                  "IMU sample stamp " + fixed3(msg->header.stamp.toSec()) + " is not after the previous one",
                  "publish IMU samples in stamp order with distinct stamps");
      }
      break;
    }
    default:
      break;
  }
}

void DepthNodelet::warnInput(const std::string& kind, const std::string& topic, const std::string& what,
                             const std::string& fix) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.input_problems[kind];
  }
  const ros::WallTime now = ros::WallTime::now();
  std::lock_guard<std::mutex> lock(warn_mutex_);
  auto it = last_warn_.find(kind);
  if (it != last_warn_.end() && (now - it->second).toSec() < warn_period_s_) return;
  last_warn_[kind] = now;
  // tf2's reasons end in ". " already: one full stop before the fix.
  std::string w = what;
  while (!w.empty() && (w.back() == ' ' || w.back() == '.')) w.pop_back();
  NODELET_WARN_STREAM(topic << ": " << w << ". Fix: " << fix);
}

void DepthNodelet::workerLoop() {
  // LibTorch applies the thread count per calling thread on first use: set it here as well.
  setTorchThreads(num_threads_);
  bool started_one = false;
  SteadyClock::time_point last_start;
  while (!stop_) {
    // Rate limit: wait until 1 / max_output_rate after the previous frame's start, then take the
    // newest frame (the slot replaces older ones meanwhile). Short sleeps keep stop_ and a changed
    // rate noticed.
    const double rate = max_output_rate_;
    if (rate > 0.0 && started_one) {
      const auto next = last_start + std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(1.0 / rate));
      const auto wait = next - SteadyClock::now();
      if (wait > SteadyClock::duration::zero()) {
        std::this_thread::sleep_for(std::min<SteadyClock::duration>(wait, std::chrono::milliseconds(100)));
        continue;
      }
    }
    Frame f;
    if (!slot_.take(&f, std::chrono::milliseconds(100))) continue;
    started_one = true;
    last_start = SteadyClock::now();
    try {
      processFrame(f);
    } catch (const std::exception& e) {
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.errors;
      }
      warnInput("processing_error", image_topic_, std::string("frame not processed: ") + e.what(),
                "check the input (see the message)");
    }
  }
}

void DepthNodelet::processFrame(const Frame& f) {
  const auto t0 = SteadyClock::now();
  const std_msgs::Header& header = f.compressed ? f.compressed->header : f.image->header;
  FrameInput in;
  if (f.compressed) {
    const ros_conv::InputProblem dec = ros_conv::rgbFromCompressed(*f.compressed, &in.rgb);
    if (!dec.ok()) {
      warnInput("bad_compressed_image", compressed_topic_, dec.what, dec.fix);
      return;
    }
  } else {
    const ros_conv::InputProblem enc = ros_conv::rgbFromImage(f.image, &in.rgb);
    if (!enc.ok()) {
      warnInput("bad_image", image_topic_, enc.what, enc.fix);
      return;
    }
  }
  const int width = f.compressed ? in.rgb.cols : static_cast<int>(f.image->width);
  const int height = f.compressed ? in.rgb.rows : static_cast<int>(f.image->height);
  const ros_conv::CameraInfoResult ci = ros_conv::intrinsicsFromCameraInfo(*f.info, width, height);
  if (!ci.problem.ok()) {
    const bool size = ci.problem.what.find("size") != std::string::npos;
    warnInput(size ? "camera_info_size" : "bad_camera_info", info_topic_, ci.problem.what, ci.problem.fix);
    return;
  }
  if (ci.distortion_nonzero) {
    warnInput("distortion", info_topic_,
              "camera_info has non-zero distortion D: this node needs rectified images and uses the " +
                  std::string(ci.used_projection ? "P" : "K") + " intrinsics",
              "feed image_proc's rectified image (image_rect_color) with its camera_info; if the image is "
              "already rectified, this warning can be ignored");
  }
  in.intrinsics = ci.intrinsics;
  in.stamp = header.stamp;
  in.frame_id = ros_conv::tfFrameId(header.frame_id);
  if (in.frame_id.empty() && pipeline_->needsTf()) {
    warnInput("empty_frame_id", image_topic_, "image header has an empty frame_id, so tf cannot place the camera",
              "set the camera driver's frame_id to its optical frame (REP 103, e.g. camera_color_optical_frame)");
    return;
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (stats_.last_width != 0 && (stats_.last_width != in.intrinsics.width || stats_.last_height != in.intrinsics.height)) {
      ++stats_.size_changes;
      NODELET_INFO_STREAM(image_topic_ << ": image size changed from " << stats_.last_width << "x" << stats_.last_height
                          << " to " << in.intrinsics.width << "x" << in.intrinsics.height << "; caches rebuilt");
    }
    stats_.last_width = in.intrinsics.width;
    stats_.last_height = in.intrinsics.height;
  }

  const bool want_cpp = pub_cpp_ && pub_cpp_.getNumSubscribers() > 0;
  const bool want_confidence = pub_confidence_.getNumSubscribers() > 0;
  const FrameResult r = pipeline_->process(in, tf_lookup_.get(), want_cpp, want_confidence);
  if (!r.issue.empty()) {
    const bool imu = r.issue.kind.compare(0, 4, "imu_") == 0;
    warnInput(r.issue.kind, imu ? imu_topic_ : std::string("/tf"), r.issue.what, r.issue.fix);
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.processed;
    stats_.pose_status = r.pose_status;
    stats_.pose_age_s = r.prior.age_s;
    stats_.waiting_for_pose = r.outcome == FrameOutcome::kWaitingForPose;
    if (r.outcome == FrameOutcome::kWaitingForPose) ++stats_.frames_waiting;
    if (r.outcome == FrameOutcome::kSkippedStale) ++stats_.skipped_stale;
    if (r.outcome == FrameOutcome::kDepth && r.prior.stale) ++stats_.stale_used;
    if (r.align.active) {
      stats_.align = r.align;
      if (!r.align.fitted) ++stats_.align_refused;
      if (r.align.held) ++stats_.align_held;
    }
    if (r.pose_check_active) {
      stats_.pose_check_active = true;
      stats_.pose_check = r.pose_check;
      if (r.pose_check.ready && !r.pose_check.ok) ++stats_.pose_check_warn_frames;
    }
    if (!r.confidence.empty()) {
      if (want_confidence) ++stats_.confidence_published;
      stats_.confidence_blanked_px += static_cast<std::uint64_t>(r.confidence_blanked);
      stats_.confidence_ms_last = r.confidence_ms;
    }
  }
  if (r.align.active && !r.align.fitted) {
    warnInput("align_refused", image_topic_,
              "floor alignment refused" + std::string(r.align.held ? " (recent alignment reused)" : " (depth published as NaN)") +
                  ": " + r.align.reason,
              "point the camera so that it sees some floor, and check the pose prior (pitch, roll, height)");
  }
  if (r.outcome != FrameOutcome::kDepth) return;

  pub_depth_.publish(ros_conv::depthToMsg(r.depth, header), ros_conv::cameraInfoFor(r.intrinsics, header));
  if (pub_prior_.getNumSubscribers() > 0) {
    pub_prior_.publish(ros_conv::posePriorToMsg(r.prior, header));
  }
  if (want_cpp && !r.cpp_map.empty()) pub_cpp_.publish(ros_conv::depthToMsg(r.cpp_map, header));
  if (want_confidence && !r.confidence.empty()) pub_confidence_.publish(ros_conv::depthToMsg(r.confidence, header));
  if (r.pose_check_active) {
    const PoseCheckReport& pc = r.pose_check;
    PoseCheck m;
    m.header = header;
    m.ready = pc.ready;
    m.ok = pc.ok;
    m.height_checked = pc.height_checked;
    m.prior_height = pc.prior_height_m;
    m.image_height = pc.image_height_m;
    m.pitch_offset_deg = pc.pitch_offset_deg;
    m.roll_offset_deg = pc.roll_offset_deg;
    m.support = pc.support;
    m.window_frames = pc.frames;
    m.observed_frames = pc.frames_observed;
    m.text = pc.text;
    pub_pose_check_.publish(m);
  }
  outputs_.publish(f.image, in, r, header);

  const double total_ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.published;
  ++stats_.timed;
  stats_.predict_ms_sum += r.predict_ms;
  stats_.last_predict_ms = r.predict_ms;
  stats_.overhead_ms_sum += total_ms - r.predict_ms - r.pose_ms;
  stats_.latency_ms_sum += (ros::WallTime::now() - f.received).toSec() * 1e3;
}

void DepthNodelet::diagnosticsTimerCb(const ros::WallTimerEvent&) { updater_->force_update(); }

void DepthNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  using diagnostic_msgs::DiagnosticStatus;
  Stats s;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    s = stats_;
  }
  const LatestSlot<Frame>::Counters slot = slot_.counters();
  std::string subscribe_error;
  {
    std::lock_guard<std::mutex> lock(connect_mutex_);
    subscribe_error = subscribe_error_;
  }
  const ros::WallTime now = ros::WallTime::now();
  const double dt = std::max(1e-6, (now - rate_time_).toSec());
  const double in_rate = (s.received - rate_received_) / dt;
  const double out_rate = (s.published - rate_published_) / dt;
  const std::uint64_t timed = s.timed - rate_timed_;
  const double predict_ms = timed ? (s.predict_ms_sum - rate_predict_sum_) / timed : 0.0;
  const double overhead_ms = timed ? (s.overhead_ms_sum - rate_overhead_sum_) / timed : 0.0;
  const double latency_ms = timed ? (s.latency_ms_sum - rate_latency_sum_) / timed : 0.0;
  rate_time_ = now;
  rate_received_ = s.received;
  rate_published_ = s.published;
  rate_timed_ = s.timed;
  rate_predict_sum_ = s.predict_ms_sum;
  rate_overhead_sum_ = s.overhead_ms_sum;
  rate_latency_sum_ = s.latency_ms_sum;

  if (!pipeline_) {
    stat.summary(DiagnosticStatus::ERROR, "model not loaded: " + init_error_);
  } else if (!subscribe_error.empty()) {
    stat.summary(DiagnosticStatus::ERROR, subscribe_error);
  } else if (!subscribed_) {
    stat.summary(DiagnosticStatus::OK, "idle: no output subscribers, inputs not subscribed");
  } else if (s.received == 0) {
    stat.summary(DiagnosticStatus::WARN, "no frames received on " + (compressed_input_ ? compressed_topic_ : image_topic_) +
                                             " + " + info_topic_);
  } else if (s.waiting_for_pose) {
    stat.summary(DiagnosticStatus::WARN, "waiting for pose: " + s.pose_status);
  } else if (s.published == 0 || out_rate == 0.0) {
    stat.summary(DiagnosticStatus::WARN, "no depth published recently: " + s.pose_status);
  } else if (s.pose_check_active && s.pose_check.ready && !s.pose_check.ok) {
    stat.summary(DiagnosticStatus::WARN, "pose prior disagrees with the image: " + s.pose_check.text);
  } else {
    stat.summary(DiagnosticStatus::OK, "publishing depth");
  }
  stat.add("model_path", config_.model_path);
  stat.add("model_loaded", pipeline_ ? "true" : "false");
  if (!pipeline_) stat.add("model_error", init_error_);
  if (pipeline_) {
    const ModelContract& c = pipeline_->predictor().contract();
    stat.add("model_encoding", poseEncodingName(c.pose_encoding));
    stat.addf("model_input", "%dx%d", c.input_width, c.input_height);
    stat.add("ceiling_m", pipeline_->ceiling());
  }
  stat.add("pose_source", pipeline_ && !pipeline_->needsPrior() ? "none (RGB-only model)"
                                                                : poseSourceName(config_.pose.source));
  if (pipeline_ && pipeline_->aligning()) {
    stat.add("align", pipeline_->align());
    stat.add("align_smoothing_s", pipeline_->alignSmoothing());
    stat.add("align_scale", s.align.scale);
    stat.add("align_shift", s.align.shift);
    stat.add("align_frame_scale", s.align.frame_scale);
    stat.add("align_support_px", s.align.support);
    stat.add("align_residual_m", s.align.residual_m);
    stat.add("align_frames_refused", s.align_refused);
    stat.add("align_frames_held", s.align_held);
    if (!s.align.fitted && !s.align.reason.empty()) stat.add("align_last_refusal", s.align.reason);
  }
  if (pipeline_) {
    stat.add("min_confidence", pipeline_->minConfidence());
    stat.add("confidence_flip", config_.confidence_flip ? "true (second forward per frame)" : "false");
    stat.add("confidence_front_scale", config_.confidence.front_scale);
    stat.add("confidence_edge_scale", config_.confidence.edge_scale);
    stat.add("confidence_published", s.confidence_published);
    stat.add("confidence_blanked_px", s.confidence_blanked_px);
    stat.add("confidence_ms", s.confidence_ms_last);
  }
  if (s.pose_check_active) {
    const PoseCheckReport& pc = s.pose_check;
    stat.add("pose_check", !pc.ready ? "collecting" : (pc.ok ? "ok" : "WARN"));
    stat.add("pose_check_text", pc.text);
    stat.add("pose_check_pitch_offset_deg", pc.pitch_offset_deg);
    stat.add("pose_check_roll_offset_deg", pc.roll_offset_deg);
    stat.add("pose_check_prior_height_m", pc.prior_height_m);
    stat.add("pose_check_image_height_m", pc.image_height_m);
    stat.add("pose_check_support_px", pc.support);
    stat.add("pose_check_window_frames", pc.frames);
    stat.add("pose_check_warn_frames", s.pose_check_warn_frames);
  }
  stat.add("height_source", heightSourceName(config_.pose.height_source));
  stat.add("pose_status", s.pose_status);
  stat.add("pose_age_s", s.pose_age_s);
  stat.add("inputs_subscribed", subscribed_ ? "true" : "false");
  stat.add("input_transport", compressed_input_ ? "compressed (decoded by this node)" : "image_transport");
  stat.add("max_output_rate_hz", max_output_rate_.load());
  stat.add("input_rate_hz", in_rate);
  stat.add("output_rate_hz", out_rate);
  stat.add("inference_latency_ms", predict_ms);
  stat.add("overhead_ms", overhead_ms);
  stat.add("callback_to_publish_ms", latency_ms);
  stat.add("frames_received", s.received);
  stat.add("frames_processed", s.processed);
  stat.add("frames_published", s.published);
  stat.add("frames_dropped", slot.dropped);
  stat.add("frames_waiting_for_pose", s.frames_waiting);
  stat.add("frames_skipped_stale", s.skipped_stale);
  stat.add("frames_with_stale_pose", s.stale_used);
  stat.add("processing_errors", s.errors);
  stat.add("slot_max_held", slot.max_held);
  stat.add("size_changes", s.size_changes);
  stat.add("imu_received", s.imu_received);
  stat.add("imu_rejected", s.imu_rejected);
  std::uint64_t problems = 0;
  for (const auto& kv : s.input_problems) {
    stat.add("input_problem." + kv.first, kv.second);
    problems += kv.second;
  }
  stat.add("input_problems", problems);
  outputs_.diagnose(stat, pipeline_ && pipeline_->usesPose());
}

}  // namespace pose_aware_depth

PLUGINLIB_EXPORT_CLASS(pose_aware_depth::DepthNodelet, nodelet::Nodelet)
