#pragma once
// The DepthNodelet's outputs for people and for obstacle avoidance, beside depth/image (same node
// handle, so in the camera namespace): depth/colorized, depth/rgb, depth/obstacles, scan, and the level
// frame on tf. A thin ROS shell: the colour map is the core's colorizeDepth, the band and the scan the
// core's ObstacleBand (obstacle_band.h, where the level frame is defined).
//
// Each output is computed only while it has a subscriber. The level frame transform
// (<optical frame> -> <level_frame>, rotation only) is broadcast for every frame that had a pose, since
// it comes from the pose prior itself and needs no other tf (pose_source fixed works without any).
// Without a pose (RGB-only model) there are no heights above the floor: obstacles, scan and the level
// frame are not published, and the diagnostics say so.
//
// Threads: readParameters and advertise at init; publish() from the nodelet's worker thread only;
// anySubscribed() and diagnose() from any thread.
#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>

#include "pose_aware_depth/core/outputs/obstacle_band.h"
#include "pose_aware_depth/ros/frame_pipeline.h"

namespace tf2_ros {
class TransformBroadcaster;
}

namespace pose_aware_depth {

struct DepthOutputsConfig {
  double colorized_min_m = 1.0;   ///< m, turbo's blue end
  double colorized_max_m = 6.0;   ///< m, turbo's red end (indoor rooms)
  ObstacleBandParams band;        ///< obstacle_min_height_m, obstacle_max_height_m, scan_range_max_m
  std::string level_frame;        ///< empty: "<image frame_id>_level"
};

class DepthOutputs {
 public:
  DepthOutputs();
  ~DepthOutputs();

  /// Reads the private parameters; returns an empty string, or the parameter error (the nodelet makes
  /// it its init error).
  std::string readParameters(ros::NodeHandle& pnh);
  /// Advertises the outputs on nh (call under the nodelet's connect lock, as its other publishers).
  void advertise(ros::NodeHandle& nh, image_transport::ImageTransport& it,
                 const image_transport::SubscriberStatusCallback& it_cb, const ros::SubscriberStatusCallback& ros_cb);
  bool anySubscribed() const;

  /// Publishes what is subscribed for one depth frame. image: the input colour message (republished
  /// as depth/rgb when it already has the depth's size and an rgb8 / bgr8 encoding); in: the frame as
  /// the pipeline got it; r: its result (kDepth); header: depth/image's header.
  void publish(const sensor_msgs::ImageConstPtr& image, const FrameInput& in, const FrameResult& r,
               const std_msgs::Header& header);

  /// Adds the outputs' values to the nodelet's diagnostics. uses_pose: false for RGB-only models.
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat, bool uses_pose) const;

  /// Changes the colour range and the obstacle band while running (dynamic_reconfigure). Returns an
  /// empty string when applied, else the problem (nothing changes then). Any thread; the next frame
  /// uses the new values whole.
  std::string setTunables(double colorized_min_m, double colorized_max_m, double obstacle_min_height_m,
                          double obstacle_max_height_m);
  DepthOutputsConfig config() const;

  /// The level frame's name for an optical frame.
  std::string levelFrameFor(const std::string& optical_frame) const;

 private:
  DepthOutputsConfig config_;
  std::shared_ptr<ObstacleBand> band_;  // used by the worker only; replaced whole by setTunables (under mutex_)
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  image_transport::Publisher pub_colorized_, pub_rgb_;
  ros::Publisher pub_obstacles_, pub_scan_;
  bool advertised_ = false;

  mutable std::mutex mutex_;  // guards config_'s tunables, band_ and the counters
  std::uint64_t colorized_published_ = 0, rgb_published_ = 0, obstacles_published_ = 0, scans_published_ = 0;
  std::uint64_t obstacle_points_last_ = 0;
  double band_ms_last_ = 0.0;
  std::string level_frame_last_;
};

}  // namespace pose_aware_depth
