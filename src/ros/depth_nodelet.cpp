// DepthNodelet: its destruction and onInit (model, publishers, diagnostics timer, the worker thread)
// and the plugin export. The class's other members live beside it by concern, as image_pipeline
// keeps one nodelet per file: depth_nodelet_parameters.cpp (parameters, dynamic_reconfigure),
// depth_nodelet_subscriptions.cpp (connect callback, input callbacks), depth_nodelet_worker.cpp
// (the worker's hand-off and the frame), depth_nodelet_diagnostics.cpp (the diagnostics status).
#include "pose_aware_depth/ros/depth_nodelet.h"

#include <boost/bind/bind.hpp>
#include <dynamic_reconfigure/server.h>
#include <image_transport/camera_common.h>
#include <pluginlib/class_list_macros.hpp>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "pose_aware_depth/DepthNodeletConfig.h"
#include "pose_aware_depth/PoseCheck.h"
#include "pose_aware_depth/PosePrior.h"
#include "pose_aware_depth/inference/model_contract.h"

namespace pose_aware_depth {

DepthNodelet::~DepthNodelet() {
  reconfigure_.reset();  // no reconfigureCb from here on
  // Stop the worker first: its waits are all timed (slot take 0.1 s, tf / IMU waits of tf_timeout /
  // imu_wait), so the join ends after at most one forward.
  stop_ = true;
  slot_.close();
  if (worker_.joinable()) worker_.join();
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

}  // namespace pose_aware_depth

PLUGINLIB_EXPORT_CLASS(pose_aware_depth::DepthNodelet, nodelet::Nodelet)
