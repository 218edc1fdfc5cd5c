#pragma once
// Sequence bags from the generator (`padepth synth-bag`, issue 6): a camera trajectory through a
// generated room (trajectory.h), rendered (render.h), with a simulated IMU (imu_simulation.h) and the
// tf tree a mobile robot would publish, written with the rosbag C++ API (lz4 chunks).
//
// Topics (names as written in the bag; the frames are the defaults of the nodelet and bag-eval):
//   /camera/color/image_raw     sensor_msgs/Image rgb8, rectified (pinhole, no distortion)
//   /camera/color/camera_info   sensor_msgs/CameraInfo, same header as the image (D = 0, plumb_bob)
//   /camera/depth_gt/image      sensor_msgs/Image 32FC1, z-depth in metres, NaN invalid (REP 118),
//                               same header (stamp, camera_color_optical_frame) as the colour image
//   (compressed bags: /camera/color/image_raw/compressed and /camera/depth_gt/image/compressedDepth
//   instead of the colour and depth topics, see SequenceBagParams::compressed)
//   /imu/data_raw               sensor_msgs/Imu in imu_link: angular velocity (rad/s) and specific
//                               force (m/s^2, REP 145: +g up at rest) with white noise and constant
//                               biases; no orientation (orientation_covariance[0] = -1)
//   /tf                         odom -> base_footprint, base_footprint -> camera_link
//   /tf_static                  camera_link -> camera_color_optical_frame,
//                               camera_link -> imu_link (latched, one message at the start)
// Frames: odom is the generator's world (z up, floor at z = 0). base_footprint is level (z = 0 on
// the floor), directly under camera_link, its yaw the camera's heading yaw (trajectory.h). camera_link
// is a REP 103 body frame (x forward, y left, z up) rigidly attached to the optical frame: the optical
// frame's origin is the rendered camera centre, 1.5 cm left of camera_link (cameraLinkFromOptical).
// imu_link is rotated against camera_link by a non-trivial mounting rotation (roll 4 deg, pitch
// -7 deg, yaw 90 deg) and offset by a few cm (cameraLinkFromImu); the IMU simulation uses exactly this
// mounting (its R_cam_imu and lever arm are derived from these transforms), so tf and IMU agree.
//
// Robot preset (a wheeled base, trajectory.h WheeledBaseParams): the camera rides on a rigid mount
// (mount_height_m, mount_pitch_deg, mount_roll_deg) and the IMU sits on the base, level with it, with
// the same mounting rotation against the base's axes and 15 cm above the floor; camera_link -> imu_link
// (still static: the mount is rigid) then carries the mount's pitch and roll and the mast
// (cameraLinkFromImu(params)). The tf tree is the same as for the other presets.
//
// Stamps: start_stamp_s + k / rate (rounded to whole nanoseconds from integers, never accumulated);
// bag (receipt) time = header stamp for every message. tf is written at every image stamp plus at
// tf_rate_hz, so a tf lookup at an image stamp is exact (no interpolation).
#include <cstdint>
#include <functional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pose_aware_depth/core/synth/trajectory.h"

namespace pose_aware_depth {

namespace sequence_bag {
constexpr const char* kImageTopic = "/camera/color/image_raw";
constexpr const char* kInfoTopic = "/camera/color/camera_info";
constexpr const char* kDepthGtTopic = "/camera/depth_gt/image";
/// With SequenceBagParams::compressed, in image_transport's naming, instead of the two above.
constexpr const char* kCompressedImageTopic = "/camera/color/image_raw/compressed";
constexpr const char* kCompressedDepthTopic = "/camera/depth_gt/image/compressedDepth";
constexpr const char* kImuTopic = "/imu/data_raw";
constexpr const char* kTfTopic = "/tf";
constexpr const char* kTfStaticTopic = "/tf_static";
constexpr const char* kOdomFrame = "odom";
constexpr const char* kFootprintFrame = "base_footprint";
constexpr const char* kCameraLinkFrame = "camera_link";
constexpr const char* kOpticalFrame = "camera_color_optical_frame";
constexpr const char* kImuFrame = "imu_link";
}  // namespace sequence_bag

struct SequenceBagParams {
  std::string preset = "interiornet";  ///< trajectory preset: interiornet | scannet | robot (trajectory.h)
  /// Robot preset only: the camera's rigid mount on the wheeled base, on a level floor (CONVENTIONS.md:
  /// pitch 90 = level, < 90 looking down). Height in (0.05, 3) m, pitch in (0, 180) deg.
  double mount_height_m = 0.45;
  double mount_pitch_deg = 90.0;
  double mount_roll_deg = 0.0;
  double seconds = 20.0;               ///< trajectory length, s
  /// The camera stands still for the whole sequence at the planned trajectory's start (position, yaw,
  /// pitch, roll): a static stretch, where only the sensor noise changes from frame to frame.
  bool still = false;
  double rate_hz = 15.0;               ///< colour / ground-truth frame rate
  std::uint64_t seed = 0;              ///< scene (makeScene(seed, scene_id)), trajectory and IMU noise
  int scene_id = 0;
  int width = 320;                     ///< image size, pixels
  int height = 240;
  double fx = 0.0;                     ///< focal length, pixels; <= 0: 300 * width / 320
  double fy = 0.0;                     ///< <= 0: fx
  double imu_rate_hz = 200.0;
  double tf_rate_hz = 30.0;            ///< odometry tf rate (image stamps are always added)
  double start_stamp_s = 1000.0;       ///< stamp of the first frame, s (> 0: tf treats 0 as "latest")
  double accel_noise_sd = 0.02;        ///< m/s^2 per sample and axis
  double gyro_noise_sd = 0.003;        ///< rad/s per sample and axis
  Eigen::Vector3d accel_bias = Eigen::Vector3d(0.04, -0.03, 0.05);     ///< m/s^2, imu_link
  Eigen::Vector3d gyro_bias = Eigen::Vector3d(0.002, -0.0015, 0.001);  ///< rad/s, imu_link
  double image_noise_sigma = 1.5;      ///< render sensor noise, 8-bit levels
  int threads = 0;                     ///< render threads (<= 0: all cores)
  /// Also write the frames as a dataset folder (dataset_io.h; ids 0..n-1, splits/test.txt lists all),
  /// so `padepth eval` can score exactly the frames the bag holds. Empty: no folder.
  std::string dataset_dir;
  /// Record colour and depth as a robot's compressed image_transport topics: colour as
  /// sensor_msgs/CompressedImage JPEG ("rgb8; jpeg compressed bgr8", quality jpeg_quality) on
  /// kCompressedImageTopic, depth as compressedDepth 16UC1 PNG (millimetres) on kCompressedDepthTopic
  /// (compressed_image.h). The dataset folder keeps the uncompressed frames.
  bool compressed = false;
  int jpeg_quality = 90;  ///< 1..100
  /// The room: "procedural" (makeScene) or "furniture" (a room furnished with catalogue models,
  /// furnished_scenes.h; the trajectory is planned in its proxy, clear of every piece).
  std::string scenes = "procedural";
  std::string furniture_dir;       ///< the catalogues; empty: defaultCatalogueDirectory()
  double furniture_density = 1.0;  ///< FurnitureParams::density
  double furniture_people = 0.35;  ///< FurnitureParams::people_probability

  /// Throws InputError naming the parameter (non-positive rates or size, unknown preset, ...).
  void validate() const;
};

/// Mounting of the sensors on camera_link (REP 103 body axes).
Eigen::Isometry3d cameraLinkFromOptical();  ///< T_link_optical: the optical rotation + kOpticalOffsetInLink
Eigen::Isometry3d cameraLinkFromImu();      ///< T_link_imu on the camera: the mounting rotation + kImuOffsetInLink
/// T_link_imu of a sequence: the camera-mounted IMU above, or for the robot preset the IMU on the base
/// (the same mounting rotation against the base axes), seen from camera_link through the rigid mount.
Eigen::Isometry3d cameraLinkFromImu(const SequenceBagParams& params);

/// The trajectory parameters of a sequence: its preset's (trajectoryParamsForPreset), its length and,
/// for the robot preset, its mount. One source for the bag, the live node and the tests.
TrajectoryParams sequenceTrajectoryParams(const SequenceBagParams& params);

struct SequenceBagSummary {
  std::int64_t frames = 0;        ///< colour images (= camera_infos = ground-truth images)
  std::int64_t imu_samples = 0;
  std::int64_t tf_messages = 0;   ///< on /tf (each with 2 transforms)
  double duration_s = 0.0;        ///< last stamp - first stamp of all messages
  std::uint64_t bytes = 0;        ///< size of the bag file
  double scene_ceiling_m = 0.0;
  double min_pitch = 0.0, max_pitch = 0.0;    ///< rad, over the frames (true pose)
  double min_roll = 0.0, max_roll = 0.0;      ///< rad
  double min_height = 0.0, max_height = 0.0;  ///< m
  double min_clearance_m = 0.0;   ///< trajectory's minimum distance to any surface (robot: but the floor)
  std::string floor_warning;      ///< SensorSequence::floorWarning(): empty when the camera sees the floor
};

/// Generates and writes the bag (overwriting `out_path`). `progress` (optional) is called after
/// each frame with (frames written, frames total); `warn` (optional) once before the first frame when
/// the camera would see no floor in the whole run (SensorSequence::floorWarning). Throws InputError
/// for bad parameters or when the bag or dataset folder cannot be written.
SequenceBagSummary writeSequenceBag(const SequenceBagParams& params, const std::string& out_path,
                                    const std::function<void(std::int64_t, std::int64_t)>& progress = {},
                                    const std::function<void(const std::string&)>& warn = {});

}  // namespace pose_aware_depth
