#pragma once
// Test support for the core tests (header-only, core layer only): seeded random draws, camera poses,
// the floor of a pose prior, and views of generated furnished rooms with their true pose. Frames and
// units as in CONVENTIONS.md (optical camera frame, z-depth in metres, NaN invalid; world z up with
// the floor at z = 0).
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {
namespace test_support {

constexpr double kDeg = M_PI / 180.0;

/// Uniform in [0, 1) from the top 53 bits (the same on every platform, unlike std::uniform_real_distribution).
inline double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
inline double uniform(std::mt19937_64& rng, double a, double b) { return a + (b - a) * unit(rng); }
/// Standard normal (Box-Muller, one value per two draws).
inline double gauss(std::mt19937_64& rng) {
  const double u1 = std::max(1e-12, unit(rng)), u2 = unit(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

/// World <- optical camera at position p (world, m) with yaw, pitch, roll (rad; camera_pose.h).
inline Eigen::Isometry3d poseAt(const Eigen::Vector3d& p, double yaw, double pitch, double roll) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = worldFromCameraRotation(yaw, pitch, roll);
  T.translation() = p;
  return T;
}

/// The floor's z-depth h / s of a pose prior at each pixel (NaN where the ray does not go down).
inline cv::Mat floorDepth(const CameraIntrinsics& k, const CameraPose& pose) {
  const Eigen::Vector3d g = gravityFromPitchRoll(pose.pitch, pose.roll);
  cv::Mat d(k.height, k.width, CV_32FC1);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const double s = g.dot(Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0));
      d.at<float>(v, u) = s > 0 ? static_cast<float>(pose.height / s) : std::numeric_limits<float>::quiet_NaN();
    }
  }
  return d;
}

/// Share of ALL pixels whose depth lies in [min_depth_m, max_depth_m] and lands on the floor (world z
/// within tolerance_m of 0) for a camera at T (world <- optical camera).
inline double floorFraction(const cv::Mat& depth, const CameraIntrinsics& k, const Eigen::Isometry3d& T,
                            double tolerance_m = 1e-3, double min_depth_m = 0.0,
                            double max_depth_m = std::numeric_limits<double>::infinity()) {
  int n = 0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const double z = depth.at<float>(v, u);
      if (!(std::isfinite(z) && z >= min_depth_m && z <= max_depth_m)) continue;
      const Eigen::Vector3d p = T * Eigen::Vector3d(z * (u - k.cx) / k.fx, z * (v - k.cy) / k.fy, z);
      n += std::abs(p.z()) < tolerance_m;
    }
  return static_cast<double>(n) / (depth.rows * depth.cols);
}

/// depth * exp(sigma N(0, 1)) per pixel: multiplicative noise, sigma in log depth.
inline cv::Mat withLogNoise(const cv::Mat& depth, double sigma, std::mt19937_64& rng) {
  cv::Mat d = depth.clone();
  for (int i = 0; i < d.rows * d.cols; ++i) d.at<float>(i) *= static_cast<float>(std::exp(sigma * gauss(rng)));
  return d;
}

struct RoomFrame {
  cv::Mat depth;  ///< ground-truth z-depth, m
  CameraIntrinsics k;
  CameraPose pose;  ///< the truth
};

/// Which views renderRoom draws: scene family seed (makeScene), camera height, pitch and roll ranges,
/// and the least share of pixels on the floor within the model range [1, 10] m (0: any view).
struct RoomViewOptions {
  std::uint64_t scene_seed = 16;
  double min_height_m = 0.6, max_height_m = 1.8;
  double min_pitch_deg = 60.0, max_pitch_deg = 100.0;
  double max_abs_roll_deg = 8.0;
  double min_floor_fraction = 0.0;  ///< floor within 2 cm, depth in [1, 10] m
  int width = 160, height = 120;
  double focal_px = 130.0;
};

/// A furnished generated room seen from a free position (0.3 m clearance), yaw uniform, pitch, roll
/// and height uniform in the options' ranges; views with too little floor are drawn again.
inline RoomFrame renderRoom(int scene_id, std::mt19937_64& rng, const RoomViewOptions& o = {}) {
  const Scene s = makeScene(o.scene_seed, scene_id);
  const Eigen::AlignedBox3d b = sceneFreeBounds(s);
  RoomFrame f;
  f.k = CameraIntrinsics::centred(o.width, o.height, o.focal_px);
  for (int tries = 0; tries < 100000; ++tries) {
    Eigen::Vector3d p(uniform(rng, b.min().x(), b.max().x()), uniform(rng, b.min().y(), b.max().y()),
                      uniform(rng, o.min_height_m, o.max_height_m));
    if (!isCameraPositionFree(s, p, 0.3)) continue;
    const double yaw = uniform(rng, -M_PI, M_PI);
    const double pitch = uniform(rng, o.min_pitch_deg, o.max_pitch_deg) * kDeg;
    const double roll = uniform(rng, -o.max_abs_roll_deg, o.max_abs_roll_deg) * kDeg;
    const Eigen::Isometry3d T = poseAt(p, yaw, pitch, roll);
    f.depth = renderFrame(s, f.k, T).depth;
    f.pose = poseFromWorldTransform(T);
    if (o.min_floor_fraction > 0 && floorFraction(f.depth, f.k, T, 0.02, 1.0, 10.0) < o.min_floor_fraction) continue;
    return f;
  }
  ADD_FAILURE() << "no free camera position in scene " << scene_id;
  return f;
}

}  // namespace test_support
}  // namespace pose_aware_depth
