// DepthNodelet's diagnostics: the timer that forces an update and the status it reports (model,
// subscriptions, pose, rates, timings, input problems).
#include "pose_aware_depth/ros/depth_nodelet.h"

#include <diagnostic_msgs/DiagnosticStatus.h>

#include "pose_aware_depth/inference/model_contract.h"
#include "pose_aware_depth/ros/problem_causes.h"

namespace pose_aware_depth {

void DepthNodelet::diagnosticsTimerCb(const ros::WallTimerEvent&) { updater_->force_update(); }

void DepthNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  using diagnostic_msgs::DiagnosticStatus;
  Stats s;
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    s = stats_;
  }
  const LatestSlot<Frame>::Counters slot = slot_.counters();
  std::string subscribe_error;
  {
    std::lock_guard<std::mutex> lock(connect_mutex_);
    subscribe_error = subscribe_error_;
  }
  const ros::WallTime now = ros::WallTime::now();
  const double dt = std::max(1e-6, (now - rate_time_).toSec());
  const double in_rate = (s.received - rate_received_) / dt;
  const double out_rate = (s.published - rate_published_) / dt;
  const std::uint64_t timed = s.timed - rate_timed_;
  const double predict_ms = timed ? (s.predict_ms_sum - rate_predict_sum_) / timed : 0.0;
  const double overhead_ms = timed ? (s.overhead_ms_sum - rate_overhead_sum_) / timed : 0.0;
  const double latency_ms = timed ? (s.latency_ms_sum - rate_latency_sum_) / timed : 0.0;
  rate_time_ = now;
  rate_received_ = s.received;
  rate_published_ = s.published;
  rate_timed_ = s.timed;
  rate_predict_sum_ = s.predict_ms_sum;
  rate_overhead_sum_ = s.overhead_ms_sum;
  rate_latency_sum_ = s.latency_ms_sum;
  // The causes of this interval: every warned problem by kind, and the frames skipped as stale or
  // waiting for a pose; the most frequent one names the problem in the summary.
  std::map<std::string, std::uint64_t> problems = s.input_problems;
  problems["pose_stale"] = s.skipped_stale;
  problems["waiting_for_pose"] = s.frames_waiting;
  std::map<std::string, std::string> last = s.last_problem;
  last["pose_stale"] = last["waiting_for_pose"] = s.pose_status;
  const DominantCause cause = dominantCause(problems, rate_problems_, last);
  rate_problems_ = problems;

  if (!pipeline_) {
    stat.summary(DiagnosticStatus::ERROR, "model not loaded: " + init_error_);
  } else if (!subscribe_error.empty()) {
    stat.summary(DiagnosticStatus::ERROR, subscribe_error);
  } else if (!subscribed_) {
    stat.summary(DiagnosticStatus::OK, "idle: no output subscribers, inputs not subscribed");
  } else if (s.received == 0) {
    stat.summary(DiagnosticStatus::WARN, "no frames received on " + (compressed_input_ ? compressed_topic_ : image_topic_) +
                                             " + " + info_topic_);
  } else if ((s.published == 0 || out_rate == 0.0) && !cause.cause.empty() && cause.cause != "waiting for pose") {
    stat.summary(DiagnosticStatus::WARN, "no depth published recently: " + cause.text());
  } else if (s.waiting_for_pose) {
    stat.summary(DiagnosticStatus::WARN, "waiting for pose: " + s.pose_status);
  } else if (s.published == 0 || out_rate == 0.0) {
    stat.summary(DiagnosticStatus::WARN, "no depth published recently: " + s.pose_status);
  } else if (s.pose_check_active && s.pose_check.ready && !s.pose_check.ok) {
    stat.summary(DiagnosticStatus::WARN, "pose prior disagrees with the image: " + s.pose_check.text);
  } else {
    stat.summary(DiagnosticStatus::OK, "publishing depth");
  }
  stat.add("model_path", config_.model_path);
  stat.add("model_loaded", pipeline_ ? "true" : "false");
  if (!pipeline_) stat.add("model_error", init_error_);
  if (pipeline_) {
    const ModelContract& c = pipeline_->predictor().contract();
    stat.add("model_encoding", poseEncodingName(c.pose_encoding));
    stat.addf("model_input", "%dx%d", c.input_width, c.input_height);
    stat.add("ceiling_m", pipeline_->ceiling());
  }
  stat.add("pose_source", pipeline_ && !pipeline_->needsPrior() ? "none (RGB-only model)"
                                                                : poseSourceName(config_.pose.source));
  if (pipeline_ && pipeline_->aligning()) {
    stat.add("align", pipeline_->align());
    stat.add("align_smoothing_s", pipeline_->alignSmoothing());
    stat.add("align_pooling", pipeline_->config().align_pooling);
    stat.add("align_fit", s.align.fit);
    if (!s.align.floor_scale.empty()) stat.add("align_floor_scale", s.align.floor_scale);
    if (pipeline_->align() == "floor_scale") {
      stat.add("floor_scale_min_support", pipeline_->floorScaleMinSupport());
    }
    stat.add("align_scale", s.align.scale);
    stat.add("align_shift", s.align.shift);
    stat.add("align_frame_scale", s.align.frame_scale);
    stat.add("align_support_px", s.align.support);
    stat.add("align_residual_m", s.align.residual_m);
    stat.add("align_frames_refused", s.align_refused);
    stat.add("align_frames_held", s.align_held);
    if (!s.align.fitted && !s.align.reason.empty()) stat.add("align_last_refusal", s.align.reason);
  }
  if (pipeline_) {
    stat.add("min_confidence", pipeline_->minConfidence());
    stat.add("confidence_flip", config_.confidence_flip ? "true (second forward per frame)" : "false");
    stat.add("confidence_front_scale", config_.confidence.front_scale);
    stat.add("confidence_align_support", config_.confidence.align_support_full);
    stat.add("confidence_edge_scale", config_.confidence.edge_scale);
    stat.add("confidence_published", s.confidence_published);
    stat.add("confidence_blanked_px", s.confidence_blanked_px);
    stat.add("confidence_ms", s.confidence_ms_last);
  }
  if (s.pose_check_active) {
    const PoseCheckReport& pc = s.pose_check;
    stat.add("pose_check", !pc.ready ? "collecting" : (pc.ok ? "ok" : "WARN"));
    stat.add("pose_check_text", pc.text);
    stat.add("pose_check_pitch_offset_deg", pc.pitch_offset_deg);
    stat.add("pose_check_roll_offset_deg", pc.roll_offset_deg);
    stat.add("pose_check_prior_height_m", pc.prior_height_m);
    stat.add("pose_check_image_height_m", pc.image_height_m);
    stat.add("pose_check_support_px", pc.support);
    stat.add("pose_check_window_frames", pc.frames);
    stat.add("pose_check_warn_frames", s.pose_check_warn_frames);
  }
  stat.add("height_source", heightSourceName(config_.pose.height_source));
  stat.add("pose_status", s.pose_status);
  stat.add("pose_age_s", s.pose_age_s);
  stat.add("inputs_subscribed", subscribed_ ? "true" : "false");
  stat.add("input_transport", compressed_input_ ? "compressed (decoded by this node)" : "image_transport");
  stat.add("max_output_rate_hz", max_output_rate_.load());
  stat.add("input_rate_hz", in_rate);
  stat.add("output_rate_hz", out_rate);
  stat.add("inference_latency_ms", predict_ms);
  stat.add("overhead_ms", overhead_ms);
  stat.add("callback_to_publish_ms", latency_ms);
  stat.add("frames_received", s.received);
  stat.add("frames_processed", s.processed);
  stat.add("frames_published", s.published);
  stat.add("frames_dropped", slot.dropped);
  stat.add("frames_waiting_for_pose", s.frames_waiting);
  stat.add("frames_skipped_stale", s.skipped_stale);
  stat.add("frames_with_stale_pose", s.stale_used);
  stat.add("processing_errors", s.errors);
  stat.add("slot_max_held", slot.max_held);
  stat.add("size_changes", s.size_changes);
  stat.add("imu_received", s.imu_received);
  stat.add("imu_rejected", s.imu_rejected);
  std::uint64_t problems_total = 0;
  for (const auto& kv : s.input_problems) {
    stat.add("input_problem." + kv.first, kv.second);
    problems_total += kv.second;
  }
  stat.add("input_problems", problems_total);
  stat.add("dominant_problem", cause.cause.empty() ? std::string("none") : cause.text());
  outputs_.diagnose(stat, pipeline_ && pipeline_->usesPose());
}

}  // namespace pose_aware_depth
