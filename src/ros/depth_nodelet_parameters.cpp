// DepthNodelet's parameters: reading them at onInit (readParameters) and taking dynamic_reconfigure's
// changes (reconfigureCb).
#include "pose_aware_depth/ros/depth_nodelet.h"

#include <cmath>

#include <ros/package.h>

#include "pose_aware_depth/DepthNodeletConfig.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/floor_scale_guard.h"

namespace pose_aware_depth {

namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

bool DepthNodelet::readParameters(FramePipelineConfig* c) {
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  const std::string share = ros::package::getPath("pose_aware_depth");
  const std::string default_model = (share.empty() ? std::string(".") : share) + "/models/default_cpp_pda.pt";
  pnh.param<std::string>("model_path", c->model_path, default_model);
  pnh.param<std::string>("pose_model_path", c->pose_model_path, "");
  pnh.param<std::string>("device", c->device, "cpu");
  pnh.param("num_threads", num_threads_, 0);

  std::string pose_source, height_source, on_stale, output_resolution;
  pnh.param<std::string>("pose_source", pose_source, "imu");
  pnh.param<std::string>("height_source", height_source, "");
  pnh.param<std::string>("on_stale_pose", on_stale, "skip");
  pnh.param<std::string>("output_resolution", output_resolution, "input");
  pnh.param<std::string>("gravity_frame", c->pose.gravity_frame, "odom");
  pnh.param<std::string>("floor_frame", c->pose.floor_frame, "base_footprint");
  double pitch_deg = 90.0, roll_deg = 0.0, ceiling = 0.0;
  pnh.param("fixed_pitch_deg", pitch_deg, 90.0);
  pnh.param("fixed_roll_deg", roll_deg, 0.0);
  pnh.param("fixed_height_m", c->pose.fixed.height, kDefaultFixedHeightM);
  c->pose.fixed.pitch = pitch_deg * kDeg;
  c->pose.fixed.roll = roll_deg * kDeg;
  pnh.param("ceiling_height", ceiling, 0.0);
  c->ceiling_m = ceiling > 0.0 ? ceiling : std::numeric_limits<double>::quiet_NaN();
  pnh.param<std::string>("align", c->align, "auto");
  pnh.param("align_smoothing_s", c->align_smoothing_s, 1.0);
  pnh.param<std::string>("align_pooling", c->align_pooling, c->align_pooling);
  pnh.param("align_ceiling_height", c->align_ceiling_m, 0.0);
  pnh.param("floor_scale_min_support", c->floor_scale_guard.min_support_fraction,
            c->floor_scale_guard.min_support_fraction);
  pnh.param("min_confidence", c->min_confidence, 0.0);
  pnh.param("confidence_flip", c->confidence_flip, false);
  pnh.param("confidence_front_scale", c->confidence.front_scale, c->confidence.front_scale);
  pnh.param("confidence_edge_scale", c->confidence.edge_scale, c->confidence.edge_scale);
  pnh.param("confidence_align_support", c->confidence.align_support_full, c->confidence.align_support_full);
  pnh.param("pose_check", c->pose_check, false);
  pnh.param("pose_check_window_s", c->pose_check_options.window_s, 1.5);
  pnh.param("pose_check_min_frames", c->pose_check_options.min_frames, 5);
  pnh.param("pose_check_max_height_error_m", c->pose_check_options.max_height_error_m, 0.15);
  pnh.param("pose_check_max_pitch_error_deg", c->pose_check_options.max_pitch_error_deg, 5.0);
  pnh.param("pose_check_max_roll_error_deg", c->pose_check_options.max_roll_error_deg, 5.0);
  pnh.param("max_pose_age", c->pose.max_pose_age_s, 0.2);
  pnh.param("tf_timeout", c->pose.tf_timeout_s, 0.05);
  pnh.param("imu_wait", c->pose.imu_wait_s, 0.05);
  pnh.param("imu_use_orientation", c->pose.imu_use_orientation, true);
  pnh.param("imu_time_constant", c->imu.time_constant_s, 1.5);
  pnh.param("imu_accel_gate_sigma", c->imu.accel_gate_sigma, 0.5);
  pnh.param("imu_gravity", c->imu.gravity, 9.80665);
  pnh.param("imu_history", c->imu.history_s, 5.0);
  pnh.param("imu_max_gap", c->imu.max_gap_s, 0.5);
  pnh.param("publish_cpp_map", publish_cpp_map_, true);
  pnh.param("queue_size", queue_size_, 5);
  pnh.param("imu_queue_size", imu_queue_size_, 400);
  pnh.param("warn_period", warn_period_s_, 5.0);
  double max_rate = 0.0;
  pnh.param("max_output_rate", max_rate, 0.0);
  try {
    if (!(std::isfinite(max_rate) && max_rate >= 0.0)) {
      throw InputError("max_output_rate " + std::to_string(max_rate) + " Hz must be finite and >= 0 (0 = unlimited)");
    }
    max_output_rate_ = max_rate;
    c->pose.source = parsePoseSource(pose_source);
    c->pose.height_source = parseHeightSource(height_source, c->pose.source);
    c->pose.on_stale = parseStalePolicy(on_stale);
    c->output_resolution = parseOutputResolution(output_resolution);
    c->pose.validate();
    c->imu.validate();
    if (!(std::isfinite(c->min_confidence) && c->min_confidence >= 0.0 && c->min_confidence <= 1.0)) {
      throw InputError("min_confidence " + std::to_string(c->min_confidence) + " must be in [0, 1] (0 = off)");
    }
    if (!(std::isfinite(c->confidence.front_scale) && c->confidence.front_scale >= 0.0 &&
          std::isfinite(c->confidence.edge_scale) && c->confidence.edge_scale >= 0.0)) {
      throw InputError("confidence_front_scale and confidence_edge_scale must be >= 0 (0 = that factor off)");
    }
    if (!(std::isfinite(c->confidence.align_support_full) && c->confidence.align_support_full >= 0.0 &&
          c->confidence.align_support_full <= 1.0)) {
      throw InputError("confidence_align_support " + std::to_string(c->confidence.align_support_full) +
                       " must be in [0, 1] (a share of the image; 0 = that factor off)");
    }
    validateFloorScaleMinSupport(c->floor_scale_guard.min_support_fraction, "floor_scale_min_support");
    if (queue_size_ < 1 || imu_queue_size_ < 1) throw InputError("queue_size and imu_queue_size must be >= 1");
    const std::string outputs_problem = outputs_.readParameters(pnh);
    if (!outputs_problem.empty()) throw InputError(outputs_problem);
  } catch (const InputError& e) {
    init_error_ = std::string("parameter error: ") + e.what();
    return false;
  }
  return true;
}

void DepthNodelet::reconfigureCb(DepthNodeletConfig& c, uint32_t /*level*/) {
  const PoseTunables now = pipeline_->poseTunables();
  PoseTunables t = now;
  t.fixed.pitch = c.fixed_pitch_deg * kDeg;
  t.fixed.roll = c.fixed_roll_deg * kDeg;
  t.fixed.height = c.fixed_height_m;
  t.max_pose_age_s = c.max_pose_age;
  bool ok = true;
  try {
    t.on_stale = parseStalePolicy(c.on_stale_pose);
    pipeline_->setPoseTunables(t);
  } catch (const InputError& e) {
    ok = false;
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; the pose parameters keep their values");
  }
  if (!ok) {
    c.fixed_pitch_deg = now.fixed.pitch / kDeg;
    c.fixed_roll_deg = now.fixed.roll / kDeg;
    c.fixed_height_m = now.fixed.height;
    c.on_stale_pose = stalePolicyName(now.on_stale);
    c.max_pose_age = now.max_pose_age_s;
  }
  try {
    pipeline_->setAlign(c.align);
  } catch (const InputError& e) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; align stays " << pipeline_->align());
    c.align = pipeline_->align();
  }
  try {
    pipeline_->setAlignSmoothing(c.align_smoothing_s);
  } catch (const InputError& e) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; align_smoothing_s keeps its value");
    c.align_smoothing_s = pipeline_->alignSmoothing();
  }
  try {
    pipeline_->setMinConfidence(c.min_confidence);
  } catch (const InputError& e) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; min_confidence keeps its value");
    c.min_confidence = pipeline_->minConfidence();
  }
  try {
    pipeline_->setFloorScaleMinSupport(c.floor_scale_min_support);
  } catch (const InputError& e) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << e.what() << "; floor_scale_min_support keeps its value");
    c.floor_scale_min_support = pipeline_->floorScaleMinSupport();
  }
  if (std::isfinite(c.max_output_rate) && c.max_output_rate >= 0.0) {
    max_output_rate_ = c.max_output_rate;
  } else {
    c.max_output_rate = max_output_rate_;
  }
  const std::string view_problem = outputs_.setTunables(c.colorized_min_m, c.colorized_max_m,
                                                       c.obstacle_min_height_m, c.obstacle_max_height_m);
  if (!view_problem.empty()) {
    NODELET_WARN_STREAM("dynamic_reconfigure: " << view_problem << "; the colour range and obstacle band keep their values");
    const DepthOutputsConfig v = outputs_.config();
    c.colorized_min_m = v.colorized_min_m;
    c.colorized_max_m = v.colorized_max_m;
    c.obstacle_min_height_m = v.band.min_height_m;
    c.obstacle_max_height_m = v.band.max_height_m;
  }
  NODELET_INFO_STREAM("parameters: fixed pose " << c.fixed_pitch_deg << " deg, " << c.fixed_roll_deg << " deg, "
                      << c.fixed_height_m << " m; on_stale_pose " << c.on_stale_pose << ", max_pose_age "
                      << c.max_pose_age << " s; max_output_rate " << c.max_output_rate << " Hz"
                      << (c.max_output_rate > 0.0 ? "" : " (unlimited)") << "; align " << c.align
                      << ", align_smoothing_s " << c.align_smoothing_s << " s, floor_scale_min_support "
                      << c.floor_scale_min_support << ", min_confidence " << c.min_confidence);
}

}  // namespace pose_aware_depth
