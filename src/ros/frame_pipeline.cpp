#include "pose_aware_depth/ros/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/flip_augmentation.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/inference/pose_regressor.h"

namespace pose_aware_depth {

// The names and parsers of the enums above are in pipeline_names.cpp (Torch-free, for the YAML reader).

void PosePolicy::validate() const {
  auto fail = [](const std::string& what) { throw InputError(what); };
  if (!(max_pose_age_s > 0.0)) fail("max_pose_age " + std::to_string(max_pose_age_s) + " s must be positive");
  if (!(std::isfinite(tf_timeout_s) && tf_timeout_s >= 0.0)) {
    fail("tf_timeout " + std::to_string(tf_timeout_s) + " s must be finite and >= 0");
  }
  if (!(std::isfinite(imu_wait_s) && imu_wait_s >= 0.0)) {
    fail("imu_wait " + std::to_string(imu_wait_s) + " s must be finite and >= 0");
  }
  if (!(std::isfinite(fixed.pitch) && fixed.pitch >= 0.0 && fixed.pitch <= M_PI)) {
    fail("fixed_pitch_deg " + std::to_string(fixed.pitch * 180.0 / M_PI) + " must be in [0, 180]");
  }
  if (!(std::isfinite(fixed.roll) && std::abs(fixed.roll) <= M_PI)) {
    fail("fixed_roll_deg " + std::to_string(fixed.roll * 180.0 / M_PI) + " must be in [-180, 180]");
  }
  if (!std::isfinite(fixed.height)) fail("fixed_height_m must be finite");
  if (source == PoseSourceKind::kTf && gravity_frame.empty()) {
    fail("gravity_frame is empty; pose_source tf needs a gravity-aligned frame (z up), e.g. odom");
  }
  if (height_source == HeightSourceKind::kTf && floor_frame.empty()) {
    fail("floor_frame is empty; height_source tf needs a frame with z = 0 on the floor, e.g. base_footprint");
  }
  if (height_source == HeightSourceKind::kPredicted && source != PoseSourceKind::kPredicted) {
    fail(std::string("height_source predicted needs pose_source predicted (pose_source is ") +
         poseSourceName(source) + ")");
  }
}

// ---- helpers -------------------------------------------------------------------------------------

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string stripSlash(const std::string& frame) {
  return (!frame.empty() && frame[0] == '/') ? frame.substr(1) : frame;
}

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

FramePipeline::FramePipeline(const FramePipelineConfig& config) : config_(config) {
  config_.pose.gravity_frame = stripSlash(config_.pose.gravity_frame);
  config_.pose.floor_frame = stripSlash(config_.pose.floor_frame);
  config_.pose.validate();
  predictor_.reset(new DepthPredictor(config_.model_path, config_.ceiling_m, config_.device));
  ceiling_m_ = predictor_->ceiling();
  ceiling_override_ = usesPose() && ceiling_m_ != predictor_->contract().ceiling_m;
  const ModelContract& contract = predictor_->contract();
  if (config_.align == "floor") {
    aligning_ = true;
  } else if (config_.align == "auto" || config_.align.empty()) {
    aligning_ = contract.isRelative();
  } else if (config_.align == "none") {
    if (contract.isRelative() && !config_.allow_unaligned_relative) {
      throw InputError("model '" + config_.model_path + "' outputs " + depthOutputKindName(contract.output_kind) +
                       " (no metric scale): align none cannot give metres; use align auto or floor with a pose "
                       "source (imu, tf, fixed or predicted) for its floor prior");
    }
  } else {
    throw InputError("align '" + config_.align + "' is not one of auto, none, floor");
  }
  if (!std::isfinite(config_.align_smoothing_s) || config_.align_smoothing_s < 0) {
    throw InputError("align_smoothing_s must be >= 0 s (0: no smoothing), got " +
                     std::to_string(config_.align_smoothing_s));
  }
  prior_at_start_ = aligning_;
  align_filter_.reset(new AlignmentFilter(config_.align_smoothing_s));
  if (config_.pose_check) {
    PoseCheckOptions o = config_.pose_check_options;
    const PosePolicy& p = config_.pose;
    switch (p.height_source) {
      case HeightSourceKind::kFixed:
        o.height_name = "camera height param fixed_height_m";
        o.height_fix = "set fixed_height_m to the camera's height above the floor";
        break;
      case HeightSourceKind::kTf:
        o.height_name = "camera height from tf (" + p.floor_frame + ")";
        o.height_fix = "check that " + p.floor_frame + " has z = 0 on the floor and the camera's mounting height in "
                       "the robot description";
        break;
      case HeightSourceKind::kPredicted:
        o.height_name = "predicted camera height";
        o.height_fix = "the pose regressor is off for this view; give the height by tf or fixed_height_m";
        break;
    }
    switch (p.source) {
      case PoseSourceKind::kImu: o.angle_fix = "check the IMU mounting tf (camera <- IMU rotation)"; break;
      case PoseSourceKind::kTf: o.angle_fix = "check the camera's mounting tf (" + p.gravity_frame + " -> camera)"; break;
      case PoseSourceKind::kFixed: o.angle_fix = "set fixed_pitch_deg / fixed_roll_deg to the camera's tilt"; break;
      case PoseSourceKind::kPredicted: o.angle_fix = "the pose regressor is off for this view; use imu or tf"; break;
    }
    pose_check_.reset(new PoseSelfCheck(o));
  }
  if (needsPrior() && config_.pose.source == PoseSourceKind::kPredicted) {
    if (config_.pose_model_path.empty()) {
      throw InputError("pose_source predicted needs pose_model_path (a pose regressor made by "
                       "`padepth train-pose`); set it, or choose pose_source imu, tf or fixed");
    }
    regressor_.reset(new PoseRegressor(config_.pose_model_path));
  }
  PosePolicy policy = config_.pose;
  // An RGB-only model never asks for a pose: predicted without a regressor is then harmless.
  if (!regressor_ && policy.source == PoseSourceKind::kPredicted) {
    policy.source = PoseSourceKind::kFixed;
    policy.height_source = HeightSourceKind::kFixed;
  }
  pose_.reset(new FramePoseSource(policy, config_.imu, regressor_.get()));
}

FramePipeline::~FramePipeline() = default;

void FramePipeline::alignToPrior(DepthPrediction* pred, const CameraPose& prior, double stamp_s,
                                 FrameAlignmentInfo* info) {
  const ModelContract& c = predictor_->contract();
  FloorAlignmentOptions o;
  o.min_depth_m = c.depth_min_m;
  o.max_depth_m = c.depth_max_m;
  o.ceiling_height_m = config_.align_ceiling_m;
  const FloorAlignmentResult fit = alignToFloor(pred->model_raw, pred->model_intrinsics, prior, c.output_kind, o);
  info->active = true;
  info->support = fit.support;
  info->candidates = fit.candidates;
  DepthAlignment use;
  if (fit.ok) {
    info->fitted = true;
    info->frame_scale = fit.alignment.scale;
    info->residual_m = fit.residual_m;
    use = align_filter_->update(fit.alignment, stamp_s);
  } else {
    info->reason = fit.reason;
    // A refused frame may borrow a recent filtered alignment (the scene cannot have changed much in a
    // time constant); otherwise it has no scale it can stand behind and is published as NaN.
    const double hold_s = std::max(0.5, 2.0 * config_.align_smoothing_s);
    const double age = stamp_s - align_filter_->lastStamp();
    if (align_filter_->initialised() && age >= 0 && age <= hold_s) {
      info->held = true;
      use = align_filter_->current();
    } else {
      pred->depth.setTo(std::numeric_limits<float>::quiet_NaN());
      pred->model_depth.setTo(std::numeric_limits<float>::quiet_NaN());
      info->scale = std::numeric_limits<double>::quiet_NaN();
      info->shift = std::numeric_limits<double>::quiet_NaN();
      return;
    }
  }
  info->scale = use.scale;
  info->shift = use.shift;
  predictor_->applyAlignment(pred, use);
}

void FramePipeline::checkPose(const DepthPrediction& pred, const CameraPose& prior, double stamp_s, FrameResult* r) {
  // A metric model's own output (before any floor alignment) says the height; an aligned relative
  // output has its floor at the prior's height by construction, so only its angles can disagree.
  const ModelContract& c = predictor_->contract();
  const bool metric = !c.isRelative();
  FloorObservationOptions o = config_.floor_observation;
  o.min_depth_m = c.depth_min_m;
  o.max_depth_m = c.depth_max_m;
  const cv::Mat& depth = metric ? pred.model_raw : pred.model_depth;
  r->floor_observation = observeFloor(depth, pred.model_intrinsics, prior, o);
  pose_check_->add(stamp_s, prior, r->floor_observation, metric);
  r->pose_check = pose_check_->report();
  r->pose_check_active = true;
}

bool FramePipeline::usesPose() const { return predictor_->needsPose(); }

bool FramePipeline::needsTf() const { return needsPrior() && pose_->needsTf(); }

ImuAddResult FramePipeline::addImu(const ImuMeasurement& sample, const std::string& imu_frame) {
  return pose_->addImu(sample, imu_frame);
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

// ---- the frame -----------------------------------------------------------------------------------

PoseTunables PoseTunables::of(const PosePolicy& policy) {
  PoseTunables t;
  t.fixed = policy.fixed;
  t.on_stale = policy.on_stale;
  t.max_pose_age_s = policy.max_pose_age_s;
  return t;
}

void FramePipeline::setPoseTunables(const PoseTunables& t) {
  std::lock_guard<std::mutex> lock(tunables_mutex_);
  // Checked as the whole policy would be, so the rules stay in PosePolicy::validate().
  PosePolicy check = config_.pose;
  check.fixed = t.fixed;
  check.on_stale = t.on_stale;
  check.max_pose_age_s = t.max_pose_age_s;
  check.validate();
  tunables_ = t;
  tunables_pending_ = true;
}

void FramePipeline::setAlignSmoothing(double smoothing_s) {
  if (!(std::isfinite(smoothing_s) && smoothing_s >= 0)) {
    throw InputError("align_smoothing_s must be >= 0 s (0: no smoothing), got " + std::to_string(smoothing_s));
  }
  std::lock_guard<std::mutex> lock(tunables_mutex_);
  align_smoothing_pending_ = smoothing_s;
}

void FramePipeline::setAlign(const std::string& align) {
  const bool relative = predictor_->contract().isRelative();
  bool on = false;
  if (align == "floor") on = true;
  else if (align == "auto" || align.empty()) on = relative;
  else if (align == "none") {
    if (relative) {
      throw InputError("align none: model '" + config_.model_path + "' outputs " +
                       depthOutputKindName(predictor_->contract().output_kind) + " and needs the floor alignment");
    }
  } else {
    throw InputError("align '" + align + "' is not one of auto, none, floor");
  }
  if (on && !needsPrior()) {
    throw InputError("align floor needs the pose prior, which this RGB-only model was started without; set align "
                     "floor at start (parameter align)");
  }
  std::lock_guard<std::mutex> lock(tunables_mutex_);
  align_pending_ = align.empty() ? "auto" : align;
}

std::string FramePipeline::align() const {
  std::lock_guard<std::mutex> lock(tunables_mutex_);
  return align_pending_.empty() ? config_.align : align_pending_;
}

double FramePipeline::alignSmoothing() const {
  std::lock_guard<std::mutex> lock(tunables_mutex_);
  return align_smoothing_pending_ >= 0 ? align_smoothing_pending_ : config_.align_smoothing_s;
}

void FramePipeline::setMinConfidence(double min_confidence) {
  if (!(std::isfinite(min_confidence) && min_confidence >= 0 && min_confidence <= 1)) {
    throw InputError("min_confidence must be in [0, 1] (0: off), got " + std::to_string(min_confidence));
  }
  min_confidence_ = min_confidence;
}

void FramePipeline::addConfidence(const FrameInput& in, const DepthPrediction& pred, const CameraPose* prior,
                                  const DepthAlignment* alignment, FrameResult* r) {
  const auto t0 = Clock::now();
  const ModelContract& c = predictor_->contract();
  DepthConfidenceOptions o = config_.confidence;
  o.min_depth_m = c.depth_min_m;
  o.max_depth_m = c.depth_max_m;
  cv::Mat flipped;
  if (config_.confidence_flip) {
    // The same prediction of the mirrored view (intrinsics and roll mirrored, CONVENTIONS.md), with
    // the same alignment, mirrored back at model size (exact where the centre crop is symmetric, else
    // off by at most one source pixel).
    cv::Mat rgb;
    cv::flip(in.rgb, rgb, 1);
    CameraPose fp;
    if (prior != nullptr) fp = flippedPose(*prior);
    DepthPrediction p = predictor_->predict(rgb, in.intrinsics.flippedHorizontally(), usesPose() ? &fp : nullptr,
                                            OutputResolution::kModel);
    if (alignment != nullptr) predictor_->applyAlignment(&p, *alignment);
    cv::flip(p.model_depth, flipped, 1);
  }
  // At the model's size, where the network's edges are a pixel wide and a frame costs the same
  // whatever the camera's resolution; then resized like the depth (bilinear, 0 outside the crop and
  // wherever the published depth is invalid).
  const cv::Mat model_conf = depthConfidence(pred.model_depth, pred.model_intrinsics, prior, flipped, o);
  if (model_conf.size() == r->depth.size()) {
    r->confidence = model_conf;
  } else {
    r->confidence = depthToSource(model_conf, pred.geometry);
    for (int v = 0; v < r->confidence.rows; ++v) {
      float* cf = r->confidence.ptr<float>(v);
      const float* d = r->depth.ptr<float>(v);
      for (int u = 0; u < r->confidence.cols; ++u)
        if (!(std::isfinite(cf[u]) && std::isfinite(d[u]))) cf[u] = 0.0f;
    }
  }
  r->confidence_blanked = blankLowConfidence(&r->depth, r->confidence, min_confidence_.load());
  r->confidence_ms = msSince(t0);
}

PoseTunables FramePipeline::poseTunables() const {
  std::lock_guard<std::mutex> lock(tunables_mutex_);
  return tunables_pending_ ? tunables_ : PoseTunables::of(config_.pose);
}

FrameResult FramePipeline::process(const FrameInput& in, const TfLookup* tf, bool want_cpp_map,
                                   bool want_confidence) {
  {
    // Only this thread writes config_.pose; setPoseTunables() hands its values over here.
    std::lock_guard<std::mutex> lock(tunables_mutex_);
    if (tunables_pending_) {
      config_.pose.fixed = tunables_.fixed;
      config_.pose.on_stale = tunables_.on_stale;
      config_.pose.max_pose_age_s = tunables_.max_pose_age_s;
      pose_->setTunables(tunables_);
      tunables_pending_ = false;
      if (pose_check_) pose_check_->reset();  // the window must not mix two priors
    }
    if (!align_pending_.empty()) {
      const bool on = align_pending_ == "floor" || (align_pending_ == "auto" && predictor_->contract().isRelative());
      if (on && !aligning_) align_filter_->reset();  // start from this frame's fit
      aligning_ = on;
      config_.align = align_pending_;
      align_pending_.clear();
    }
    if (align_smoothing_pending_ >= 0) {
      config_.align_smoothing_s = align_smoothing_pending_;
      align_filter_->setSmoothing(align_smoothing_pending_);
      align_smoothing_pending_ = -1.0;
    }
  }
  FrameResult r;
  if (last_width_ != 0 && (in.intrinsics.width != last_width_ || in.intrinsics.height != last_height_)) {
    r.size_changed = true;  // the predictor's and our encoder caches key on the intrinsics
  }
  last_width_ = in.intrinsics.width;
  last_height_ = in.intrinsics.height;

  CameraPose pose;
  if (needsPrior()) {
    PoseStep step = pose_->estimate(in, tf);
    r.issue = step.issue;
    r.pose_ms = step.pose_ms;
    r.pose_status = step.status;
    r.prior = step.prior;
    if (step.outcome != FrameOutcome::kDepth) {
      r.outcome = step.outcome;
      return r;
    }
    pose = step.pose;
  } else {
    r.prior.source = PriorSource::kNone;
    r.prior.height_source = PriorSource::kNone;
    r.pose_status = "not needed (RGB-only model, no alignment)";
  }

  const auto t_predict = Clock::now();
  DepthPrediction pred =
      predictor_->predict(in.rgb, in.intrinsics, usesPose() ? &pose : nullptr, config_.output_resolution);
  const bool metric_check = pose_check_ && needsPrior() && !predictor_->contract().isRelative();
  if (metric_check) checkPose(pred, pose, in.stamp.toSec(), &r);  // on the unaligned metric output
  if (aligning_) alignToPrior(&pred, pose, in.stamp.toSec(), &r.align);
  if (pose_check_ && needsPrior() && !metric_check) checkPose(pred, pose, in.stamp.toSec(), &r);
  r.predict_ms = msSince(t_predict);
  r.depth = pred.depth;
  r.intrinsics = pred.intrinsics;
  r.model_raw = pred.model_raw;
  r.geometry = pred.geometry;
  r.prior.outside_room = pred.pose_outside_room;
  r.outcome = FrameOutcome::kDepth;
  if (want_confidence || min_confidence_.load() > 0) {
    const DepthAlignment used{r.align.scale, r.align.shift};
    const bool aligned = aligning_ && std::isfinite(used.scale) && std::isfinite(used.shift);
    addConfidence(in, pred, needsPrior() ? &pose : nullptr, aligned ? &used : nullptr, &r);
  }

  if (want_cpp_map && usesPose()) {
    const auto t_cpp = Clock::now();
    const CameraIntrinsics& k = r.intrinsics;
    if (!cpp_encoder_ || cpp_encoder_->intrinsics().width != k.width || cpp_encoder_->intrinsics().height != k.height ||
        cpp_encoder_->intrinsics().fx != k.fx || cpp_encoder_->intrinsics().fy != k.fy ||
        cpp_encoder_->intrinsics().cx != k.cx || cpp_encoder_->intrinsics().cy != k.cy) {
      CppEncoderOptions o;
      // The published map is the CPP itself: CPP-Clip for clip models, the atan map otherwise.
      o.variant = predictor_->contract().pose_encoding == PoseEncoding::kClip ? CppVariant::kClip : CppVariant::kAtan;
      o.ceiling_m = ceiling_m_;
      o.clip_tau_m = predictor_->contract().clip_tau_m;
      cpp_encoder_.reset(new CppEncoder(k, o));
    }
    r.cpp_map = cpp_encoder_->encode(pose).planes[0];
    r.cpp_ms = msSince(t_cpp);
  }
  return r;
}

}  // namespace pose_aware_depth
