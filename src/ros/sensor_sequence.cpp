#include "pose_aware_depth/ros/sensor_sequence.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <string>

#include <cv_bridge/cv_bridge.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"
#include "pose_aware_depth/core/synth/imu_simulation.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"
#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {

namespace sb = sequence_bag;

namespace {

std::int64_t stampNs(double start_s, std::int64_t k, double rate_hz) {
  // k / rate in nanoseconds from integers where possible: the same instant computed for two streams
  // (images at 15 Hz, tf at 30 Hz) lands on the same nanosecond.
  const long double ns = static_cast<long double>(k) * 1e9L / static_cast<long double>(rate_hz);
  return static_cast<std::int64_t>(std::llround(static_cast<long double>(start_s) * 1e9L)) +
         static_cast<std::int64_t>(std::llround(ns));
}

ros::Time timeFromNs(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(ns));
  return t;
}

// odom <- base_footprint and base_footprint <- camera_link for one trajectory state.
void robotTransforms(const TrajectoryState& s, Eigen::Isometry3d* T_odom_fp, Eigen::Isometry3d* T_fp_link) {
  Eigen::Isometry3d T_odom_opt = s.worldFromCamera();
  const Eigen::Isometry3d T_odom_link = T_odom_opt * cameraLinkFromOptical().inverse();
  Eigen::Isometry3d fp = Eigen::Isometry3d::Identity();
  fp.linear() = Eigen::AngleAxisd(s.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  fp.translation() = Eigen::Vector3d(T_odom_link.translation().x(), T_odom_link.translation().y(), 0.0);
  *T_odom_fp = fp;
  *T_fp_link = fp.inverse() * T_odom_link;
}

}  // namespace

struct SensorSequence::Impl {
  Scene scene;
  std::shared_ptr<const FurnishedScenes> furnished;
  std::shared_ptr<const FurnishedRoomScene> room;
  std::unique_ptr<Trajectory> trajectory;
  std::vector<ImuSample> imu;
  RenderOptions render;
};

SensorSequence::SensorSequence(const SequenceBagParams& params) : params_(params), impl_(new Impl) {
  params_.validate();
  K_.fx = params_.fx > 0.0 ? params_.fx : 300.0 * params_.width / 320.0;
  K_.fy = params_.fy > 0.0 ? params_.fy : K_.fx;
  K_.cx = (params_.width - 1) / 2.0;
  K_.cy = (params_.height - 1) / 2.0;
  K_.width = params_.width;
  K_.height = params_.height;
  K_.validate("synthetic sequence intrinsics");

  if (parseSceneSourceKind(params_.scenes) == SceneSourceKind::kFurniture) {
    FurnishedScenesOptions fo;
    fo.catalogue_dir = params_.furniture_dir;
    fo.params.density = params_.furniture_density;
    fo.params.people_probability = params_.furniture_people;
    impl_->furnished = FurnishedScenes::open(fo);
    impl_->room = impl_->furnished->prepare(impl_->furnished->room(params_.seed, params_.scene_id));
    impl_->scene = impl_->room->room().proxy;
  } else {
    impl_->scene = makeScene(params_.seed, params_.scene_id);
  }
  impl_->trajectory.reset(new Trajectory(impl_->scene, sequenceTrajectoryParams(params_), params_.seed));
  if (params_.still) {
    const TrajectoryState s0 = impl_->trajectory->at(0.0);
    impl_->trajectory.reset(
        new Trajectory(Trajectory::stationary(s0.position, s0.yaw, s0.pitch, s0.roll, params_.seconds)));
  }

  // The IMU simulation's mounting comes from the same transforms that go into /tf_static.
  const Eigen::Isometry3d T_opt_imu = cameraLinkFromOptical().inverse() * cameraLinkFromImu(params_);
  ImuParams ip;
  ip.rate_hz = params_.imu_rate_hz;
  ip.R_cam_imu = T_opt_imu.linear();
  ip.lever_arm_cam = T_opt_imu.translation();
  ip.accel_noise_sd = params_.accel_noise_sd;
  ip.gyro_noise_sd = params_.gyro_noise_sd;
  ip.accel_bias = params_.accel_bias;
  ip.gyro_bias = params_.gyro_bias;
  impl_->imu = simulateImu(*impl_->trajectory, ip, params_.seed);
  impl_->render.threads = params_.threads;
  impl_->render.noise_sigma = params_.image_noise_sigma;
  planStamps();
}

void SensorSequence::setStartStamp(double start_stamp_s) {
  if (next_imu_ != 0 || next_tf_ != 0) throw InputError("SensorSequence::setStartStamp: the stream has started");
  SequenceBagParams p = params_;
  p.start_stamp_s = start_stamp_s;
  p.validate();
  params_ = p;
  planStamps();
}

void SensorSequence::planStamps() {
  frame_ns_.clear();
  // Frame stamps k / rate with t < seconds; tf stamps: those plus j / tf_rate.
  start_ns_ = stampNs(params_.start_stamp_s, 0, 1.0);
  last_emitted_ns_ = start_ns_;
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t ns = stampNs(params_.start_stamp_s, k, params_.rate_hz);
    if (static_cast<double>(ns - start_ns_) * 1e-9 > params_.seconds - 1e-9 && k > 0) break;
    frame_ns_.push_back(ns);
  }
  std::set<std::int64_t> tf_set(frame_ns_.begin(), frame_ns_.end());
  for (std::int64_t j = 0;; ++j) {
    const std::int64_t ns = stampNs(params_.start_stamp_s, j, params_.tf_rate_hz);
    if (static_cast<double>(ns - start_ns_) * 1e-9 > params_.seconds) break;
    tf_set.insert(ns);
  }
  tf_ns_.assign(tf_set.begin(), tf_set.end());
}

SensorSequence::~SensorSequence() = default;

const Scene& SensorSequence::scene() const { return impl_->scene; }
const FurnishedScenes* SensorSequence::furnished() const { return impl_->furnished.get(); }
const FurnishedRoomScene* SensorSequence::furnishedRoom() const { return impl_->room.get(); }
const Trajectory& SensorSequence::trajectory() const { return *impl_->trajectory; }

tf2_msgs::TFMessage SensorSequence::staticTransforms() const {
  tf2_msgs::TFMessage st;
  const ros::Time t0 = timeFromNs(start_ns_);
  st.transforms.push_back(ros_conv::transformMsg(cameraLinkFromOptical(), sb::kCameraLinkFrame, sb::kOpticalFrame, t0));
  st.transforms.push_back(ros_conv::transformMsg(cameraLinkFromImu(params_), sb::kCameraLinkFrame, sb::kImuFrame, t0));
  return st;
}

std::string SensorSequence::floorWarning() const {
  // Rays through a 16 x 12 grid of pixels of up to 200 frames spread over the run; a ray sees the floor
  // when its first hit lies on z = 0 (the renderer's own ray cast, so furniture in the way counts).
  const Trajectory& traj = *impl_->trajectory;
  const std::size_t n = frameCount(), checked = std::min<std::size_t>(n, 200);
  double pitch_lo = M_PI, pitch_hi = 0.0;
  for (std::size_t i = 0; i < checked; ++i) {
    const std::size_t k = checked > 1 ? i * (n - 1) / (checked - 1) : 0;
    const TrajectoryState s = traj.at(std::min(traj.duration(), static_cast<double>(frame_ns_[k] - start_ns_) * 1e-9));
    pitch_lo = std::min(pitch_lo, s.pitch);
    pitch_hi = std::max(pitch_hi, s.pitch);
    for (int gy = 0; gy < 12; ++gy) {
      for (int gx = 0; gx < 16; ++gx) {
        const double u = (gx + 0.5) * K_.width / 16.0 - 0.5, v = (gy + 0.5) * K_.height / 12.0 - 0.5;
        const Eigen::Vector3d dir = s.R_world_cam * Eigen::Vector3d((u - K_.cx) / K_.fx, (v - K_.cy) / K_.fy, 1.0);
        const SceneHit hit = castRay(impl_->scene, s.position, dir);
        if (hit.hit && std::fabs(s.position.z() + hit.t * dir.z()) < 1e-3) return "";
      }
    }
  }
  std::ostringstream m;
  m.precision(3);
  m << "the camera sees no floor in any of the " << checked << " frames checked (pitch " << pitch_lo * 180.0 / M_PI
    << ".." << pitch_hi * 180.0 / M_PI << " deg";
  if (params_.preset == "robot") m << ", mount height " << params_.mount_height_m << " m";
  m << "): the pose prior's floor is never in view, so depth models cannot use it and floor alignment and "
       "--floor-check have nothing to work with; tilt the camera down (a lower pitch)";
  return m.str();
}

std::int64_t SensorSequence::nextStreamNs() const {
  const std::int64_t none = std::numeric_limits<std::int64_t>::max();
  const std::int64_t ti = next_imu_ < impl_->imu.size()
                              ? stampNs(params_.start_stamp_s, static_cast<std::int64_t>(next_imu_), params_.imu_rate_hz)
                              : none;
  const std::int64_t tt = next_tf_ < tf_ns_.size() ? tf_ns_[next_tf_] : none;
  return std::min(ti, tt);
}

std::int64_t SensorSequence::emitUpTo(std::int64_t limit_ns, const StreamSinks& sinks) {
  const double accel_var = params_.accel_noise_sd * params_.accel_noise_sd;
  const double gyro_var = params_.gyro_noise_sd * params_.gyro_noise_sd;
  const Trajectory& traj = *impl_->trajectory;
  for (;;) {
    const std::int64_t t = nextStreamNs();
    if (t > limit_ns || t == std::numeric_limits<std::int64_t>::max()) return last_emitted_ns_;
    const ros::Time stamp = timeFromNs(t);
    if (next_tf_ < tf_ns_.size() && tf_ns_[next_tf_] == t) {  // tf first at equal stamps
      Eigen::Isometry3d T_odom_fp, T_fp_link;
      robotTransforms(traj.at(std::min(traj.duration(), static_cast<double>(t - start_ns_) * 1e-9)), &T_odom_fp,
                      &T_fp_link);
      tf2_msgs::TFMessage m;
      m.transforms.push_back(ros_conv::transformMsg(T_odom_fp, sb::kOdomFrame, sb::kFootprintFrame, stamp));
      m.transforms.push_back(ros_conv::transformMsg(T_fp_link, sb::kFootprintFrame, sb::kCameraLinkFrame, stamp));
      if (sinks.tf) sinks.tf(m);
      ++next_tf_;
    } else {
      sensor_msgs::Imu m = ros_conv::imuToMsg(impl_->imu[next_imu_], stamp, sb::kImuFrame, false);
      for (int i = 0; i < 3; ++i) {
        m.angular_velocity_covariance[4 * i] = gyro_var;
        m.linear_acceleration_covariance[4 * i] = accel_var;
      }
      if (sinks.imu) sinks.imu(m);
      ++next_imu_;
    }
    last_emitted_ns_ = std::max(last_emitted_ns_, t);
  }
}

SensorSequence::Frame SensorSequence::frame(std::size_t k) const {
  const Trajectory& traj = *impl_->trajectory;
  const std::int64_t ns = frame_ns_.at(k);
  const TrajectoryState s = traj.at(std::min(traj.duration(), static_cast<double>(ns - start_ns_) * 1e-9));
  const Eigen::Isometry3d T_world_cam = s.worldFromCamera();
  RenderOptions ro = impl_->render;
  ro.frame_id = k;
  Frame f;
  f.rendered = impl_->furnished ? impl_->furnished->render(*impl_->room, K_, T_world_cam, ro)
                                : renderFrame(impl_->scene, K_, T_world_cam, ro);
  f.record = makeFrameRecord(static_cast<std::int64_t>(k), params_.scene_id, K_, T_world_cam);
  std_msgs::Header h;
  h.stamp = timeFromNs(ns);
  h.frame_id = sb::kOpticalFrame;
  h.seq = static_cast<std::uint32_t>(k);
  f.image = cv_bridge::CvImage(h, "rgb8", f.rendered.rgb).toImageMsg();
  f.info = ros_conv::cameraInfoFor(K_, h);
  f.depth_gt = ros_conv::depthToMsg(f.rendered.depth, h);
  return f;
}

}  // namespace pose_aware_depth
