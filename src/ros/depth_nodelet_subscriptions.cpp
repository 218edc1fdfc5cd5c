// DepthNodelet's inputs: subscribing them only while an output is subscribed (connectCb), the
// camera, compressed and IMU callbacks that hand frames to the worker, and the rate-limited input
// warnings.
#include "pose_aware_depth/ros/depth_nodelet.h"

#include <iomanip>
#include <sstream>

#include <tf2_ros/buffer.h>

#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {

namespace {
std::string fixed3(double v) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << v;
  return s.str();
}
}  // namespace

bool DepthNodelet::anyOutputSubscribed() const {
  return pub_depth_.getNumSubscribers() > 0 || pub_prior_.getNumSubscribers() > 0 ||
         pub_confidence_.getNumSubscribers() > 0 ||
         (pub_cpp_ && pub_cpp_.getNumSubscribers() > 0) || outputs_.anySubscribed();
}

void DepthNodelet::connectCb() {
  std::lock_guard<std::mutex> lock(connect_mutex_);
  if (!pipeline_) {  // nothing to compute: never subscribe the inputs
    // The load-time message went out before anyone may have listened (rqt_console, a late
    // rosout subscriber); whoever subscribes an output and gets nothing is told why.
    const ros::WallTime now = ros::WallTime::now();
    if (anyOutputSubscribed() && (init_error_said_.isZero() || (now - init_error_said_).toSec() >= warn_period_s_)) {
      init_error_said_ = now;
      NODELET_ERROR_STREAM(init_error_ << " -- an output is subscribed, but the nodelet publishes no depth");
    }
    return;
  }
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

void DepthNodelet::noteStamp(const ros::Time& stamp, ros::Time* newest, const std::string& topic) {
  double back = 0.0;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (!newest->isZero() && stamp + ros::Duration(kTimeJumpS) < *newest) back = (*newest - stamp).toSec();
    *newest = back > 0.0 ? stamp : std::max(*newest, stamp);
    if (back > 0.0) last_image_stamp_ = last_imu_stamp_ = stamp;  // both streams start over
  }
  if (back <= 0.0) return;
  // Without this, tf2 rejects every transform of the new pass as too old (TF_OLD_DATA, once per
  // message) until its cache has aged past the jump; the IMU filter would refuse the samples too.
  if (tf_buffer_) tf_buffer_->clear();
  pipeline_->resetImu();
  warnInput("time_jump", topic, "stamps jumped back by " + fixed3(back) + " s (a looped bag or a restarted clock): "
            "the tf buffer and the IMU filter were cleared",
            "nothing to do when a bag loops; otherwise check the clock of the driver publishing " + topic);
}

void DepthNodelet::cameraCb(const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.received;
  }
  noteStamp(image->header.stamp, &last_image_stamp_, image_topic_);
  slot_.put(Frame{image, nullptr, info, ros::WallTime::now()});  // replaces (and counts) an unprocessed frame
}

void DepthNodelet::compressedCb(const sensor_msgs::CompressedImageConstPtr& image,
                                const sensor_msgs::CameraInfoConstPtr& info) {
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.received;
  }
  noteStamp(image->header.stamp, &last_image_stamp_, compressed_topic_);
  slot_.put(Frame{nullptr, image, info, ros::WallTime::now()});
}

void DepthNodelet::imuCb(const sensor_msgs::ImuConstPtr& msg) {
  noteStamp(msg->header.stamp, &last_imu_stamp_, imu_topic_);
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
    stats_.last_problem[kind] = what;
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

}  // namespace pose_aware_depth
