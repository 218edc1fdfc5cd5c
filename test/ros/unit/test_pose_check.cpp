// The pose self-check through the nodelet's per-frame pipeline with the shipped models: a camera
// walking through a generated room at a constant pitch, roll and height, given that pose (fixed) or
// one with a wrong height or pitch. Bounds from measured values (models/default_*.pt); retraining
// the models means re-measuring them.
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/render.h"
#include "pose_aware_depth/core/scene.h"
#include "pose_aware_depth/core/trajectory.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "ros_test_support.h"

namespace pose_aware_depth {
namespace {

using test::kDeg;

struct Sequence {
  CameraIntrinsics k;
  CameraPose truth;
  std::vector<cv::Mat> rgb;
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
    q.k = CameraIntrinsics::centred(160, 120, 144.0);
    for (int i = 0; i < 30; ++i) {
      const TrajectoryState st = traj.at(0.1 * i);
      if (i == 0) q.truth = CameraPose{st.pitch, st.roll, st.position.z()};
      RenderOptions o;
      o.frame_id = static_cast<std::uint64_t>(i);
      q.rgb.push_back(renderFrame(scene, q.k, st.worldFromCamera(), o).rgb);
    }
    return q;
  }();
  return s;
}

struct Run {
  PoseCheckReport final_report;
  double first_warn_s = -1.0;  // stamp offset of the first ready, not ok report
  std::string first_warn_text;
  int warn_frames = 0;
};

Run runWith(const std::string& model, const CameraPose& prior) {
  FramePipelineConfig c;
  c.model_path = std::string(PADEPTH_SOURCE_DIR) + "/models/" + model;
  c.pose.source = PoseSourceKind::kFixed;
  c.pose.height_source = HeightSourceKind::kFixed;
  c.pose.fixed = prior;
  FramePipeline pipe(c);
  const Sequence& s = sequence();
  Run run;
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
  }
  const PoseCheckReport& f = run.final_report;
  std::cout << model << " prior pitch " << prior.pitch / kDeg << " height " << prior.height << ": pitch offset "
            << f.pitch_offset_deg << " deg, roll offset " << f.roll_offset_deg << " deg, image height "
            << f.image_height_m << " m, support " << f.support << ", observed " << f.frames_observed << "/"
            << f.frames << ", warn frames " << run.warn_frames << ": " << f.text << "\n";
  return run;
}

TEST(PoseCheckPipeline, ShippedModelMeasurements) {
  const CameraPose truth = sequence().truth;
  CameraPose high = truth;
  high.height += 0.3;
  CameraPose pitched = truth;
  pitched.pitch += 10.0 * kDeg;
  for (const char* m : {"default_cpp_pda.pt", "default_vanilla.pt"}) {
    runWith(m, truth);
    runWith(m, high);
    runWith(m, pitched);
  }
}

}  // namespace
}  // namespace pose_aware_depth
