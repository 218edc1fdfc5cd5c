#include "pose_aware_depth/ros/sequence_bag.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
#include <nlohmann/json.hpp>
#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"
#include "pose_aware_depth/core/synth/imu_simulation.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"
#include "pose_aware_depth/ros/bag_output.h"
#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/sensor_sequence.h"

namespace pose_aware_depth {

namespace sb = sequence_bag;
namespace fs = std::filesystem;

namespace {

// Where the colour camera's optical centre sits on camera_link (m, body axes): a few centimetres to
// the left, as on common RGB-D heads, so the tf chain has a translation to get right.
const Eigen::Vector3d kOpticalOffsetInLink(0.0, 0.015, 0.0);
// The IMU: rotated by roll 4 deg, pitch -7 deg, yaw 90 deg (fixed axes, ZYX) against camera_link and
// mounted 3 cm to the left, 1 cm up, 5 mm back. Deliberately not a multiple of 90 deg about a single
// axis: a wrong camera <- imu rotation anywhere shows as a gravity error of several degrees.
const Eigen::Vector3d kImuMountingRpy(4.0 * M_PI / 180.0, -7.0 * M_PI / 180.0, M_PI / 2.0);
const Eigen::Vector3d kImuOffsetInLink(-0.005, 0.03, 0.01);
// The robot preset's IMU on the base (body axes, origin on the floor between the wheels): on the base
// plate, 15 cm up, a little behind and left of the turning centre.
const Eigen::Vector3d kImuOffsetInBase(-0.06, 0.04, 0.15);

void fail(const std::string& what) { throw InputError("synth-bag: " + what); }

}  // namespace

Eigen::Isometry3d cameraLinkFromOptical() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Columns: the optical axes (x right, y down, z forward) in body axes (x forward, y left, z up).
  T.linear() = cameraFromBodyFrameRotation().transpose();
  T.translation() = kOpticalOffsetInLink;
  return T;
}

Eigen::Isometry3d cameraLinkFromImu() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(kImuMountingRpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(kImuMountingRpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(kImuMountingRpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = kImuOffsetInLink;
  return T;
}

Eigen::Isometry3d cameraLinkFromImu(const SequenceBagParams& params) {
  if (params.preset != "robot") return cameraLinkFromImu();
  const WheeledBaseParams w = sequenceTrajectoryParams(params).wheeled_base;
  // The optical frame in the base (trajectory.h: the mount), then the IMU in the base.
  Eigen::Isometry3d T_base_opt = Eigen::Isometry3d::Identity();
  T_base_opt.linear() = worldFromCameraRotation(0.0, w.pitch_rad, w.roll_rad);
  T_base_opt.translation() = Eigen::Vector3d(w.forward_m, 0.0, w.height_m);
  Eigen::Isometry3d T_base_imu = cameraLinkFromImu();
  T_base_imu.translation() = kImuOffsetInBase;
  return cameraLinkFromOptical() * T_base_opt.inverse() * T_base_imu;
}

TrajectoryParams sequenceTrajectoryParams(const SequenceBagParams& params) {
  TrajectoryParams tp = trajectoryParamsForPreset(params.preset);
  tp.duration_s = params.seconds;
  if (tp.wheeled_base.enabled) {
    tp.wheeled_base.height_m = params.mount_height_m;
    tp.wheeled_base.pitch_rad = params.mount_pitch_deg * M_PI / 180.0;
    tp.wheeled_base.roll_rad = params.mount_roll_deg * M_PI / 180.0;
  }
  return tp;
}

void SequenceBagParams::validate() const {
  if (preset != "interiornet" && preset != "scannet" && preset != "robot") {
    fail("--preset '" + preset + "' is not one of interiornet, scannet, robot");
  }
  {
    std::ostringstream m;
    m << "--mount-height-m " << mount_height_m << " is outside (0.05, 3) m (the camera centre above the floor)";
    if (!(std::isfinite(mount_height_m) && mount_height_m > 0.05 && mount_height_m < 3.0)) fail(m.str());
  }
  {
    std::ostringstream m;
    m << "--mount-pitch-deg " << mount_pitch_deg << " is outside (0, 180) deg (90 = level, below 90 looks down)";
    if (!(std::isfinite(mount_pitch_deg) && mount_pitch_deg > 0.0 && mount_pitch_deg < 180.0)) fail(m.str());
  }
  if (!(std::isfinite(mount_roll_deg) && mount_roll_deg > -180.0 && mount_roll_deg <= 180.0)) {
    fail("--mount-roll-deg must be in (-180, 180] deg");
  }
  if (!(std::isfinite(seconds) && seconds > 0.0 && seconds <= 3600.0)) fail("--seconds must be in (0, 3600]");
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0 && rate_hz <= 120.0)) fail("--rate must be in (0, 120] Hz");
  if (!(std::isfinite(imu_rate_hz) && imu_rate_hz > 0.0 && imu_rate_hz <= 2000.0)) {
    fail("--imu-rate must be in (0, 2000] Hz");
  }
  if (!(std::isfinite(tf_rate_hz) && tf_rate_hz > 0.0 && tf_rate_hz <= 1000.0)) fail("--tf-rate must be in (0, 1000] Hz");
  if (width < 8 || height < 8 || width > 4096 || height > 4096) fail("--width and --height must be in [8, 4096]");
  if (!std::isfinite(fx) || !std::isfinite(fy)) fail("--fx and --fy must be finite");
  if (!(std::isfinite(start_stamp_s) && start_stamp_s > 0.0 && start_stamp_s < 4e9)) {
    fail("--start-stamp must be in (0, 4e9) s (tf reads stamp 0 as 'the latest')");
  }
  if (!(std::isfinite(accel_noise_sd) && accel_noise_sd >= 0.0 && std::isfinite(gyro_noise_sd) && gyro_noise_sd >= 0.0)) {
    fail("--accel-noise-sd and --gyro-noise-sd must be finite and >= 0");
  }
  if (!accel_bias.allFinite() || !gyro_bias.allFinite()) fail("--accel-bias and --gyro-bias must be finite");
  if (!(std::isfinite(image_noise_sigma) && image_noise_sigma >= 0.0)) fail("--image-noise must be finite and >= 0");
  if (scene_id < 0) fail("--scene must be >= 0");
  if (jpeg_quality < 1 || jpeg_quality > 100) fail("--jpeg-quality must be in [1, 100]");
  try {
    parseSceneSourceKind(scenes);
    FurnitureParams fp;
    fp.density = furniture_density;
    fp.people_probability = furniture_people;
    validateFurnitureParams(fp);
  } catch (const InputError& e) {
    fail(std::string("--scenes / --furniture-*: ") + e.what());
  }
}

SequenceBagSummary writeSequenceBag(const SequenceBagParams& params, const std::string& out_path,
                                    const std::function<void(std::int64_t, std::int64_t)>& progress,
                                    const std::function<void(const std::string&)>& warn) {
  SensorSequence seq(params);
  const std::int64_t start_ns = seq.startNs();
  const std::string floor_warning = seq.floorWarning();
  if (!floor_warning.empty() && warn) warn(floor_warning);
  if (!params.dataset_dir.empty()) createDatasetFolder(params.dataset_dir, /*overwrite=*/true);

  rosbag::Bag bag;
  try {
    bag.open(out_path, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    fail("cannot write the bag '" + out_path + "': " + e.what() + " (does the folder exist?)");
  }
  bag.setCompression(rosbag::compression::LZ4);

  // tf_static first, latched, as a static_transform_publisher would record it.
  {
    const tf2_msgs::TFMessage st = seq.staticTransforms();
    const ros::Time t0 = st.transforms.front().header.stamp;
    // Latched, and marked as padepth's (bag_output.h: a later synth-bag may replace this file).
    bag.write(sb::kTfStaticTopic, t0, st, padepthConnectionHeader<tf2_msgs::TFMessage>(sb::kTfStaticTopic, true));
  }

  SequenceBagSummary sum;
  sum.floor_warning = floor_warning;
  sum.scene_ceiling_m = sceneCeilingHeight(seq.scene());
  sum.min_clearance_m = seq.trajectory().minimumClearance(seq.scene(), 0.02);
  sum.min_pitch = sum.min_roll = sum.min_height = std::numeric_limits<double>::infinity();
  sum.max_pitch = sum.max_roll = sum.max_height = -std::numeric_limits<double>::infinity();
  std::int64_t last_ns = start_ns;
  std::vector<FrameRecord> records;
  SensorSequence::StreamSinks sinks;
  sinks.tf = [&](const tf2_msgs::TFMessage& m) { bag.write(sb::kTfTopic, m.transforms.front().header.stamp, m); };
  sinks.imu = [&](const sensor_msgs::Imu& m) { bag.write(sb::kImuTopic, m.header.stamp, m); };

  try {
    for (std::size_t k = 0; k < seq.frameCount(); ++k) {
      const std::int64_t ns = seq.frameNs(k);
      last_ns = std::max(last_ns, seq.emitUpTo(ns, sinks));
      const SensorSequence::Frame f = seq.frame(k);
      const ros::Time stamp = f.image->header.stamp;
      if (params.compressed) {
        bag.write(sb::kCompressedImageTopic, stamp,
                  *ros_conv::compressRgb(f.rendered.rgb, f.image->header, ros_conv::ColourCodec::kJpeg,
                                         params.jpeg_quality));
        bag.write(sb::kInfoTopic, stamp, *f.info);
        bag.write(sb::kCompressedDepthTopic, stamp,
                  *ros_conv::compressDepth(f.rendered.depth, f.depth_gt->header,
                                           ros_conv::CompressedDepthEncoding::k16UC1));
      } else {
        bag.write(sb::kImageTopic, stamp, *f.image);
        bag.write(sb::kInfoTopic, stamp, *f.info);
        bag.write(sb::kDepthGtTopic, stamp, *f.depth_gt);
      }
      last_ns = std::max(last_ns, ns);

      const FrameRecord& rec = f.record;
      sum.min_pitch = std::min(sum.min_pitch, rec.pose.pitch);
      sum.max_pitch = std::max(sum.max_pitch, rec.pose.pitch);
      sum.min_roll = std::min(sum.min_roll, rec.pose.roll);
      sum.max_roll = std::max(sum.max_roll, rec.pose.roll);
      sum.min_height = std::min(sum.min_height, rec.pose.height);
      sum.max_height = std::max(sum.max_height, rec.pose.height);
      if (!params.dataset_dir.empty()) {
        writeFrameImages(params.dataset_dir, rec.id, f.rendered.rgb, f.rendered.depth);
        records.push_back(rec);
      }
      ++sum.frames;
      if (progress) progress(sum.frames, static_cast<std::int64_t>(seq.frameCount()));
    }
    last_ns = std::max(last_ns, seq.emitUpTo(std::numeric_limits<std::int64_t>::max() - 1, sinks));
    bag.close();
  } catch (const rosbag::BagException& e) {
    fail("writing '" + out_path + "' failed: " + e.what() + " (disk full?)");
  }
  sum.imu_samples = seq.imuEmitted();
  sum.tf_messages = seq.tfEmitted();
  sum.duration_s = static_cast<double>(last_ns - start_ns) * 1e-9;
  std::error_code ec;
  sum.bytes = static_cast<std::uint64_t>(fs::file_size(out_path, ec));

  if (!params.dataset_dir.empty()) {
    const fs::path dir(params.dataset_dir);
    writeFramesCsv((dir / "frames.csv").string(), records);
    std::vector<std::int64_t> ids;
    for (const FrameRecord& r : records) ids.push_back(r.id);
    fs::create_directories(dir / "splits", ec);
    writeFrameList((dir / "splits" / "test.txt").string(), ids,
                   "every frame of the sequence bag " + fs::path(out_path).filename().string());
    std::ostringstream id;
    id << "synth-bag-" << params.preset << "-seed" << params.seed << "-scene" << params.scene_id;
    if (params.still) id << "-still";
    nlohmann::json meta = {
        {"format_version", kDatasetFormatVersion},
        {"dataset_id", id.str()},
        {"generator", "padepth synth-bag"},
        {"preset", params.preset},
        {"still", params.still},
        {"seed", params.seed},
        {"scene_id", params.scene_id},
        {"bag", fs::absolute(out_path, ec).lexically_normal().string()},
        {"frame_stamps", "frame id k has the bag stamp start_stamp_s + k / rate_hz"},
        {"start_stamp_s", params.start_stamp_s},
        {"rate_hz", params.rate_hz},
        {"seconds", params.seconds},
        {"frames", sum.frames},
        {"scenes", 1},
        {"image_noise_sigma", params.image_noise_sigma}};
    if (params.preset == "robot") {
      meta["mount"] = {{"height_m", params.mount_height_m},
                       {"pitch_deg", params.mount_pitch_deg},
                       {"roll_deg", params.mount_roll_deg}};
    }
    nlohmann::json m = meta;
    if (seq.furnished()) {
      // Only for furnished rooms, so procedural folders keep their meta.json.
      m["scene_source"] = "furniture";
      const std::vector<int> used = modelsUsed(seq.furnishedRoom()->room());
      m["furniture"] = seq.furnished()->metaJson(std::set<int>(used.begin(), used.end()));
    }
    writeMetaJson((dir / "meta.json").string(), m);
  }
  return sum;
}

}  // namespace pose_aware_depth
