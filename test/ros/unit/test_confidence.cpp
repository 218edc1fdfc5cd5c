// depth/confidence through the nodelet's per-frame pipeline with the shipped model: does it rank the
// pixels (AUROC of the confidence against |relative error| > 25 %), and does min_confidence blank
// depth to NaN. Generated frames of a camera walking through a room, pose from tf (the truth).
// Bounds from measured values (models/default_cpp_pda.pt); retraining it means re-measuring them.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <tf2/buffer_core.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "ros_test_support.h"
#include "../../common/ranking.h"

namespace pose_aware_depth {
namespace {

const ros::Time kT0(3000, 0);

struct Scored {
  std::vector<std::pair<float, bool>> px;  // (confidence, |rel. error| <= 25 %)
  int blanked_zero = 0;                    // published zeros (must stay 0)
  int frames = 0;
  std::vector<std::vector<std::pair<float, bool>>> variants;  // the same pixels, confidence of each variant
};

using test_ranking::auroc;

// Generated frames of a camera through the pipeline, their true pose on tf.
class TfReplay {
 public:
  TfReplay() : buf_(ros::Duration(100.0)), lookup_(buf_) {
    for (const auto& t : test::staticTf()) buf_.setTransform(t, "test", true);
  }
  /// The frame at t s (returned in *f) processed with the confidence requested.
  FrameResult process(FramePipeline* pipe, const test::SyntheticCamera& cam, double t, test::SyntheticFrame* f) {
    *f = cam.frame(t);
    for (const auto& tr : test::dynamicTf(*f, kT0 + ros::Duration(t))) buf_.setTransform(tr, "test", false);
    FrameInput in;
    in.rgb = f->rgb;
    in.intrinsics = cam.intrinsics();
    in.stamp = kT0 + ros::Duration(t);
    in.frame_id = test::kOptical;
    return pipe->process(in, &lookup_, false, true);
  }

 private:
  tf2::BufferCore buf_;
  const BufferCoreLookup lookup_;
};

Scored run(bool flip, double min_confidence, const std::vector<DepthConfidenceOptions>& variants = {}) {
  static const test::SyntheticCamera cam("interiornet", false, 160, 120, 12.0, 5, 4);
  FramePipelineConfig c;
  c.model_path = std::string(PADEPTH_SOURCE_DIR) + "/models/default_cpp_pda.pt";
  c.pose.source = PoseSourceKind::kTf;
  c.pose.height_source = HeightSourceKind::kTf;
  c.pose.tf_timeout_s = 0.0;
  c.confidence_flip = flip;
  c.pose_check = false;
  FramePipeline pipe(c);
  pipe.setMinConfidence(min_confidence);
  TfReplay replay;
  Scored s;
  s.variants.resize(variants.size());
  for (double t = 0.5; t < 12.0; t += 1.0) {
    test::SyntheticFrame f;
    const FrameResult r = replay.process(&pipe, cam, t, &f);
    EXPECT_EQ(r.outcome, FrameOutcome::kDepth) << r.pose_status;
    if (r.outcome != FrameOutcome::kDepth) continue;
    ++s.frames;
    EXPECT_EQ(r.confidence.size(), r.depth.size());
    std::vector<cv::Mat> vc;
    for (DepthConfidenceOptions o : variants) {
      o.min_depth_m = pipe.predictor().contract().depth_min_m;  // as the pipeline does
      o.max_depth_m = pipe.predictor().contract().depth_max_m;
      vc.push_back(depthConfidence(r.depth, r.intrinsics, &f.truth, cv::Mat(), o));
    }
    for (int v = 0; v < r.depth.rows; ++v) {
      for (int u = 0; u < r.depth.cols; ++u) {
        const float d = r.depth.at<float>(v, u), g = f.depth.at<float>(v, u), conf = r.confidence.at<float>(v, u);
        EXPECT_TRUE(conf >= 0.0f && conf <= 1.0f);
        if (d == 0.0f) ++s.blanked_zero;
        if (min_confidence > 0 && conf < min_confidence) EXPECT_TRUE(std::isnan(d));
        if (!(g >= 1.0f && g <= 10.0f) || !std::isfinite(d)) continue;
        s.px.push_back({conf, std::abs(d - g) / g <= 0.25f});
        for (std::size_t i = 0; i < vc.size(); ++i) s.variants[i].push_back({vc[i].at<float>(v, u), s.px.back().second});
      }
    }
  }
  return s;
}

// Measured on 12 frames (160x120, 228598 pixels with ground truth in [1, 10] m), AUROC against
// |rel. error| <= 25 %, each factor on the same pixels. The robot-recipe default_cpp_pda.pt trained on
// both room kinds (25 % of the pixels off by more than 25 %): floor + range alone (the confidence
// before the front and edge factors) 0.501; with front 0.631; with edge 0.548; the plain confidence
// (the defaults: floor, front, edge, range) 0.637; with the flip 0.647. The one trained on procedural
// rooms alone (44 % off): 0.500, 0.643, 0.556, 0.650, 0.636. The factor scales were chosen on the
// 1-10 m demonstrator it replaced (53 % off): floor + range 0.500; front (scale 0.6) 0.664; edge
// (scale 0.3, 3 x 3) 0.557 (5 x 5: 0.561, 7 x 7: 0.566); plain 0.670 (front scales 0.3 and 1.2: 0.669
// and 0.669; edge scales 0.1 and 1.0: 0.666 and 0.668); flip 0.682. Bounds: plain 0.63, the plain one
// above floor + range alone by 0.1, the flip 0.60. min_confidence 0.5 with the flip: measured to keep
// 43.2 % of the pixels (98755 of 228598; the procedural-room model 33.8 %, the demonstrator 45.6 %);
// every blanked one is NaN, none is 0.
TEST(Confidence, RanksPixelsByErrorAndMinConfidenceBlanksToNaN) {
  DepthConfidenceOptions old_factors, front_only, edge_only;
  old_factors.front_scale = 0.0;
  old_factors.edge_scale = 0.0;
  front_only.edge_scale = 0.0;
  edge_only.front_scale = 0.0;
  const Scored plain = run(false, 0.0, {old_factors, front_only, edge_only});
  const Scored flip = run(true, 0.0);
  const double a_plain = auroc(plain.px), a_flip = auroc(flip.px);
  const double a_old = auroc(plain.variants[0]), a_front = auroc(plain.variants[1]), a_edge = auroc(plain.variants[2]);
  int bad = 0;
  for (const auto& p : plain.px) bad += p.second ? 0 : 1;
  std::cout << "confidence AUROC (good = |rel. error| <= 25 %): plain " << a_plain << ", flip " << a_flip << " over "
            << plain.px.size() << " pixels, " << bad << " bad; floor + range alone " << a_old << ", with front "
            << a_front << ", with edge " << a_edge << "\n";
  RecordProperty("auroc_plain", std::to_string(a_plain));
  RecordProperty("auroc_flip", std::to_string(a_flip));
  RecordProperty("auroc_floor_range", std::to_string(a_old));
  RecordProperty("auroc_front", std::to_string(a_front));
  RecordProperty("auroc_edge", std::to_string(a_edge));
  EXPECT_EQ(plain.frames, 12);
  EXPECT_GT(a_plain, 0.63);
  EXPECT_GT(a_flip, 0.60);
  EXPECT_GT(a_plain, a_old + 0.1);

  const Scored kept = run(true, 0.5);  // run() checks that every pixel below 0.5 is NaN
  EXPECT_EQ(kept.blanked_zero, 0);
  EXPECT_EQ(flip.blanked_zero, 0);
  EXPECT_LT(kept.px.size(), flip.px.size());
  EXPECT_GT(kept.px.size(), flip.px.size() / 10);
  std::cout << "min_confidence 0.5 (flip) keeps " << kept.px.size() << " of " << flip.px.size() << " pixels\n";
}

// The alignment factor (depth_confidence.h) under align floor_scale: the shipped metric model on a new
// camera, its scale corrected frame by frame where the floor supports it. Frames of three pose
// presets (the Natural, ScanNet-like and Uniform trajectories, 4 rooms each, 24 frames 1 s apart, no
// pooling over time so that each frame stands on its own fit). The same pixels are ranked by the
// confidence with the factor (the pipeline's) and without it (align_support_full 0).
// Measured (models/default_cpp_pda.pt, trained on both room kinds, 288 frames, 5.03 M pixels with ground
// truth in [1, 10] m): 0.583 with the factor, 0.554 without (95 frames corrected by the floor_scale
// guard; with its earlier 5 % support minimum 0.570 and 0.541). The model trained on procedural rooms
// alone: 0.615 and 0.567 (63 frames); with the 5 % minimum 0.614 and 0.563; the factor at full support
// 0.1 / 0.3: 0.613 / 0.612; with align_floor 0 (a frame without floor support blanked whole): 0.618;
// only on the frames whose scale came from the floor (fitted or held; the others keep the confidence
// without it): 0.566.
// Bounds: with > without + 0.02.
TEST(Confidence, AlignmentFactorRanksFramesByTheirFloorSupport) {
  std::vector<std::pair<float, bool>> with, without;
  int frames = 0, corrected = 0;
  for (const char* preset : {"interiornet", "scannet", "uniform"}) {
    for (int seed : {4, 5, 6, 7}) {
      const test::SyntheticCamera cam(preset, false, 160, 120, 24.0, seed, 4);
      FramePipelineConfig c;
      c.model_path = std::string(PADEPTH_SOURCE_DIR) + "/models/default_cpp_pda.pt";
      c.align = "floor_scale";
      c.align_smoothing_s = 0.0;
      c.pose.source = PoseSourceKind::kTf;
      c.pose.height_source = HeightSourceKind::kTf;
      c.pose.tf_timeout_s = 0.0;
      c.pose_check = false;
      FramePipeline pipe(c);
      TfReplay replay;
      DepthConfidenceOptions off = c.confidence;
      off.min_depth_m = pipe.predictor().contract().depth_min_m;
      off.max_depth_m = pipe.predictor().contract().depth_max_m;
      off.align_support_full = 0.0;
      for (double t = 0.5; t < 24.0; t += 1.0) {
        test::SyntheticFrame f;
        const FrameResult r = replay.process(&pipe, cam, t, &f);
        ASSERT_EQ(r.outcome, FrameOutcome::kDepth) << r.pose_status;
        ASSERT_TRUE(r.align.active);
        ++frames;
        if (r.align.fitted) ++corrected;
        const cv::Mat plain = depthConfidence(r.depth, r.intrinsics, &f.truth, cv::Mat(), off);
        for (int v = 0; v < r.depth.rows; ++v) {
          for (int u = 0; u < r.depth.cols; ++u) {
            const float d = r.depth.at<float>(v, u), g = f.depth.at<float>(v, u);
            if (!(g >= 1.0f && g <= 10.0f) || !std::isfinite(d)) continue;
            const bool good = std::abs(d - g) / g <= 0.25f;
            with.push_back({r.confidence.at<float>(v, u), good});
            without.push_back({plain.at<float>(v, u), good});
            // Never above the confidence without the factor: it only lowers weakly supported frames.
            ASSERT_LE(with.back().first, without.back().first + 1e-6f);
          }
        }
      }
    }
  }
  const double a_with = auroc(with), a_without = auroc(without);
  std::cout << "floor_scale: confidence AUROC with the alignment factor " << a_with << ", without " << a_without
            << " over " << with.size() << " pixels of " << frames << " frames (" << corrected << " corrected)\n";
  RecordProperty("auroc_align_factor", std::to_string(a_with));
  RecordProperty("auroc_without_align_factor", std::to_string(a_without));
  EXPECT_EQ(frames, 288);
  EXPECT_GT(corrected, 30);  // measured 96: the factor has both kinds of frame to tell apart
  EXPECT_LT(corrected, 250);
  EXPECT_GT(a_with, a_without + 0.02);
}

// The live setters (dynamic_reconfigure) refuse bad values by name and change nothing.
TEST(Confidence, LiveSettersRefuseBadValues) {
  FramePipelineConfig c;
  c.model_path = test::modelPath("tiny_none.pt");  // RGB-only metric: no prior looked up
  c.pose.source = PoseSourceKind::kFixed;
  c.pose.height_source = HeightSourceKind::kFixed;
  FramePipeline rgb_only(c);
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    try {
      rgb_only.setMinConfidence(bad);
      ADD_FAILURE() << "min_confidence " << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("min_confidence"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(rgb_only.minConfidence(), 0.0);
  rgb_only.setMinConfidence(0.3);
  EXPECT_EQ(rgb_only.minConfidence(), 0.3);
  EXPECT_THROW(rgb_only.setAlignSmoothing(-1.0), InputError);
  EXPECT_THROW(rgb_only.setAlignSmoothing(std::nan("")), InputError);
  EXPECT_DOUBLE_EQ(rgb_only.alignSmoothing(), 1.0);
  rgb_only.setAlignSmoothing(2.0);
  EXPECT_DOUBLE_EQ(rgb_only.alignSmoothing(), 2.0);
  EXPECT_THROW(rgb_only.setAlign("sometimes"), InputError);
  try {
    rgb_only.setAlign("floor");
    ADD_FAILURE() << "align floor accepted on an RGB-only model started without a prior";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pose prior"), std::string::npos) << e.what();
  }
  EXPECT_EQ(rgb_only.align(), "auto");
  c.model_path = test::modelPath("floor_relative.pt");
  FramePipeline relative(c);
  EXPECT_THROW(relative.setAlign("none"), InputError);
  relative.setAlign("floor");
  EXPECT_EQ(relative.align(), "floor");
}

}  // namespace
}  // namespace pose_aware_depth
