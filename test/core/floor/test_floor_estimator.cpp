// Floor estimator (floor_estimator.h) on generated rooms: the renderer's depth with the generator's
// ground truth (world z up, floor z = 0) gives the true pitch, roll and height of every frame.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/floor_estimator.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

namespace {

using pad::test_support::floorFraction;
using pad::test_support::kDeg;
using pad::test_support::poseAt;
using pad::test_support::unit;

// A Kinect-like field of view (fx = 585 at 640 px) at 160 x 120.
pad::CameraIntrinsics smallKinect() { return pad::CameraIntrinsics::centred(160, 120, 146.25); }

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

struct Errors {
  std::vector<double> pitch, roll, height;
  void add(const pad::CameraPose& est, const pad::CameraPose& truth) {
    pitch.push_back(std::abs(est.pitch - truth.pitch));
    roll.push_back(std::abs(wrapAngle(est.roll - truth.roll)));
    height.push_back(std::abs(est.height - truth.height));
  }
  static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  }
  static double worst(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
  void print(const std::string& what) const {
    std::cout << what << ": " << pitch.size() << " frames, pitch median " << median(pitch) / kDeg << " worst "
              << worst(pitch) / kDeg << " deg, roll median " << median(roll) / kDeg << " worst " << worst(roll) / kDeg
              << " deg, height median " << median(height) << " worst " << worst(height) << " m\n";
  }
};

}  // namespace

/// Kinect-like depth: Gaussian noise of 1.5e-3 z^2 m (Khoshelham and Elberink 2012 report a random
/// error growing with z^2, about 4 cm at 5 m), then millimetre quantisation as in a depth PNG.
static cv::Mat kinectLike(const cv::Mat& depth, std::mt19937_64& rng) {
  cv::Mat out = depth.clone();
  for (int v = 0; v < out.rows; ++v)
    for (int u = 0; u < out.cols; ++u) {
      float& z = out.at<float>(v, u);
      if (!std::isfinite(z)) continue;
      const double g = std::sqrt(-2.0 * std::log(1.0 - unit(rng))) * std::cos(2.0 * M_PI * unit(rng));
      z = static_cast<float>(std::round((z + 1.5e-3 * z * z * g) * 1000.0) / 1000.0);
    }
  return out;
}

// A sweep over rooms, clutter levels and camera poses, one frame at a time, on exact depth and on
// Kinect-like noisy depth. Frames where at least 5 % of the pixels see the floor must give the pose;
// the others may give any pose or refuse (a floor that is not in view cannot be found) and are only
// counted. 160 x 120, 3 clutter levels x 4 rooms x 16 poses, pitch 35..105 deg, roll -25..25 deg,
// height 0.3..2.2 m; 132 of the 192 views see the floor. Measured:
//   exact depth:  pitch median 1e-7 deg, worst 0.13 deg; roll median 1e-7, worst 0.23 deg;
//                 height median 3e-9 m, worst 0.014 m
//   Kinect-like:  pitch median 0.010 deg, worst 0.29 deg; roll median 0.012, worst 0.60 deg;
//                 height median 0.24 mm, worst 0.012 m
// (the worst exact-depth heights are views where a low surface a centimetre above the floor merges
// with it). Bounds: exact medians 0.01 deg / 1 mm, worst 0.5 deg / 3 cm; Kinect-like medians
// 0.1 deg / 3 mm, worst 1.5 deg / 4 cm.
TEST(FloorEstimator, SingleFrameSweepOverPosesAndClutter) {
  const pad::CameraIntrinsics k = smallKinect();
  std::mt19937_64 rng(20261217), noise_rng(99);
  Errors exact_all, noisy_all;
  int skipped = 0;
  for (double clutter : {0.0, 2.5, 6.0}) {
    Errors exact, noisy;
    for (int scene_id = 0; scene_id < 4; ++scene_id) {
      pad::SceneParams params;
      params.furniture_per_10m2 = clutter;
      const pad::Scene scene = pad::makeScene(77, scene_id, params);
      const Eigen::AlignedBox3d b = pad::sceneFreeBounds(scene);
      for (int i = 0; i < 16; ++i) {
        Eigen::Vector3d p;
        for (int tries = 0;; ++tries) {
          p = Eigen::Vector3d(b.min().x() + unit(rng) * b.sizes().x(), b.min().y() + unit(rng) * b.sizes().y(),
                              0.3 + unit(rng) * 1.9);
          if (pad::isCameraPositionFree(scene, p, 0.3) || tries > 10000) break;
        }
        const double yaw = unit(rng) * 2.0 * M_PI;
        const double pitch = (35.0 + unit(rng) * 70.0) * kDeg;  // 35 .. 105 deg
        const double roll = (unit(rng) * 50.0 - 25.0) * kDeg;   // -25 .. 25 deg
        const Eigen::Isometry3d T = poseAt(p, yaw, pitch, roll);
        const pad::RenderedFrame f = pad::renderFrame(scene, k, T);
        const pad::CameraPose truth{pitch, roll, p.z()};
        const cv::Mat noisy_depth = kinectLike(f.depth, noise_rng);
        if (floorFraction(f.depth, k, T) < 0.05) {
          ++skipped;
          continue;
        }
        for (int pass = 0; pass < 2; ++pass) {
          try {
            const pad::FloorEstimate e = pad::estimateFloorSingleFrame(pass == 0 ? f.depth : noisy_depth, k);
            const pad::CameraPose est = pad::poseFromFloor(e, Eigen::Isometry3d::Identity());
            (pass == 0 ? exact : noisy).add(est, truth);
            (pass == 0 ? exact_all : noisy_all).add(est, truth);
          } catch (const pad::InputError& err) {
            ADD_FAILURE() << "refused a frame with the floor in view (" << (pass ? "noisy" : "exact")
                          << "): " << err.what();
          }
        }
      }
    }
    exact.print("exact depth, clutter " + std::to_string(clutter));
    noisy.print("Kinect-like depth, clutter " + std::to_string(clutter));
  }
  exact_all.print("exact depth, all");
  noisy_all.print("Kinect-like depth, all");
  std::cout << "frames without 5 % floor in view (not scored): " << skipped << "\n";
  ASSERT_GE(exact_all.pitch.size(), 120u);
  EXPECT_LT(Errors::median(exact_all.pitch), 0.01 * kDeg);
  EXPECT_LT(Errors::median(exact_all.roll), 0.01 * kDeg);
  EXPECT_LT(Errors::median(exact_all.height), 0.001);
  EXPECT_LT(Errors::worst(exact_all.pitch), 0.5 * kDeg);
  EXPECT_LT(Errors::worst(exact_all.roll), 0.5 * kDeg);
  EXPECT_LT(Errors::worst(exact_all.height), 0.03);
  ASSERT_EQ(noisy_all.pitch.size(), exact_all.pitch.size());
  EXPECT_LT(Errors::median(noisy_all.pitch), 0.1 * kDeg);
  EXPECT_LT(Errors::median(noisy_all.roll), 0.1 * kDeg);
  EXPECT_LT(Errors::median(noisy_all.height), 0.003);
  EXPECT_LT(Errors::worst(noisy_all.pitch), 1.5 * kDeg);
  EXPECT_LT(Errors::worst(noisy_all.roll), 1.5 * kDeg);
  EXPECT_LT(Errors::worst(noisy_all.height), 0.04);
}

// A table top that fills more of the view than the floor: the floor is the lowest well-supported
// plane, not the largest, so the height is the camera's above the floor, not above the table.
TEST(FloorEstimator, TableTopLargerInViewThanFloor) {
  pad::SceneParams params;
  params.furniture_per_10m2 = 0.0;
  params.max_wall_items = 0;
  pad::Scene scene = pad::makeScene(5, 1, params);
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(scene);
  const Eigen::Vector3d c = b.center();
  // A 1.6 x 1.2 m table top 0.75 m high, 0.9 m in front of the camera (along +x).
  pad::SceneBox table;
  table.box = Eigen::AlignedBox3d(Eigen::Vector3d(c.x() + 0.3, c.y() - 0.8, 0.70),
                                  Eigen::Vector3d(c.x() + 1.5, c.y() + 0.8, 0.75));
  scene.boxes.push_back(table);
  const pad::CameraIntrinsics k = smallKinect();
  const Eigen::Vector3d p(c.x(), c.y(), 1.45);
  const double pitch = 45.0 * kDeg, roll = 6.0 * kDeg;
  const Eigen::Isometry3d T = poseAt(p, 0.0, pitch, roll);
  const pad::RenderedFrame f = pad::renderFrame(scene, k, T);
  // The premise: more table-top pixels than floor pixels.
  int table_px = 0, floor_px = 0;
  for (int v = 0; v < f.depth.rows; ++v)
    for (int u = 0; u < f.depth.cols; ++u) {
      const double z = f.depth.at<float>(v, u);
      const Eigen::Vector3d w = T * Eigen::Vector3d(z * (u - k.cx) / k.fx, z * (v - k.cy) / k.fy, z);
      table_px += std::abs(w.z() - 0.75) < 1e-3;
      floor_px += std::abs(w.z()) < 1e-3;
    }
  std::cout << "table top " << table_px << " px, floor " << floor_px << " px\n";
  ASSERT_GT(table_px, 1.5 * floor_px);
  ASSERT_GT(floor_px, 600);

  std::mt19937_64 noise_rng(3);
  const cv::Mat noisy = kinectLike(f.depth, noise_rng);
  for (int pass = 0; pass < 2; ++pass) {
    SCOPED_TRACE(pass == 0 ? "exact depth" : "Kinect-like depth");
    const pad::FloorEstimate e = pad::estimateFloorSingleFrame(pass == 0 ? f.depth : noisy, k);
    const pad::CameraPose est = pad::poseFromFloor(e, Eigen::Isometry3d::Identity());
    std::cout << "table room (" << (pass == 0 ? "exact" : "Kinect-like") << "): pitch error "
              << (est.pitch - pitch) / kDeg << " deg, roll error " << (est.roll - roll) / kDeg << " deg, height error "
              << est.height - 1.45 << " m (" << e.planes.size() << " horizontal planes)\n";
    // Measured: exact < 1e-5 deg and 1e-6 m; Kinect-like see the print; bounds 0.5 deg and 1 cm.
    EXPECT_NEAR(est.pitch, pitch, 0.5 * kDeg);
    EXPECT_NEAR(est.roll, roll, 0.5 * kDeg);
    EXPECT_NEAR(est.height, 1.45, 0.01);
    // Both planes were found: the table 0.75 m above the floor, with more inliers than the floor.
    ASSERT_GE(e.planes.size(), 2u);
    bool table_plane = false;
    for (const pad::HorizontalPlane& pl : e.planes)
      table_plane |= std::abs(pl.offset - e.floor_offset - 0.75) < 0.01 && pl.inliers > e.inliers;
    EXPECT_TRUE(table_plane) << "the table top should be a larger plane than the floor, 0.75 m above it";
    // The uncertainty is reported and small here.
    const pad::CameraPose sigma = pad::poseSigmaFromFloor(e, Eigen::Isometry3d::Identity());
    EXPECT_GT(sigma.pitch, 0.0);
    EXPECT_LT(sigma.pitch, 1.0 * kDeg);
    EXPECT_LT(sigma.height, 0.02);
  }
}

// A sequence in an arbitrary world frame (rotated and shifted, z not up): up and the floor offset in
// that frame give every frame's pose, and floorWorldFromWorld maps the poses back to a z-up world.
TEST(FloorEstimator, SequenceInRotatedShiftedWorld) {
  pad::SceneParams params;
  params.furniture_per_10m2 = 4.0;
  const pad::Scene scene = pad::makeScene(91, 3, params);
  const pad::CameraIntrinsics k = smallKinect();
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(scene);
  // World W' = Q * (generator world) + s.
  Eigen::Isometry3d Q = Eigen::Isometry3d::Identity();
  Q.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
                Eigen::AngleAxisd(-1.9, Eigen::Vector3d::UnitX())).toRotationMatrix();
  Q.translation() = Eigen::Vector3d(3.5, -12.0, 0.8);
  std::vector<pad::FloorFrame> frames;
  std::vector<pad::CameraPose> truth;
  std::mt19937_64 rng(4);
  while (frames.size() < 12) {
    const Eigen::Vector3d p(b.min().x() + unit(rng) * b.sizes().x(), b.min().y() + unit(rng) * b.sizes().y(),
                            1.0 + unit(rng) * 0.8);
    if (!pad::isCameraPositionFree(scene, p, 0.3)) continue;
    const double pitch = (60 + unit(rng) * 40) * kDeg, roll = (unit(rng) * 20 - 10) * kDeg;
    const Eigen::Isometry3d T = poseAt(p, unit(rng) * 6.28, pitch, roll);
    pad::FloorFrame f;
    f.depth = pad::renderFrame(scene, k, T).depth;
    f.intrinsics = k;
    f.T_world_cam = Q * T;
    frames.push_back(f);
    truth.push_back({pitch, roll, p.z()});
  }
  const pad::FloorEstimate e = pad::estimateFloor(frames);
  const Eigen::Vector3d true_up = Q.linear() * Eigen::Vector3d::UnitZ();
  const double true_offset = true_up.dot(Q.translation());
  std::cout << "sequence: up error " << std::acos(std::min(1.0, e.up.dot(true_up))) / kDeg << " deg, offset error "
            << e.floor_offset - true_offset << " m, " << e.inliers << " inliers, residual " << e.residual_m << " m\n";
  // Measured: up within 0.003 deg, offset within 0.2 mm; bounds 0.2 deg and 5 mm.
  EXPECT_LT(std::acos(std::min(1.0, e.up.dot(true_up))), 0.2 * kDeg);
  EXPECT_NEAR(e.floor_offset, true_offset, 0.005);
  EXPECT_EQ(e.frames_used, 12);
  const Eigen::Isometry3d A = pad::floorWorldFromWorld(e.up, e.floor_offset);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const pad::CameraPose p = pad::poseFromFloor(e, frames[i].T_world_cam);
    const pad::CameraPose q = pad::poseFromWorldTransform(A * frames[i].T_world_cam);
    EXPECT_NEAR(p.pitch, truth[i].pitch, 0.2 * kDeg);
    EXPECT_NEAR(wrapAngle(p.roll - truth[i].roll), 0.0, 0.3 * kDeg);
    EXPECT_NEAR(p.height, truth[i].height, 0.01);
    EXPECT_NEAR(q.pitch, p.pitch, 1e-9);
    EXPECT_NEAR(wrapAngle(q.roll - p.roll), 0.0, 1e-9);
    EXPECT_NEAR(q.height, p.height, 1e-9);
  }
  // Deterministic: the same input gives the same numbers.
  const pad::FloorEstimate again = pad::estimateFloor(frames);
  EXPECT_EQ(again.up, e.up);
  EXPECT_EQ(again.floor_offset, e.floor_offset);
  EXPECT_EQ(again.inliers, e.inliers);
}

// No floor in view: a camera looking at the ceiling, and an image without valid depth. The error
// names the flags to set by hand.
TEST(FloorEstimator, RefusesWithoutFloorAndNamesTheManualFix) {
  pad::SceneParams params;
  params.furniture_per_10m2 = 0.0;
  const pad::Scene scene = pad::makeScene(5, 2, params);
  const pad::CameraIntrinsics k = smallKinect();
  const Eigen::Vector3d c = pad::sceneFreeBounds(scene).center();
  const pad::RenderedFrame up = pad::renderFrame(scene, k, poseAt(Eigen::Vector3d(c.x(), c.y(), 1.2), 0, 170 * kDeg, 0));
  try {
    pad::estimateFloorSingleFrame(up.depth, k);
    FAIL() << "a view of the ceiling has no floor";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--pitch-deg"), std::string::npos) << e.what();
  }
  const cv::Mat nan_depth(120, 160, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  pad::FloorFrame f;
  f.depth = nan_depth;
  f.intrinsics = k;
  try {
    pad::estimateFloor({f, f});
    FAIL() << "no valid depth";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--up X,Y,Z --floor-offset D"), std::string::npos) << e.what();
  }
  pad::FloorEstimatorOptions o;
  o.manual_fix = "use --my-flag";
  try {
    pad::estimateFloorSingleFrame(nan_depth, k, o);
    FAIL();
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("use --my-flag"), std::string::npos) << e.what();
  }
}

TEST(FloorEstimator, BadInput) {
  const pad::CameraIntrinsics k = smallKinect();
  EXPECT_THROW(pad::estimateFloor({}), pad::InputError);
  EXPECT_THROW(pad::estimateFloorSingleFrame(cv::Mat(120, 160, CV_16UC1, cv::Scalar(1000)), k), pad::InputError);
  EXPECT_THROW(pad::estimateFloorSingleFrame(cv::Mat(100, 160, CV_32FC1, cv::Scalar(1.0f)), k), pad::InputError);
  pad::FloorFrame f;
  f.depth = cv::Mat(120, 160, CV_32FC1, cv::Scalar(1.0f));
  f.intrinsics = k;
  f.T_world_cam.linear() *= 1.01;  // not rigid
  try {
    pad::estimateFloor({f});
    FAIL();
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rigid"), std::string::npos) << e.what();
  }
  EXPECT_THROW(pad::floorWorldFromWorld(Eigen::Vector3d::Zero(), 0.0), pad::InputError);
  EXPECT_THROW(pad::poseFromFloor(Eigen::Vector3d(NAN, 0, 1), 0.0, Eigen::Isometry3d::Identity()), pad::InputError);
  // up = -z is handled (a half turn).
  const Eigen::Isometry3d A = pad::floorWorldFromWorld(Eigen::Vector3d(0, 0, -2), 1.0);
  EXPECT_NEAR((A.linear() * Eigen::Vector3d(0, 0, -1) - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}
