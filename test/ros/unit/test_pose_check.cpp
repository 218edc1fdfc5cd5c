// The pose self-check through the nodelet's per-frame pipeline with the shipped models: a camera
// walking through a generated room at a constant pitch, roll and height, given that pose (fixed) or
// one with a wrong height or pitch. Bounds from measured values (models/default_*.pt); retraining
// the models means re-measuring them.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "ros_test_support.h"

namespace pose_aware_depth {
namespace {

using test::kDeg;

struct Sequence {
  CameraIntrinsics k;
  CameraPose truth;
  std::vector<cv::Mat> rgb;
  std::vector<cv::Mat> depth;  // ground truth, m
};

// 3 s at 10 Hz, 160x120, pitch 75 deg, roll 0, height 1.40 m held constant (the prior is a constant).
const Sequence& sequence() {
  static const Sequence s = [] {
    Sequence q;
    const Scene scene = makeScene(7, 3);
    TrajectoryParams p = trajectoryParamsForPreset("interiornet");
    p.duration_s = 3.0;
    p.pitch_mean_rad = 75.0 * kDeg;
    p.pitch_sd_rad = 0.0;
    p.roll_sd_rad = 0.0;
    p.height_mean_m = 1.4;
    p.height_sd_m = 0.0;
    const Trajectory traj(scene, p, 7);
    q.k = CameraIntrinsics::centred(160, 120, 130.0);  // the training sets' focal length
    for (int i = 0; i < 30; ++i) {
      const TrajectoryState st = traj.at(0.1 * i);
      if (i == 0) q.truth = CameraPose{st.pitch, st.roll, st.position.z()};
      RenderOptions o;
      o.frame_id = static_cast<std::uint64_t>(i);
      const RenderedFrame f = renderFrame(scene, q.k, st.worldFromCamera(), o);
      q.rgb.push_back(f.rgb);
      q.depth.push_back(f.depth);

    }
    return q;
  }();
  return s;
}

struct ModelRun {
  PoseCheckReport final_report;
  double first_warn_s = -1.0;  // stamp offset of the first ready, not ok report
  std::string first_warn_text;
  int warn_frames = 0;
  int refused = 0;  // frames whose prediction gave no floor observation
  std::string first_refusal;
};

ModelRun runWith(const std::string& model_path, const CameraPose& prior) {
  const std::string model = model_path.substr(model_path.rfind('/') + 1);
  FramePipelineConfig c;
  c.model_path = model_path;
  c.pose_check = true;
  c.pose.source = PoseSourceKind::kFixed;
  c.pose.height_source = HeightSourceKind::kFixed;
  c.pose.fixed = prior;
  FramePipeline pipe(c);
  const Sequence& s = sequence();
  ModelRun run;
  for (std::size_t i = 0; i < s.rgb.size(); ++i) {
    FrameInput in;
    in.rgb = s.rgb[i];
    in.intrinsics = s.k;
    in.stamp = ros::Time(500.0 + 0.1 * i);
    in.frame_id = test::kOptical;
    const FrameResult r = pipe.process(in, nullptr, false);
    EXPECT_EQ(r.outcome, FrameOutcome::kDepth);
    EXPECT_TRUE(r.pose_check_active);
    if (r.pose_check.ready && !r.pose_check.ok) {
      ++run.warn_frames;
      if (run.first_warn_s < 0) {
        run.first_warn_s = 0.1 * i;
        run.first_warn_text = r.pose_check.text;
      }
    }
    run.final_report = r.pose_check;
    if (!r.floor_observation.ok && run.refused++ == 0) run.first_refusal = r.floor_observation.reason;
  }
  const PoseCheckReport& f = run.final_report;
  std::cout << model << " prior pitch " << prior.pitch / kDeg << " height " << prior.height << ": pitch offset "
            << f.pitch_offset_deg << " deg, roll offset " << f.roll_offset_deg << " deg, image height "
            << f.image_height_m << " m, support " << f.support << ", observed " << f.frames_observed << "/"
            << f.frames << ", warn frames " << run.warn_frames << ", refused " << run.refused << " of "
            << s.rgb.size() << (run.refused ? " (first: " + run.first_refusal + ")" : std::string()) << ": " << f.text
            << "\n";
  return run;
}

// The check's floor on the ground-truth depth of the sequence is the true one wherever the view
// shows a floor (the first frames face furniture). Measured on frames 9-29 (the floor estimator):
// within 0.21 deg and 0.010 m; bounds 1 deg and 0.03 m.
TEST(PoseCheckPipeline, GroundTruthFloorIsTheTruePose) {
  const Sequence& s = sequence();
  double worst_angle = 0.0, worst_height = 0.0;
  for (std::size_t i = 9; i < s.depth.size(); ++i) {
    const FloorObservation o = observeFloor(s.depth[i], s.k, s.truth);
    ASSERT_TRUE(o.ok) << "frame " << i << ": " << o.reason;
    worst_angle = std::max({worst_angle, std::abs(o.pitch - s.truth.pitch), std::abs(o.roll - s.truth.roll)});
    worst_height = std::max(worst_height, std::abs(o.height - s.truth.height));
    EXPECT_NEAR(o.pitch, s.truth.pitch, 1.0 * kDeg) << "frame " << i;
    EXPECT_NEAR(o.roll, s.truth.roll, 1.0 * kDeg) << "frame " << i;
    EXPECT_NEAR(o.height, s.truth.height, 0.03) << "frame " << i;
  }
  std::cout << "ground-truth floor, frames 9-29: worst angle error " << worst_angle / kDeg << " deg, height "
            << worst_height << " m\n";
}

// The floor_metric.pt stand-in (make_test_models.py: a room from pitch 70 deg, roll 0, height 1.2 m,
// a table top, 2 % noise) through the pipeline: the right prior agrees, +0.3 m and +10 deg are named.
// Measured: offsets below 0.3 deg and 0.01 m for the right prior; the wrong ones come out at
// 0.30 m and 10.0 deg. Bounds: 1.5 deg / 0.05 m, and the named quantity within 2 s of stamps.
TEST(PoseCheckPipeline, StandInRightAndWrongPriors) {
  FramePipelineConfig c;
  c.model_path = test::modelPath("floor_metric.pt");
  c.pose.source = PoseSourceKind::kFixed;
  c.pose.height_source = HeightSourceKind::kFixed;
  c.pose_check = true;
  const CameraIntrinsics k = CameraIntrinsics::centred(32, 24, 25.0);
  auto run = [&](const CameraPose& prior, PoseCheckReport* last, double* first_warn_s) {
    c.pose.fixed = prior;
    FramePipeline pipe(c);
    *first_warn_s = -1.0;
    for (int i = 0; i < 25; ++i) {
      FrameInput in;
      in.rgb = cv::Mat(24, 32, CV_8UC3, cv::Scalar(90, 90, 90));
      in.intrinsics = k;
      in.stamp = ros::Time(700.0 + 0.1 * i);
      in.frame_id = test::kOptical;
      const FrameResult r = pipe.process(in, nullptr, false);
      ASSERT_TRUE(r.pose_check_active);
      if (r.pose_check.ready && !r.pose_check.ok && *first_warn_s < 0) *first_warn_s = 0.1 * i;
      *last = r.pose_check;
    }
  };
  const CameraPose right{70.0 * kDeg, 0.0, 1.2};
  PoseCheckReport r;
  double warn_s = 0.0;
  run(right, &r, &warn_s);
  ASSERT_TRUE(r.ready) << r.text;
  EXPECT_TRUE(r.ok) << r.text;
  EXPECT_LT(warn_s, 0.0) << "a WARN with the right prior";
  EXPECT_TRUE(r.height_checked);
  EXPECT_NEAR(r.image_height_m, 1.2, 0.05);
  EXPECT_NEAR(r.pitch_offset_deg, 0.0, 1.5);
  EXPECT_NEAR(r.roll_offset_deg, 0.0, 1.5);
  std::cout << "right prior: " << r.text << "\n";

  CameraPose high = right;
  high.height += 0.3;
  run(high, &r, &warn_s);
  EXPECT_TRUE(r.height_bad) << r.text;
  EXPECT_FALSE(r.pitch_bad) << r.text;
  EXPECT_NEAR(r.height_error_m, 0.3, 0.05);
  EXPECT_GE(warn_s, 0.0);
  EXPECT_LE(warn_s, 2.0);
  EXPECT_NE(r.text.find("fixed_height_m 1.50 m, the image says 1.2"), std::string::npos) << r.text;
  std::cout << "height +0.3 m: " << r.text << "\n";

  CameraPose pitched = right;
  pitched.pitch += 10.0 * kDeg;
  run(pitched, &r, &warn_s);
  EXPECT_TRUE(r.pitch_bad) << r.text;
  EXPECT_FALSE(r.height_bad) << r.text;
  EXPECT_NEAR(r.pitch_offset_deg, 10.0, 1.5);
  EXPECT_GE(warn_s, 0.0);
  EXPECT_LE(warn_s, 2.0);
  EXPECT_NE(r.text.find("pitch off by"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("fixed_pitch_deg"), std::string::npos) << r.text;
  std::cout << "pitch +10 deg: " << r.text << "\n";
}

// The shipped model on the rendered walk, right prior (75 deg, 1.40 m), with the floor estimator as the
// per-frame fit. The robot-recipe default_cpp_pda.pt (AbsRel ~0.25 on the bag fixture): 8 of 30 frames
// refused, 16 observed in the last 1.5 s window, pitch offset -0.02 deg, but the image puts the floor
// at 1.31 m: 0.09 m low, just inside the 0.10 m height threshold (5 frames warned on the way), so a small real height error would
// warn and a larger one could hide; the check cannot vouch for a prior with it (why pose_check stays
// off by default). The 1-10 m demonstrator it replaced (AbsRel ~0.47): 19 of 30 refused (its predicted
// floor is no plane: ~300 of 4800 points face up, too few within +-5 cm of one height), the 11 it took
// far off, the window ended not ready. The earlier plane fitter, with a band of 5 cm + 5 % of the
// depth, took that floor for one ~23 deg off at 2.1 m. Only that the check ran on every frame is
// asserted; the figures are recorded.
TEST(PoseCheckPipeline, ShippedModelFloorIsTooCoarse) {
  const ModelRun right = runWith(std::string(PADEPTH_SOURCE_DIR) + "/models/default_cpp_pda.pt", sequence().truth);
  EXPECT_GE(right.final_report.frames, 10);  // the window holds the last 1.5 s of frames
  RecordProperty("frames_refused", std::to_string(right.refused));
  RecordProperty("frames_observed", std::to_string(right.final_report.frames_observed));
  RecordProperty("pitch_offset_deg", std::to_string(right.final_report.pitch_offset_deg));
  RecordProperty("image_height_m", std::to_string(right.final_report.image_height_m));
  RecordProperty("warn_frames", std::to_string(right.warn_frames));
  std::cout << "shipped model, right prior: " << right.refused << " frames refused, " << right.final_report.frames_observed
            << " observed in the last window, pitch offset " << right.final_report.pitch_offset_deg
            << " deg, image height " << right.final_report.image_height_m << " m, " << right.warn_frames
            << " frames warned\n";
}

}  // namespace
}  // namespace pose_aware_depth
