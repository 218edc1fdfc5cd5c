// padepth bench-nodelet: the DepthNodelet's per-frame cost without the network forward, on a
// rendered frame, without a roscore: slot hand-off, message -> RGB conversion, camera_info checks,
// pose at the stamp (IMU estimator + tf lookup of the mounting, or tf, or fixed), the predictor's
// pre- and post-processing, the CPP map at the published resolution, and the output messages.
// The overhead is the sum of the stages timed one by one; the predictor's own pre- and post-processing
// (crop + resize + RGB scaling + CPP map at the model size, de-normalisation, resize back) is timed by
// running the same core steps (model_input.h) on the same frame, because subtracting a separately
// timed forward from the whole is swamped by the forward's noise.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <vector>

#include <time.h>

#include <opencv2/imgproc.hpp>
#include <ros/serialization.h>
#include <ros/time.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2/buffer_core.h>

#include "cli.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/synth/imu_simulation.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/ros/conversions.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "pose_aware_depth/ros/latest_slot.h"

namespace pose_aware_depth {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

/// CPU time of the calling thread, ms: unlike wall time it does not count the time other processes
/// hold the core (the development machines are shared and loaded).
double threadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Series {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  double median() const {
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    return s.empty() ? 0.0 : s[s.size() / 2];
  }
  double mean() const { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
  double min() const { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }
};

int runBenchNodelet(const std::vector<std::string>& args) {
  cli::ArgParser p("bench-nodelet",
                   "Time the DepthNodelet's per-frame work except the network forward (no roscore needed).");
  p.option("model", "PT", "TorchScript depth model (its forward is timed separately and subtracted)", "", true);
  p.option("width", "W", "input image width, pixels", "640");
  p.option("height", "H", "input image height, pixels", "480");
  p.option("frames", "N", "timed frames", "200");
  p.option("warmup", "N", "untimed frames first", "20");
  p.option("encoding", "ENC", "input encoding: rgb8 (shared, no copy) or bgr8 (converted)", "bgr8");
  p.option("pose-source", "S", "imu (estimator + mounting tf), tf (odom/base_footprint chain) or fixed", "imu");
  p.option("output-resolution", "R", "input or model", "input");
  p.option("threads", "T", "LibTorch threads (0 = cores)", "0");
  p.option("cv-threads", "T", "OpenCV threads for resizes and colour conversion (1 makes the CPU time complete; "
                              "0 = OpenCV's default)", "1");
  p.flag("cpp-map", "also compute the CPP map at the published resolution (as when cpp_map has a subscriber)");
  p.epilog(
      "Reports the per-frame overhead (median and mean ms): every step of the nodelet's worker except the\n"
      "network forward, as the sum of the stages timed one by one, and the stages. Serialisation is shown\n"
      "apart: nodelets in one manager hand messages over without it.\n\n"
      "example:\n"
      "  padepth bench-nodelet --model models/default_cpp_pda.pt --width 640 --height 480 --cpp-map");
  if (!p.parse(args)) return 0;
  const int width = p.integer("width"), height = p.integer("height");
  const int frames = p.integer("frames"), warmup = p.integer("warmup");
  if (width < 8 || height < 8) throw cli::UsageError("--width and --height must be >= 8");
  if (frames < 1 || warmup < 0) throw cli::UsageError("--frames must be >= 1 and --warmup >= 0");
  const std::string encoding = p.str("encoding");
  if (encoding != "rgb8" && encoding != "bgr8") throw cli::UsageError("--encoding must be rgb8 or bgr8");
  const bool cpp = p.on("cpp-map");
  const int threads = setTorchThreads(p.integer("threads"));
  if (p.integer("cv-threads") < 0) throw cli::UsageError("--cv-threads must be >= 0");
  if (p.integer("cv-threads") > 0) cv::setNumThreads(p.integer("cv-threads"));
  ros::Time::init();

  FramePipelineConfig config;
  config.model_path = p.str("model");
  try {
    config.pose.source = parsePoseSource(p.str("pose-source"), "--pose-source");
    config.output_resolution = parseOutputResolution(p.str("output-resolution"), "--output-resolution");
  } catch (const InputError& e) {
    throw cli::UsageError(e.what());
  }
  if (config.pose.source == PoseSourceKind::kPredicted) {
    throw cli::UsageError("--pose-source must be imu, tf or fixed (the regressor's forward is a network forward)");
  }
  // Height from tf with the tf source (two chained lookups), fixed otherwise.
  config.pose.height_source = config.pose.source == PoseSourceKind::kTf ? HeightSourceKind::kTf : HeightSourceKind::kFixed;
  config.pose.imu_wait_s = 0.0;
  config.pose.tf_timeout_s = 0.0;
  FramePipeline pipeline(config);

  // One rendered frame of a walking camera, and its IMU stream.
  const Scene scene = makeScene(7, 3);
  TrajectoryParams tp = trajectoryParamsForPreset("interiornet");
  tp.duration_s = 60.0;
  const Trajectory traj(scene, tp, 7);
  const CameraIntrinsics K = CameraIntrinsics::centred(width, height, 0.9 * width);
  RenderOptions ro;
  ro.threads = 0;
  const RenderedFrame rendered = renderFrame(scene, K, traj.at(1.0).worldFromCamera(), ro);
  ImuParams ip;
  ip.R_cam_imu = cameraFromBodyFrameRotation();
  const std::vector<ImuSample> imu = simulateImu(traj, ip, 3);

  const std::string optical = "camera_color_optical_frame";
  tf2::BufferCore buffer(ros::Duration(100.0));
  Eigen::Isometry3d T_optical_imu = Eigen::Isometry3d::Identity();
  T_optical_imu.linear() = ip.R_cam_imu;
  buffer.setTransform(ros_conv::transformMsg(T_optical_imu, optical, "imu_link", ros::Time(0)), "bench", true);
  const BufferCoreLookup lookup(buffer);
  const ros::Time t0(1000, 0);

  // The messages a camera driver would send (built once; the conversions do not modify them).
  std_msgs::Header h;
  h.frame_id = optical;
  h.stamp = t0;
  sensor_msgs::ImagePtr image(new sensor_msgs::Image);
  {
    cv::Mat m;
    if (encoding == "bgr8") cv::cvtColor(rendered.rgb, m, cv::COLOR_RGB2BGR);
    else m = rendered.rgb;
    image->header = h;
    image->width = width;
    image->height = height;
    image->encoding = encoding;
    image->step = width * 3;
    image->data.assign(m.data, m.data + static_cast<std::size_t>(width) * height * 3);
  }
  sensor_msgs::CameraInfoPtr info = ros_conv::cameraInfoFor(K, h);

  struct Frame {
    sensor_msgs::ImageConstPtr image;
    sensor_msgs::CameraInfoConstPtr info;
  };
  LatestSlot<Frame> slot;
  Series total, forward, convert, pose, predict, prepost, cppmap, messages, serialise, overhead, overhead_cpu;
  ModelInputSpec spec;
  std::size_t next_imu = 0;
  const ModelContract& c = pipeline.predictor().contract();
  std::vector<float> zeros(static_cast<std::size_t>(c.input_channels) * c.input_width * c.input_height, 0.0f);
  std::vector<float> y(static_cast<std::size_t>(c.input_width) * c.input_height);
  spec = c.inputSpec();
  spec.ceiling_m = pipeline.ceiling();
  ModelInputBuilder builder(spec);
  std::vector<float> prepared(builder.floatCount());

  for (int i = 0; i < warmup + frames; ++i) {
    const double t = 1.0 + i / 30.0;
    const ros::Time stamp = t0 + ros::Duration(t);
    image->header.stamp = stamp;
    info->header.stamp = stamp;
    // Untimed: the sensors' own traffic (IMU callbacks and tf arrive on other threads).
    while (next_imu < imu.size() && imu[next_imu].stamp_s <= t + 0.005) {
      ImuMeasurement m;
      m.stamp_s = (t0 + ros::Duration(imu[next_imu].stamp_s)).toSec();
      m.angular_velocity = imu[next_imu].angular_velocity;
      m.linear_acceleration = imu[next_imu].linear_acceleration;
      pipeline.addImu(m, "imu_link");
      ++next_imu;
    }
    if (config.pose.source == PoseSourceKind::kTf) {
      const TrajectoryState s = traj.at(t);
      Eigen::Isometry3d T_odom_base = Eigen::Isometry3d::Identity();
      T_odom_base.translation() = Eigen::Vector3d(s.position.x(), s.position.y(), 0.0);
      buffer.setTransform(ros_conv::transformMsg(T_odom_base, "odom", "base_footprint", stamp), "bench", false);
      buffer.setTransform(ros_conv::transformMsg(T_odom_base.inverse() * s.worldFromCamera(), "base_footprint", optical, stamp), "bench",
                          false);
    }
    const bool timed = i >= warmup;

    const auto a = Clock::now();
    const double cpu_a = threadCpuMs();
    slot.put(Frame{image, info});
    Frame f;
    slot.take(&f, std::chrono::milliseconds(0));
    FrameInput in;
    const ros_conv::InputProblem prob = ros_conv::rgbFromImage(f.image, &in.rgb);
    const ros_conv::CameraInfoResult ci = ros_conv::intrinsicsFromCameraInfo(*f.info, width, height);
    if (!prob.ok() || !ci.problem.ok()) throw InputError("bench input rejected: " + prob.what + ci.problem.what);
    in.intrinsics = ci.intrinsics;
    in.stamp = f.image->header.stamp;
    in.frame_id = f.image->header.frame_id;
    const double convert_ms = msSince(a);
    const double convert_cpu = threadCpuMs() - cpu_a;
    const auto pr = Clock::now();
    const FrameResult r = pipeline.process(in, &lookup, cpp);
    const double process_ms = msSince(pr);
    if (r.outcome != FrameOutcome::kDepth) throw InputError("bench frame produced no depth: " + r.pose_status);
    const auto b = Clock::now();
    const double cpu_b = threadCpuMs();
    const sensor_msgs::ImagePtr depth = ros_conv::depthToMsg(r.depth, f.image->header);
    const sensor_msgs::CameraInfoPtr dinfo = ros_conv::cameraInfoFor(r.intrinsics, f.image->header);
    const PosePrior prior = ros_conv::posePriorToMsg(r.prior, f.image->header);
    sensor_msgs::ImagePtr cppmsg;
    if (cpp) cppmsg = ros_conv::depthToMsg(r.cpp_map, f.image->header);
    const double messages_ms = msSince(b);
    const double messages_cpu = threadCpuMs() - cpu_b;
    const double total_ms = msSince(a);

    // The predictor's steps around its forward, on the same frame and pose (DepthPredictor::predict:
    // ModelInputBuilder::build, forward, de-normalise, depthToSource for the input resolution).
    const CameraPose used{r.prior.pitch, r.prior.roll, r.prior.height};
    const auto pp = Clock::now();
    const double cpu_pp = threadCpuMs();
    builder.build(in.rgb, in.intrinsics, c.usesPose() ? &used : nullptr, prepared.data());
    cv::Mat model_depth(c.input_height, c.input_width, CV_32FC1);
    c.denormalise(y.data(), y.size(), model_depth.ptr<float>());  // the contract's range and normalisation
    if (config.output_resolution == OutputResolution::kInput) {
      const cv::Mat back = depthToSource(model_depth, builder.geometry());
      (void)back;
    }
    const double prepost_ms = msSince(pp);
    const double prepost_cpu = threadCpuMs() - cpu_pp;

    // Alone: the forward on prepared input, and serialising the depth image (other processes only).
    const auto fw = Clock::now();
    pipeline.predictor().forwardNormalised(zeros.data(), 1, y.data());
    const double forward_ms = msSince(fw);
    const auto se = Clock::now();
    const ros::SerializedMessage ser = ros::serialization::serializeMessage(*depth);
    const double serialise_ms = msSince(se);
    (void)ser;
    (void)prior;
    (void)dinfo;
    if (!timed) continue;
    total.add(total_ms);
    forward.add(forward_ms);
    convert.add(convert_ms);
    pose.add(r.pose_ms);
    predict.add(r.predict_ms);
    prepost.add(prepost_ms);
    cppmap.add(r.cpp_ms);
    messages.add(messages_ms);
    serialise.add(serialise_ms);
    // Everything but the forward: conversion, the pipeline outside the predictor (pose, CPP map),
    // the predictor's pre/post, the output messages.
    overhead.add(convert_ms + (process_ms - r.predict_ms) + prepost_ms + messages_ms);
    // CPU-time version; the pose and CPP stages are short and counted at their wall time.
    overhead_cpu.add(convert_cpu + (process_ms - r.predict_ms) + prepost_cpu + messages_cpu);
  }
  char line[512];
  std::cout << "bench-nodelet: " << width << "x" << height << " " << encoding << " input, model '" << config.model_path
            << "' (" << c.input_width << "x" << c.input_height << " " << poseEncodingName(c.pose_encoding)
            << "), pose_source " << poseSourceName(config.pose.source) << ", output "
            << (config.output_resolution == OutputResolution::kInput ? "input" : "model") << " resolution, cpp_map "
            << (cpp ? "on" : "off") << ", " << threads << " LibTorch thread(s), " << frames << " frames\n";
  std::snprintf(line, sizeof line,
                "  overhead per frame, everything but the forward: median %.3f ms, min %.3f ms, mean %.3f ms (wall); "
                "median %.3f ms (thread CPU time)\n"
                "  stages (median ms): convert+checks %.3f  pose %.3f  predictor pre/post %.3f  cpp_map %.3f  "
                "messages %.3f\n"
                "  for reference (median ms): whole frame %.3f, predictor %.3f, forward alone %.3f; serialising "
                "depth/image for another process %.3f (not needed inside one manager)\n",
                overhead.median(), overhead.min(), overhead.mean(), overhead_cpu.median(), convert.median(), pose.median(), prepost.median(), cppmap.median(),
                messages.median(), total.median(), predict.median(), forward.median(), serialise.median());
  std::cout << line;
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("bench-nodelet", "time the DepthNodelet's per-frame overhead without the forward",
                      runBenchNodelet);

}  // namespace pose_aware_depth
