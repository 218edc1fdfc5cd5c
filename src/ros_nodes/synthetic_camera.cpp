// synthetic_camera: a live camera + IMU + tf from the generator, for trying the DepthNodelet without a
// robot and for long runs (the resident-memory soak) that a bag cannot hold: a 10-minute 640x480 bag
// with ground truth would be ~38 GB. Publishes exactly what `padepth synth-bag` writes (sensor_sequence.h;
// the topic names are the bag's, relative to this node's namespace), in real time: frame k carries the
// stamp start + k / rate and is published once rendered (a camera's latency); IMU and tf follow the
// wall clock. When rendering falls behind the rate, late frames are skipped and counted.
//
// Private parameters (type, default, unit):
//   preset (string, interiornet)   trajectory preset: interiornet | scannet | robot
//   mount_height_m (double, 0.45, m), mount_pitch_deg (double, 90, deg), mount_roll_deg (double, 0,
//                                  deg)   robot: the camera's rigid mount (sequence_bag.h)
//   seconds (double, 600, s)       sequence length; the node exits after it
//   rate (double, 30, Hz)          colour frame rate
//   width, height (int, 640, 480)  image size, pixels; fx (double, 0 = 300 * width / 320, pixels)
//   seed, scene (int, 0, 0)        room and trajectory
//   imu_rate (double, 200, Hz), tf_rate (double, 30, Hz)
//   image_noise (double, 1.5, 8-bit levels)
//   render_threads (int, 1)        renderer threads (0 = all cores; the nodelet needs the rest)
//   publish_depth_gt (bool, false) also publish camera/depth_gt/image (ground truth)
//   scenes (string, procedural)    the room: procedural | furniture (catalogue models, docs/FURNISHED_ROOMS.md)
//   furniture_dir (string, "")     with furniture: the .sh3f folder ("" = $PADEPTH_FURNITURE_DIR or the Debian one)
//   furniture_density (double, 1)  with furniture: optional pieces per room, 0..3
//   furniture_people (double, 0.35) with furniture: chance of standing people in the room
// Simulated time (/use_sim_time) is not supported: the node stamps with the wall clock.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <limits>
#include <string>
#include <thread>

#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/sensor_sequence.h"

namespace sb = pose_aware_depth::sequence_bag;

namespace {

// Bag topic "/camera/color/image_raw" -> "camera/color/image_raw", resolved in the node's namespace.
std::string relative(const char* topic) { return std::string(topic).substr(topic[0] == '/' ? 1 : 0); }

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "synthetic_camera");
  ros::NodeHandle nh, pnh("~");
  if (ros::Time::isSimTime()) {
    ROS_ERROR("synthetic_camera: /use_sim_time is true, but this node stamps with the wall clock; "
              "set use_sim_time false (or replay a `padepth synth-bag` bag instead)");
    return 1;
  }
  pose_aware_depth::SequenceBagParams p;
  int seed = 0;
  bool publish_gt = false;
  pnh.param<std::string>("preset", p.preset, "interiornet");
  pnh.param("seconds", p.seconds, 600.0);
  pnh.param("rate", p.rate_hz, 30.0);
  pnh.param("width", p.width, 640);
  pnh.param("height", p.height, 480);
  pnh.param("fx", p.fx, 0.0);
  pnh.param("seed", seed, 0);
  pnh.param("scene", p.scene_id, 0);
  pnh.param("imu_rate", p.imu_rate_hz, 200.0);
  pnh.param("tf_rate", p.tf_rate_hz, 30.0);
  pnh.param("image_noise", p.image_noise_sigma, 1.5);
  pnh.param("render_threads", p.threads, 1);
  pnh.param("publish_depth_gt", publish_gt, false);
  pnh.param("mount_height_m", p.mount_height_m, 0.45);
  pnh.param("mount_pitch_deg", p.mount_pitch_deg, 90.0);
  pnh.param("mount_roll_deg", p.mount_roll_deg, 0.0);
  pnh.param<std::string>("scenes", p.scenes, "procedural");
  pnh.param<std::string>("furniture_dir", p.furniture_dir, "");
  pnh.param("furniture_density", p.furniture_density, 1.0);
  pnh.param("furniture_people", p.furniture_people, 0.35);
  p.seed = static_cast<std::uint64_t>(std::max(seed, 0));
  const ros::WallTime built_from = ros::WallTime::now();
  std::unique_ptr<pose_aware_depth::SensorSequence> seq;
  try {
    seq.reset(new pose_aware_depth::SensorSequence(p));
    // Stamps start a moment from now, once the room, trajectory and IMU exist.
    seq->setStartStamp(ros::Time::now().toSec() + 0.5);
  } catch (const pose_aware_depth::InputError& e) {
    ROS_ERROR_STREAM("synthetic_camera: bad parameter: " << e.what()
                                                         << " (the private parameters are named like the flags)");
    return 1;
  }
  ROS_INFO_STREAM("synthetic_camera: " << p.preset << " sequence in " << p.scenes << " rooms, " << p.seconds << " s at " << p.rate_hz << " Hz, "
                                       << p.width << "x" << p.height << ", IMU " << p.imu_rate_hz << " Hz (built in "
                                       << (ros::WallTime::now() - built_from).toSec() << " s)");
  const std::string floor_warning = seq->floorWarning();
  if (!floor_warning.empty()) ROS_WARN_STREAM("synthetic_camera: " << floor_warning);

  image_transport::ImageTransport it(nh);
  image_transport::CameraPublisher pub_cam = it.advertiseCamera(relative(sb::kImageTopic), 2);
  image_transport::Publisher pub_gt;
  if (publish_gt) pub_gt = it.advertise(relative(sb::kDepthGtTopic), 2);
  ros::Publisher pub_imu = nh.advertise<sensor_msgs::Imu>(relative(sb::kImuTopic), 400);
  tf2_ros::TransformBroadcaster tf;
  tf2_ros::StaticTransformBroadcaster tf_static;
  tf_static.sendTransform(seq->staticTransforms().transforms);

  pose_aware_depth::SensorSequence::StreamSinks sinks;
  sinks.imu = [&](const sensor_msgs::Imu& m) { pub_imu.publish(m); };
  sinks.tf = [&](const tf2_msgs::TFMessage& m) { tf.sendTransform(m.transforms); };

  std::size_t k = 0, published = 0, skipped = 0;
  const double period = 1.0 / p.rate_hz;
  while (ros::ok() && k < seq->frameCount()) {
    const std::int64_t now = static_cast<std::int64_t>(ros::Time::now().toNSec());
    seq->emitUpTo(now, sinks);
    if (seq->frameNs(k) <= now) {
      // Behind by more than a frame: skip to the newest due frame, as a camera driver drops frames.
      std::size_t newest = k;
      while (newest + 1 < seq->frameCount() && seq->frameNs(newest + 1) <= now) ++newest;
      if (newest > k) {
        skipped += newest - k;
        ROS_WARN_THROTTLE(10.0, "synthetic_camera: rendering is slower than rate %.1f Hz; %zu frames skipped so far "
                                "(lower ~rate or ~width/~height, or raise ~render_threads)",
                          p.rate_hz, skipped);
        k = newest;
      }
      const pose_aware_depth::SensorSequence::Frame f = seq->frame(k);
      pub_cam.publish(f.image, f.info);
      if (publish_gt) pub_gt.publish(f.depth_gt);
      ++published;
      ++k;
      continue;
    }
    const std::int64_t next = std::min(seq->frameNs(k), seq->nextStreamNs());
    const std::int64_t wait_ns = std::min<std::int64_t>(next - now, static_cast<std::int64_t>(period * 1e9));
    if (wait_ns > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait_ns));
  }
  ROS_INFO("synthetic_camera: sequence over: %zu frames published, %zu skipped", published, skipped);
  return 0;
}
