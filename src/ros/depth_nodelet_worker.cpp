// DepthNodelet's worker thread: taking the latest frame from the callbacks' slot at max_output_rate
// (workerLoop) and running it through the pipeline to the published outputs (processFrame).
#include "pose_aware_depth/ros/depth_nodelet.h"

#include <chrono>

#include "pose_aware_depth/PoseCheck.h"
#include "pose_aware_depth/PosePrior.h"
#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {

namespace {
using SteadyClock = std::chrono::steady_clock;
}  // namespace

void DepthNodelet::workerLoop() {
  // LibTorch applies the thread count per calling thread on first use: set it here as well.
  setTorchThreads(num_threads_);
  bool started_one = false;
  SteadyClock::time_point last_start;
  while (!stop_) {
    // Rate limit: wait until 1 / max_output_rate after the previous frame's start, then take the
    // newest frame (the slot replaces older ones meanwhile). Short sleeps keep stop_ and a changed
    // rate noticed.
    const double rate = max_output_rate_;
    if (rate > 0.0 && started_one) {
      const auto next = last_start + std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(1.0 / rate));
      const auto wait = next - SteadyClock::now();
      if (wait > SteadyClock::duration::zero()) {
        std::this_thread::sleep_for(std::min<SteadyClock::duration>(wait, std::chrono::milliseconds(100)));
        continue;
      }
    }
    Frame f;
    if (!slot_.take(&f, std::chrono::milliseconds(100))) continue;
    started_one = true;
    last_start = SteadyClock::now();
    try {
      processFrame(f);
    } catch (const std::exception& e) {
      {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.errors;
      }
      warnInput("processing_error", image_topic_, std::string("frame not processed: ") + e.what(),
                "check the input (see the message)");
    }
  }
}

void DepthNodelet::processFrame(const Frame& f) {
  const auto t0 = SteadyClock::now();
  const std_msgs::Header& header = f.compressed ? f.compressed->header : f.image->header;
  FrameInput in;
  if (f.compressed) {
    const ros_conv::InputProblem dec = ros_conv::rgbFromCompressed(*f.compressed, &in.rgb);
    if (!dec.ok()) {
      warnInput("bad_compressed_image", compressed_topic_, dec.what, dec.fix);
      return;
    }
  } else {
    const ros_conv::InputProblem enc = ros_conv::rgbFromImage(f.image, &in.rgb);
    if (!enc.ok()) {
      warnInput("bad_image", image_topic_, enc.what, enc.fix);
      return;
    }
  }
  const int width = f.compressed ? in.rgb.cols : static_cast<int>(f.image->width);
  const int height = f.compressed ? in.rgb.rows : static_cast<int>(f.image->height);
  const ros_conv::CameraInfoResult ci = ros_conv::intrinsicsFromCameraInfo(*f.info, width, height);
  if (!ci.problem.ok()) {
    const bool size = ci.problem.what.find("size") != std::string::npos;
    warnInput(size ? "camera_info_size" : "bad_camera_info", info_topic_, ci.problem.what, ci.problem.fix);
    return;
  }
  if (ci.distortion_nonzero) {
    warnInput("distortion", info_topic_,
              "camera_info has non-zero distortion D: this node needs rectified images and uses the " +
                  std::string(ci.used_projection ? "P" : "K") + " intrinsics",
              "feed image_proc's rectified image (image_rect_color) with its camera_info; if the image is "
              "already rectified, this warning can be ignored");
  }
  in.intrinsics = ci.intrinsics;
  in.stamp = header.stamp;
  in.frame_id = ros_conv::tfFrameId(header.frame_id);
  if (in.frame_id.empty() && pipeline_->needsTf()) {
    warnInput("empty_frame_id", image_topic_, "image header has an empty frame_id, so tf cannot place the camera",
              "set the camera driver's frame_id to its optical frame (REP 103, e.g. camera_color_optical_frame)");
    return;
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (stats_.last_width != 0 && (stats_.last_width != in.intrinsics.width || stats_.last_height != in.intrinsics.height)) {
      ++stats_.size_changes;
      NODELET_INFO_STREAM(image_topic_ << ": image size changed from " << stats_.last_width << "x" << stats_.last_height
                          << " to " << in.intrinsics.width << "x" << in.intrinsics.height << "; caches rebuilt");
    }
    stats_.last_width = in.intrinsics.width;
    stats_.last_height = in.intrinsics.height;
  }

  const bool want_cpp = pub_cpp_ && pub_cpp_.getNumSubscribers() > 0;
  const bool want_confidence = pub_confidence_.getNumSubscribers() > 0;
  const FrameResult r = pipeline_->process(in, tf_lookup_.get(), want_cpp, want_confidence);
  if (!r.issue.empty()) {
    const bool imu = r.issue.kind.compare(0, 4, "imu_") == 0;
    warnInput(r.issue.kind, imu ? imu_topic_ : std::string("/tf"), r.issue.what, r.issue.fix);
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.processed;
    stats_.pose_status = r.pose_status;
    stats_.pose_age_s = r.prior.age_s;
    stats_.waiting_for_pose = r.outcome == FrameOutcome::kWaitingForPose;
    if (r.outcome == FrameOutcome::kWaitingForPose) ++stats_.frames_waiting;
    if (r.outcome == FrameOutcome::kSkippedStale) ++stats_.skipped_stale;
    if (r.outcome == FrameOutcome::kDepth && r.prior.stale) ++stats_.stale_used;
    if (r.align.active) {
      stats_.align = r.align;
      if (!r.align.fitted) ++stats_.align_refused;
      if (r.align.held) ++stats_.align_held;
    }
    if (r.pose_check_active) {
      stats_.pose_check_active = true;
      stats_.pose_check = r.pose_check;
      if (r.pose_check.ready && !r.pose_check.ok) ++stats_.pose_check_warn_frames;
    }
    if (!r.confidence.empty()) {
      if (want_confidence) ++stats_.confidence_published;
      stats_.confidence_blanked_px += static_cast<std::uint64_t>(r.confidence_blanked);
      stats_.confidence_ms_last = r.confidence_ms;
    }
  }
  if (r.align.active && !r.align.fitted) {
    warnInput("align_refused", image_topic_,
              "floor alignment refused" + std::string(r.align.held ? " (recent alignment reused)" : " (depth published as NaN)") +
                  ": " + r.align.reason,
              "point the camera so that it sees some floor, and check the pose prior (pitch, roll, height)");
  }
  if (r.outcome != FrameOutcome::kDepth) return;

  pub_depth_.publish(ros_conv::depthToMsg(r.depth, header), ros_conv::cameraInfoFor(r.intrinsics, header));
  if (pub_prior_.getNumSubscribers() > 0) {
    pub_prior_.publish(ros_conv::posePriorToMsg(r.prior, header));
  }
  if (want_cpp && !r.cpp_map.empty()) pub_cpp_.publish(ros_conv::depthToMsg(r.cpp_map, header));
  if (want_confidence && !r.confidence.empty()) pub_confidence_.publish(ros_conv::depthToMsg(r.confidence, header));
  if (r.pose_check_active) {
    const PoseCheckReport& pc = r.pose_check;
    PoseCheck m;
    m.header = header;
    m.ready = pc.ready;
    m.ok = pc.ok;
    m.height_checked = pc.height_checked;
    m.prior_height = pc.prior_height_m;
    m.image_height = pc.image_height_m;
    m.pitch_offset_deg = pc.pitch_offset_deg;
    m.roll_offset_deg = pc.roll_offset_deg;
    m.support = pc.support;
    m.window_frames = pc.frames;
    m.observed_frames = pc.frames_observed;
    m.text = pc.text;
    pub_pose_check_.publish(m);
  }
  outputs_.publish(f.image, in, r, header);

  const double total_ms = std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.published;
  ++stats_.timed;
  stats_.predict_ms_sum += r.predict_ms;
  stats_.last_predict_ms = r.predict_ms;
  stats_.overhead_ms_sum += total_ms - r.predict_ms - r.pose_ms;
  stats_.latency_ms_sum += (ros::WallTime::now() - f.received).toSec() * 1e3;
}

}  // namespace pose_aware_depth
