// FramePoseSource: the pose prior of one frame from the pose policy's source (IMU gravity with the
// tf of the IMU to the camera, tf, fixed values or the pose regressor), its height, age and stale
// handling. FramePipeline (frame_pipeline.cpp) asks it once per frame.
#include "pose_aware_depth/ros/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/pose_regressor.h"

#include "frame_pipeline_internal.h"

namespace pose_aware_depth {

using frame_pipeline_internal::Clock;
using frame_pipeline_internal::msSince;
using frame_pipeline_internal::stripSlash;

// ---- helpers -------------------------------------------------------------------------------------

namespace {

PriorSource priorOf(PoseSourceKind k) {
  switch (k) {
    case PoseSourceKind::kImu: return PriorSource::kImu;
    case PoseSourceKind::kTf: return PriorSource::kTf;
    case PoseSourceKind::kFixed: return PriorSource::kFixed;
    case PoseSourceKind::kPredicted: return PriorSource::kPredicted;
  }
  return PriorSource::kNone;
}

PriorSource priorOf(HeightSourceKind k) {
  switch (k) {
    case HeightSourceKind::kTf: return PriorSource::kTf;
    case HeightSourceKind::kFixed: return PriorSource::kFixed;
    case HeightSourceKind::kPredicted: return PriorSource::kPredicted;
  }
  return PriorSource::kNone;
}

std::string fmtS(double s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << s;
  return o.str();
}

std::string tfFix(const std::string& target, const std::string& source) {
  return "publish the transform chain " + target + " -> ... -> " + source +
         " on /tf or /tf_static (robot_state_publisher, odometry or a static transform), or choose "
         "another pose_source / height_source";
}

/// target <- source at the stamp, else the newest one (its age then says how old). Age in seconds.
TfResult lookupNearStamp(const TfLookup& tf, const std::string& target, const std::string& source,
                         const ros::Time& stamp, double timeout_s, double* age, std::string* exact_error) {
  TfResult r = tf.lookup(target, source, stamp, timeout_s);
  if (r.ok) {
    *age = std::abs((stamp - r.stamp).toSec());
    return r;
  }
  *exact_error = r.error;
  TfResult latest = tf.lookup(target, source, ros::Time(0), 0.0);
  if (latest.ok) *age = std::abs((stamp - latest.stamp).toSec());
  return latest;
}

}  // namespace

struct FramePoseSource::RawPose {
  bool ok = false;
  CameraPose pose;
  double age = 0.0;
  PriorSource source = PriorSource::kNone;
  PriorSource height_source = PriorSource::kNone;
  std::string status;  // why not, when !ok
  PoseIssue issue;
};

// ---- construction --------------------------------------------------------------------------------

FramePoseSource::FramePoseSource(const PosePolicy& policy, const ImuGravityEstimatorParams& imu,
                                 PoseRegressor* regressor)
    : policy_(policy), regressor_(regressor), imu_(imu) {
  policy_.gravity_frame = stripSlash(policy_.gravity_frame);
  policy_.floor_frame = stripSlash(policy_.floor_frame);
  policy_.validate();
  if (policy_.source == PoseSourceKind::kPredicted && regressor_ == nullptr) {
    throw InputError("pose_source predicted needs pose_model_path (a pose regressor made by "
                     "`padepth train-pose`); set it, or choose pose_source imu, tf or fixed");
  }
}

bool FramePoseSource::needsTf() const {
  const PosePolicy& p = policy_;
  return p.source == PoseSourceKind::kTf || p.source == PoseSourceKind::kImu ||
         p.height_source == HeightSourceKind::kTf;
}
// ---- IMU -----------------------------------------------------------------------------------------

ImuAddResult FramePoseSource::addImu(const ImuMeasurement& sample, const std::string& imu_frame) {
  ImuMeasurement m = sample;
  if (!policy_.imu_use_orientation) m.has_orientation = false;
  const ImuAddResult r = imu_.add(m);
  const bool accepted = r == ImuAddResult::kAcceptedOrientation || r == ImuAddResult::kAcceptedFilter ||
                        r == ImuAddResult::kInitialised || r == ImuAddResult::kReinitialised;
  if (accepted) {
    {
      std::lock_guard<std::mutex> lock(imu_mutex_);
      imu_frame_ = stripSlash(imu_frame);
      imu_newest_s_ = m.stamp_s;
    }
    imu_cv_.notify_all();
  }
  return r;
}

void FramePoseSource::waitForImu(const ros::Time& stamp) {
  if (policy_.imu_wait_s <= 0.0) return;
  const double t = stamp.toSec();
  std::unique_lock<std::mutex> lock(imu_mutex_);
  imu_cv_.wait_for(lock, std::chrono::duration<double>(policy_.imu_wait_s),
                   [&] { return imu_newest_s_ >= t; });
}

bool FramePoseSource::updateCameraFromImu(const FrameInput& in, const TfLookup* tf, PoseIssue* issue) {
  std::string imu_frame;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    imu_frame = imu_frame_;
  }
  const std::string cam = stripSlash(in.frame_id);
  const std::string pair = cam + "<-" + imu_frame;
  if (imu_frame.empty() || imu_frame == cam) {
    // An IMU without a frame_id, or one that reports in the optical frame itself: no rotation.
    if (pair != camera_from_imu_pair_) imu_.setCameraFromImu(Eigen::Quaterniond::Identity());
    camera_from_imu_pair_ = pair;
    have_camera_from_imu_ = true;
    return true;
  }
  const bool known = have_camera_from_imu_ && pair == camera_from_imu_pair_;
  TfResult t;
  if (tf != nullptr) t = tf->lookup(cam, imu_frame, ros::Time(0), known ? 0.0 : policy_.tf_timeout_s);
  if (!t.ok) {
    if (known) return true;  // mounting is static in practice: keep the rotation we have
    issue->kind = "missing_tf_imu";
    issue->what = "no transform " + cam + " <- " + imu_frame + " (camera <- IMU mounting): " +
                  (tf == nullptr ? std::string("no tf available") : t.error);
    issue->fix = tfFix(cam, imu_frame);
    return false;
  }
  try {
    imu_.setCameraFromImu(Eigen::Quaterniond(t.transform.rotation()));
  } catch (const InputError& e) {
    issue->kind = "bad_tf_imu";
    issue->what = "transform " + cam + " <- " + imu_frame + " is not a rotation: " + e.what();
    issue->fix = tfFix(cam, imu_frame);
    return false;
  }
  camera_from_imu_pair_ = pair;
  have_camera_from_imu_ = true;
  return true;
}

// ---- pose sources --------------------------------------------------------------------------------

bool FramePoseSource::heightAt(const FrameInput& in, const TfLookup* tf, double* height, double* age,
                             PoseIssue* issue) {
  const PosePolicy& p = policy_;
  *age = 0.0;
  if (p.height_source == HeightSourceKind::kFixed) {
    *height = p.fixed.height;
    return true;
  }
  // kTf (kPredicted is handled by the caller).
  const std::string cam = stripSlash(in.frame_id);
  std::string exact_error;
  const TfResult t = tf == nullptr ? TfResult()
                                   : lookupNearStamp(*tf, p.floor_frame, cam, in.stamp, p.tf_timeout_s, age,
                                                     &exact_error);
  if (!t.ok) {
    issue->kind = "missing_tf_floor";
    issue->what = "no transform " + p.floor_frame + " <- " + cam + " for the camera height: " +
                  (tf == nullptr ? std::string("no tf available") : exact_error);
    issue->fix = tfFix(p.floor_frame, cam) + " (or set height_source fixed and fixed_height_m)";
    return false;
  }
  *height = poseFromGravityAlignedTransforms(Eigen::Matrix3d::Identity(), t.transform).height;
  return true;
}

FramePoseSource::RawPose FramePoseSource::lookupPose(const FrameInput& in, const TfLookup* tf) {
  RawPose r;
  const PosePolicy& p = policy_;
  r.source = priorOf(p.source);
  r.height_source = priorOf(p.height_source);
  double height = p.fixed.height, height_age = 0.0;
  const bool height_external = p.height_source != HeightSourceKind::kPredicted;

  switch (p.source) {
    case PoseSourceKind::kFixed: {
      if (height_external && !heightAt(in, tf, &height, &height_age, &r.issue)) {
        r.status = r.issue.what;
        return r;
      }
      r.pose = p.fixed;
      r.pose.height = height;
      r.age = height_age;
      r.ok = true;
      return r;
    }
    case PoseSourceKind::kPredicted: {
      CameraPose q = regressor_->predict(in.rgb, in.intrinsics);
      if (height_external) {
        if (!heightAt(in, tf, &height, &height_age, &r.issue)) {
          r.status = r.issue.what;
          return r;
        }
        q.height = height;
      }
      r.pose = q;
      r.age = height_age;
      r.ok = true;
      return r;
    }
    case PoseSourceKind::kTf: {
      const std::string cam = stripSlash(in.frame_id);
      std::string exact_error;
      double g_age = 0.0;
      const TfResult g = tf == nullptr ? TfResult()
                                       : lookupNearStamp(*tf, p.gravity_frame, cam, in.stamp, p.tf_timeout_s,
                                                         &g_age, &exact_error);
      if (!g.ok) {
        r.issue.kind = "missing_tf_gravity";
        r.issue.what = "no transform " + p.gravity_frame + " <- " + cam + " for gravity: " +
                       (tf == nullptr ? std::string("no tf available") : exact_error);
        r.issue.fix = tfFix(p.gravity_frame, cam);
        r.status = r.issue.what;
        return r;
      }
      if (p.height_source == HeightSourceKind::kTf && p.floor_frame == p.gravity_frame) {
        r.pose = poseFromGravityAlignedTransforms(g.transform.rotation(), g.transform);
        r.age = g_age;
      } else {
        if (!heightAt(in, tf, &height, &height_age, &r.issue)) {
          r.status = r.issue.what;
          return r;
        }
        r.pose = poseFromGravityAlignedTransforms(g.transform.rotation(), Eigen::Isometry3d::Identity());
        r.pose.height = height;
        r.age = std::max(g_age, height_age);
      }
      r.ok = true;
      return r;
    }
    case PoseSourceKind::kImu: {
      waitForImu(in.stamp);
      const ImuGravityStatus st = imu_.status();
      if (!st.initialised) {
        r.issue.kind = "imu_no_data";
        r.issue.what = st.accepted == 0 ? "no usable IMU sample received yet"
                                        : "the IMU estimate was reset and has no sample since";
        r.issue.fix = "check that the IMU publishes sensor_msgs/Imu on this topic (remap imu), with finite "
                      "values in m/s^2 and rad/s";
        r.status = "no IMU data yet";
        return r;
      }
      if (!updateCameraFromImu(in, tf, &r.issue)) {
        r.status = r.issue.what;
        return r;
      }
      if (height_external && !heightAt(in, tf, &height, &height_age, &r.issue)) {
        r.status = r.issue.what;
        return r;
      }
      double imu_age = 0.0;
      ImuQueryResult why = ImuQueryResult::kOk;
      if (!imu_.poseAt(in.stamp.toSec(), height, &r.pose, &imu_age, &why)) {
        r.status = std::string("IMU: ") + describe(why);
        if (why == ImuQueryResult::kExpired || why == ImuQueryResult::kInGap) {
          r.issue.kind = "imu_query";
          r.issue.what = "no IMU gravity at the image stamp " + fmtS(in.stamp.toSec()) + ": " + describe(why);
          r.issue.fix = why == ImuQueryResult::kExpired
                            ? "the image is older than the IMU history: raise imu_history or reduce the "
                              "image latency"
                            : "the IMU stream has gaps longer than imu_max_gap: check the IMU driver";
        }
        return r;
      }
      r.age = std::max(imu_age, height_age);
      r.ok = true;
      return r;
    }
  }
  return r;
}

PoseStep FramePoseSource::estimate(const FrameInput& in, const TfLookup* tf) {
  PoseStep r;
  const auto t_pose = Clock::now();
  CameraPose pose;
  const PosePolicy& p = policy_;
  RawPose raw = lookupPose(in, tf);
  r.issue = raw.issue;
  if (raw.ok) {
    have_last_ = true;
    last_pose_ = raw.pose;
    last_source_ = raw.source;
    last_height_source_ = raw.height_source;
    last_data_stamp_ = in.stamp - ros::Duration(std::min(raw.age, in.stamp.toSec()));
  }
  r.pose_ms = msSince(t_pose);
  if (raw.ok && raw.age <= p.max_pose_age_s) {
    pose = raw.pose;
    r.prior.source = raw.source;
    r.prior.height_source = raw.height_source;
    r.prior.age_s = raw.age;
    r.status = std::string("ok (") + poseSourceName(p.source) + ", age " + fmtS(raw.age) + " s)";
  } else if (!have_last_) {
    r.outcome = FrameOutcome::kWaitingForPose;
    r.status = "waiting for pose (" + std::string(poseSourceName(p.source)) + "): " + raw.status;
    return r;
  } else {
    const double age = raw.ok ? raw.age : std::abs((in.stamp - last_data_stamp_).toSec());
    const std::string why = raw.ok ? "pose age " + fmtS(age) + " s > max_pose_age " + fmtS(p.max_pose_age_s) + " s"
                                   : raw.status;
    r.prior.stale = true;
    r.prior.age_s = age;
    switch (p.on_stale) {
      case StalePolicy::kSkip:
        r.outcome = FrameOutcome::kSkippedStale;
        r.status = "stale, frame skipped (on_stale_pose skip): " + why;
        return r;
      case StalePolicy::kLast:
        pose = last_pose_;
        r.prior.source = last_source_;
        r.prior.height_source = last_height_source_;
        r.status = "stale, using the last pose (on_stale_pose last): " + why;
        break;
      case StalePolicy::kFixed:
        pose = p.fixed;
        r.prior.source = PriorSource::kFixed;
        r.prior.height_source = PriorSource::kFixed;
        r.status = "stale, using the fixed pose (on_stale_pose fixed): " + why;
        break;
    }
  }
  r.prior.pitch = pose.pitch;
  r.prior.roll = pose.roll;
  r.prior.height = pose.height;
  r.outcome = FrameOutcome::kDepth;
  r.pose = pose;
  return r;
}

}  // namespace pose_aware_depth
