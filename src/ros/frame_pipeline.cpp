// FramePipeline: one camera frame from image + intrinsics + pose to depth (and its confidence and CPP
// map), as the nodelet and the offline tools run it; construction, alignment, the frame's runtime
// settings. The pose it takes comes from FramePoseSource (frame_pose_source.cpp).
#include "pose_aware_depth/ros/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/flip_augmentation.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/inference/pose_regressor.h"

#include "frame_pipeline_internal.h"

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

using frame_pipeline_internal::Clock;
using frame_pipeline_internal::msSince;
using frame_pipeline_internal::stripSlash;

// ---- construction --------------------------------------------------------------------------------

FramePipeline::FramePipeline(const FramePipelineConfig& config) : config_(config) {
  config_.pose.gravity_frame = stripSlash(config_.pose.gravity_frame);
  config_.pose.floor_frame = stripSlash(config_.pose.floor_frame);
  config_.pose.validate();
  predictor_.reset(new DepthPredictor(config_.model_path, config_.ceiling_m, config_.device));
  ceiling_m_ = predictor_->ceiling();
  ceiling_override_ = usesPose() && ceiling_m_ != predictor_->contract().ceiling_m;
  aligning_ = alignOn(config_.align, true);
  floor_scale_ = config_.align == "floor_scale";
  if (!std::isfinite(config_.align_smoothing_s) || config_.align_smoothing_s < 0) {
    throw InputError("align_smoothing_s must be >= 0 s (0: no smoothing), got " +
                     std::to_string(config_.align_smoothing_s));
  }
  setFloorScaleMinSupport(config_.floor_scale_guard.min_support_fraction);
  prior_at_start_ = aligning_;
  align_filter_.reset(
      new AlignmentFilter(config_.align_smoothing_s, 5.0, parseAlignmentPooling(config_.align_pooling)));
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

bool FramePipeline::alignOn(const std::string& align, bool at_start) const {
  const ModelContract& c = predictor_->contract();
  const std::string kind = depthOutputKindName(c.output_kind);
  if (align == "floor") return true;
  if (align == "auto" || align.empty()) return c.isRelative();
  if (align == "floor_scale") {
    if (c.isRelative()) {
      throw InputError("align floor_scale corrects the scale of metric_depth models only; model '" +
                       config_.model_path + "' outputs " + kind +
                       ": use align auto or floor (relative_depth, relative_inverse_depth)");
    }
    return true;
  }
  if (align == "none") {
    if (c.isRelative() && !(at_start && config_.allow_unaligned_relative)) {
      throw InputError("model '" + config_.model_path + "' outputs " + kind +
                       " (no metric scale): align none cannot give metres; use align auto or floor with a pose "
                       "source (imu, tf, fixed or predicted) for its floor prior");
    }
    return false;
  }
  throw InputError("align '" + align + "' is not one of auto, none, floor, floor_scale");
}

void FramePipeline::alignToPrior(DepthPrediction* pred, const CameraPose& prior, double stamp_s,
                                 FrameAlignmentInfo* info) {
  const ModelContract& c = predictor_->contract();
  FloorAlignmentOptions o;
  o.min_depth_m = c.depth_min_m;
  o.max_depth_m = c.depth_max_m;
  o.ceiling_height_m = config_.align_ceiling_m;
  o.keep_support_mask = keep_support_mask_;
  FloorAlignmentResult fit = alignToFloor(pred->model_raw, pred->model_intrinsics, prior, c.output_kind, o);
  info->active = true;
  info->support = fit.support;
  info->band_support = fit.band_support;
  info->candidates = fit.candidates;
  info->fit = fit.ok ? "ok" : floorRefusalName(fit.refusal);
  info->support_mask = fit.support_mask;
  // floor_scale: a weak fit is not evidence (the guard), and without recent evidence the frame keeps
  // the model's own scale instead of going NaN.
  bool accepted = fit.ok;
  std::string reason = fit.reason;
  if (floor_scale_) {
    FloorScaleGuard guard = config_.floor_scale_guard;
    guard.min_support_fraction = floor_scale_min_support_.load();
    const FloorScaleDecision d = decideFloorScale(fit, static_cast<int>(pred->model_raw.total()), guard);
    info->floor_scale = floorScaleVerdictName(d.verdict);
    accepted = d.applied;
    reason = d.reason;
  }
  DepthAlignment use;
  if (accepted) {
    info->fitted = true;
    info->frame_scale = fit.alignment.scale;
    info->residual_m = fit.residual_m;
    use = align_filter_->update(fit.alignment, stamp_s, std::max(1, fit.support));
  } else {
    info->reason = reason;
    // A refused frame may borrow a recent pooled alignment (the scene cannot have changed much in a
    // time constant); otherwise it has no scale it can stand behind and is published as NaN (floor), or
    // keeps the model's own scale (floor_scale).
    const double hold_s = std::max(0.5, 2.0 * config_.align_smoothing_s);
    const double age = stamp_s - align_filter_->lastStamp();
    if (align_filter_->initialised() && age >= 0 && age <= hold_s) {
      info->held = true;
      use = align_filter_->current();
    } else if (!floor_scale_) {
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
  const bool on = alignOn(align, false);
  if (on && !needsPrior()) {
    throw InputError("align " + align + " needs the pose prior, which this RGB-only model was started without; set "
                     "align at start (parameter align)");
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

void FramePipeline::setFloorScaleMinSupport(double share) {
  validateFloorScaleMinSupport(share, "floor_scale_min_support");
  floor_scale_min_support_ = share;
}

void FramePipeline::addConfidence(const FrameInput& in, const DepthPrediction& pred, const CameraPose* prior,
                                  const DepthAlignment* alignment, FrameResult* r) {
  const auto t0 = Clock::now();
  const ModelContract& c = predictor_->contract();
  DepthConfidenceOptions o = config_.confidence;
  o.min_depth_m = c.depth_min_m;
  o.max_depth_m = c.depth_max_m;
  // This frame's own floor evidence, also when its fit was refused and the scale is held or the
  // model's own (floor_scale): a borrowed scale is not supported by what this frame sees.
  if (r->align.active && !pred.model_raw.empty()) {
    o.floor_support_fraction = std::min(1.0, static_cast<double>(r->align.support) / pred.model_raw.total());
  }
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
      const bool on = alignOn(align_pending_, false);
      const bool floor_scale = align_pending_ == "floor_scale";
      // Start from this frame's fit: a scale and shift of one mode mean nothing in the other.
      if ((on && !aligning_) || floor_scale != floor_scale_) align_filter_->reset();
      aligning_ = on;
      floor_scale_ = floor_scale;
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
