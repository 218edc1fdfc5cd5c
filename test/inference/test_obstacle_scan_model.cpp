// The virtual scan from the shipped model's depth (models/default_cpp_pda.pt, true pose) against the
// scan from ground-truth depth through the same code (which test/core/outputs/test_obstacle_band.cpp ties to
// the generator's geometry). Reports the error per view and pooled; the bounds are loose on purpose:
// this is a monocular network at 160x120, and the figure is what a user can expect, not a target.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/outputs/obstacle_band.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/inference/depth_predictor.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Vector3d freePosition(const pad::Scene& s, double height, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(s);
  for (int i = 0; i < 100000; ++i) {
    const double x = b.min().x() + (b.max().x() - b.min().x()) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const double y = b.min().y() + (b.max().y() - b.min().y()) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const Eigen::Vector3d p(x, y, height);
    if (pad::isCameraPositionFree(s, p, 0.4)) return p;
  }
  return Eigen::Vector3d(0, 0, height);
}

}  // namespace

// Measured with the robot-recipe default_cpp_pda.pt trained on both room kinds (24 views, 160x120, the
// 12 rooms of seed 18, camera 1.3 m up, pitch 90 and 80 deg, roll 3 deg): per-view median relative
// range error 0.07-0.78, pooled median 0.467 (p90 0.744), pooled median absolute error 0.98 m (p90 3.0
// m); every bin with a ground-truth return has a predicted one. The rooms differ a lot, so fewer views
// say little: the first 6 of these gave 0.53 on their own. (The model trained on procedural rooms
// alone: 0.454, p90 0.912, 1.15 m; its first 6 views 0.39.) The scan keeps the nearest point per bearing, so it
// inherits the depth's underestimates. Bounds: pooled median relative error < 0.50, p90 < 1.0, returns
// in >= 90 % of the truth's bins.
TEST(ObstacleScanModel, ShippedModelScanErrorIsReported) {
  const std::string model = std::string(PADEPTH_SOURCE_DIR) + "/models/default_cpp_pda.pt";
  pad::DepthPredictor predictor(model);
  const pad::ModelContract& c = predictor.contract();
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(c.input_width, c.input_height,
                                                                 300.0 * c.input_width / 320.0);
  pad::ObstacleBand band;
  std::vector<double> rel_all, abs_all;
  int truth_bins = 0, found_bins = 0;
  int view = 0;
  for (int scene_id = 0; scene_id < 12; ++scene_id) {
    const pad::Scene scene = pad::makeScene(18, scene_id);
    for (double pitch_deg : {90.0, 80.0}) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = pad::worldFromCameraRotation(0.4 + scene_id, pitch_deg * kDeg, 3 * kDeg);
      T.translation() = freePosition(scene, 1.3, 5 + scene_id);
      const pad::CameraPose pose = pad::poseFromWorldTransform(T);
      pad::RenderOptions opt;
      opt.noise_sigma = 1.5;
      const pad::RenderedFrame f = pad::renderFrame(scene, k, T, opt);
      const pad::DepthPrediction pred = predictor.predict(f.rgb, k, &pose);
      pad::VirtualScan truth, scan;
      band.compute(f.depth, k, pose, nullptr, &truth);
      band.compute(pred.depth, k, pose, nullptr, &scan);
      std::vector<double> rel;
      int t = 0, found = 0;
      for (std::size_t i = 0; i < truth.ranges.size(); ++i) {
        if (!std::isfinite(truth.ranges[i])) continue;
        ++t;
        if (!std::isfinite(scan.ranges[i])) continue;
        ++found;
        rel.push_back(std::abs(scan.ranges[i] - truth.ranges[i]) / truth.ranges[i]);
        abs_all.push_back(std::abs(scan.ranges[i] - truth.ranges[i]));
      }
      ASSERT_FALSE(rel.empty()) << "view " << view;
      std::sort(rel.begin(), rel.end());
      std::printf("[ model scan ] view %d (scene %d, pitch %.0f deg): returns %d / %d truth bins, median rel "
                  "error %.3f, p90 %.3f\n",
                  view, scene_id, pitch_deg, found, t, rel[rel.size() / 2], rel[rel.size() * 9 / 10]);
      rel_all.insert(rel_all.end(), rel.begin(), rel.end());
      truth_bins += t;
      found_bins += found;
      ++view;
    }
  }
  std::sort(rel_all.begin(), rel_all.end());
  std::sort(abs_all.begin(), abs_all.end());
  const double median = rel_all[rel_all.size() / 2], p90 = rel_all[rel_all.size() * 9 / 10];
  std::printf("[ model scan ] pooled: median relative range error %.3f, p90 %.3f; median absolute error %.3f m, "
              "p90 %.3f m; returns in %.3f of truth bins\n",
              median, p90, abs_all[abs_all.size() / 2], abs_all[abs_all.size() * 9 / 10],
              static_cast<double>(found_bins) / truth_bins);
  EXPECT_LT(median, 0.50);
  EXPECT_LT(p90, 1.0);
  EXPECT_GE(static_cast<double>(found_bins) / truth_bins, 0.90);
}
