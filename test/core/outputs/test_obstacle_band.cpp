// The gravity-aware obstacle band and the virtual scan on generated rooms, against the generator's own
// geometry: ground-truth depth from the renderer goes through ObstacleBand, and the truth is cast
// independently with castRay (horizontal rays through the band, kept where the camera sees them).
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/outputs/obstacle_band.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

namespace {

using pad::test_support::kDeg;
using pad::test_support::poseAt;
constexpr float kInf = std::numeric_limits<float>::infinity();

// The shipped models' resolution and the synthetic camera's focal length scaled to it.
const pad::CameraIntrinsics kK = pad::CameraIntrinsics::centred(160, 120, 150.0);

struct View {
  pad::Scene scene;
  Eigen::Isometry3d T_world_cam;
  pad::CameraPose pose;
  pad::RenderedFrame frame;
  double yaw = 0.0;
};

/// A free camera position at `height` in the scene (deterministic rejection sampling).
Eigen::Vector3d freePosition(const pad::Scene& s, double height, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(s);
  for (int i = 0; i < 100000; ++i) {
    const double x = b.min().x() + (b.max().x() - b.min().x()) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const double y = b.min().y() + (b.max().y() - b.min().y()) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const Eigen::Vector3d p(x, y, height);
    if (!pad::isCameraPositionFree(s, p, 0.4)) continue;
    // The truth's horizontal rays start on the camera's vertical line through the band: keep it out
    // of furniture (a ray cast from inside an object does not see that object).
    bool line_free = true;
    for (double z = 0.1; z < 1.95 && line_free; z += 0.05) line_free = pad::isCameraPositionFree(s, {x, y, z}, 0.05);
    if (line_free) return p;
  }
  ADD_FAILURE() << "no free position in scene " << s.scene_id;
  return Eigen::Vector3d(0, 0, height);
}

View makeView(int scene_id, double height, double yaw, double pitch, double roll, std::uint64_t seed = 1) {
  View v;
  v.scene = pad::makeScene(18, scene_id);
  // Face the room's centre (yaw = the offset from that direction), so the view is into the room.
  const Eigen::Vector3d p = freePosition(v.scene, height, seed);
  const Eigen::Vector3d c = pad::sceneFreeBounds(v.scene).center();
  v.yaw = std::atan2(c.y() - p.y(), c.x() - p.x()) + yaw;
  v.T_world_cam = poseAt(p, v.yaw, pitch, roll);
  v.pose = pad::poseFromWorldTransform(v.T_world_cam);
  v.frame = pad::renderFrame(v.scene, kK, v.T_world_cam);
  return v;
}

/// Nearest visible band point per scan bin, from the scene itself: rays cast from the camera through a
/// 3 x 3 grid inside every pixel (finer than the depth image), each hit placed with the full world pose
/// (world z = height above the floor; bearing and horizontal range from the world offset turned by the
/// camera's yaw only), so neither the prior's levelling nor the depth image enters the truth.
std::vector<float> truthScan(const View& v, const pad::VirtualScan& layout, const pad::ObstacleBandParams& p) {
  const Eigen::Matrix3d R_wc = v.T_world_cam.linear();
  const Eigen::Vector3d C = v.T_world_cam.translation();
  const Eigen::Matrix3d R_lw = Eigen::AngleAxisd(-v.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<float> out(layout.ranges.size(), kInf);
  const double edge0 = layout.angle_min - 0.5 * layout.angle_increment;
  for (int y = 0; y < kK.height; ++y) {
    for (int x = 0; x < kK.width; ++x) {
      for (int sy = 0; sy < 3; ++sy) {
        for (int sx = 0; sx < 3; ++sx) {
          const double u = x + (sx - 1) / 3.0, vv = y + (sy - 1) / 3.0;
          const Eigen::Vector3d d = R_wc * Eigen::Vector3d((u - kK.cx) / kK.fx, (vv - kK.cy) / kK.fy, 1.0);
          const pad::SceneHit h = pad::castRay(v.scene, C, d);
          if (!h.hit) continue;
          const Eigen::Vector3d P = C + h.t * d;
          if (P.z() < p.min_height_m || P.z() > p.max_height_m) continue;
          const Eigen::Vector3d q = R_lw * (P - C);
          const int i = static_cast<int>(std::floor((std::atan2(q.y(), q.x()) - edge0) / layout.angle_increment));
          if (i < 0 || i >= static_cast<int>(out.size())) continue;
          out[i] = std::min(out[i], static_cast<float>(std::hypot(q.x(), q.y())));
        }
      }
    }
  }
  return out;
}

struct ScanComparison {
  int both = 0, only_a = 0, only_b = 0;
  double median = 0.0, p90 = 0.0, max = 0.0;
  double within = 0.0;  // fraction of the compared bins within the tolerance
};

ScanComparison compare(const std::vector<float>& a, const std::vector<float>& b, double tol) {
  ScanComparison c;
  std::vector<double> e;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool fa = std::isfinite(a[i]), fb = std::isfinite(b[i]);
    if (fa && fb) e.push_back(std::abs(a[i] - b[i]));
    c.only_a += fa && !fb;
    c.only_b += fb && !fa;
  }
  c.both = static_cast<int>(e.size());
  if (e.empty()) return c;
  std::sort(e.begin(), e.end());
  c.median = e[e.size() / 2];
  c.p90 = e[e.size() * 9 / 10];
  c.max = e.back();
  c.within = static_cast<double>(std::count_if(e.begin(), e.end(), [&](double x) { return x <= tol; })) /
                       static_cast<double>(e.size());
  return c;
}

/// World heights of the band points (level frame -> world via the full camera pose, not the prior).
std::vector<double> worldHeights(const View& v, const std::vector<Eigen::Vector3f>& pts) {
  const Eigen::Matrix3d R_wl = v.T_world_cam.linear() * pad::levelFromCameraRotation(v.pose).transpose();
  std::vector<double> z;
  for (const auto& q : pts) z.push_back((R_wl * q.cast<double>() + v.T_world_cam.translation()).z());
  return z;
}

}  // namespace

TEST(ObstacleBand, LevelFrameIsGravityAlignedWithForwardX) {
  const pad::CameraPose pose{70 * kDeg, 15 * kDeg, 1.2};
  const Eigen::Matrix3d R = pad::levelFromCameraRotation(pose);
  // Gravity in the camera frame maps to level -z.
  EXPECT_LT((R * pad::gravityFromPitchRoll(pose.pitch, pose.roll) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  // The optical axis lies in the level x-z plane, forward (x > 0) for a camera not looking straight down.
  const Eigen::Vector3d f = R * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(f.y(), 0.0, 1e-12);
  EXPECT_GT(f.x(), 0.0);
  EXPECT_NEAR(std::atan2(-f.z(), f.x()), 20 * kDeg, 1e-12);  // looking 20 deg below the horizon
}

TEST(ObstacleBand, BadParametersAreErrors) {
  pad::ObstacleBandParams p;
  p.min_height_m = 1.0;
  p.max_height_m = 1.0;
  try {
    pad::ObstacleBand band(p);
    FAIL() << "min == max accepted";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("obstacle_min_height_m"), std::string::npos) << e.what();
  }
  p.min_height_m = 2.0;
  EXPECT_THROW(pad::ObstacleBand{p}, pad::InputError);
  p.min_height_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(pad::ObstacleBand{p}, pad::InputError);
  p = {};
  p.range_max_m = 0.0;
  EXPECT_THROW(pad::ObstacleBand{p}, pad::InputError);
  p = {};
  p.scan_bins = -1;
  EXPECT_THROW(pad::ObstacleBand{p}, pad::InputError);
  EXPECT_TRUE(pad::ObstacleBandParams{}.problem().empty());
}

TEST(ObstacleBand, BadInputIsAnError) {
  pad::ObstacleBand band;
  std::vector<Eigen::Vector3f> pts;
  EXPECT_THROW(band.compute(cv::Mat(120, 160, CV_64FC1, cv::Scalar(1.0)), kK, {}, &pts, nullptr), pad::InputError);
  EXPECT_THROW(band.compute(cv::Mat(60, 80, CV_32FC1, cv::Scalar(1.0f)), kK, {}, &pts, nullptr), pad::InputError);
  pad::CameraPose nan_pose{std::numeric_limits<double>::quiet_NaN(), 0.0, 1.0};
  EXPECT_THROW(band.compute(cv::Mat(120, 160, CV_32FC1, cv::Scalar(1.0f)), kK, nan_pose, &pts, nullptr),
               pad::InputError);
}

// NaN, +inf, 0 and negative depth never become obstacles; the scan then has no return anywhere.
TEST(ObstacleBand, InvalidDepthIsNeverAnObstacle) {
  const pad::CameraPose level{90 * kDeg, 0.0, 1.0};
  cv::Mat depth(kK.height, kK.width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  depth.colRange(0, 40).setTo(kInf);
  depth.colRange(40, 80).setTo(0.0f);
  depth.colRange(80, 120).setTo(-2.0f);
  pad::ObstacleBand band;
  std::vector<Eigen::Vector3f> pts{{1, 2, 3}};
  pad::VirtualScan scan;
  band.compute(depth, kK, level, &pts, &scan);
  EXPECT_TRUE(pts.empty());
  // floor(2 atan(80 / 150) * 150) bins: as wide as the central column's angle.
  ASSERT_EQ(scan.ranges.size(), static_cast<std::size_t>(std::floor(2.0 * std::atan(80.0 / 150.0) * 150.0)));
  for (float r : scan.ranges) EXPECT_EQ(r, kInf);
  // A wall 2 m ahead fills the scan: one finite return per bin, left edge = positive bearings.
  depth.setTo(2.0f);
  band.compute(depth, kK, level, &pts, &scan);
  EXPECT_GT(pts.size(), 0u);
  EXPECT_NEAR(scan.angle_max, std::atan(80.0 / 150.0) - 0.5 * scan.angle_increment, 1e-6);
  EXPECT_NEAR(scan.angle_min, -scan.angle_max, 1e-6);
  // Exact expectation: for a level camera, column u has bearing atan(-x_u) (x_u = (u - cx) / fx) in
  // every row, and the wall point's horizontal range is 2 sqrt(1 + x_u^2); each bin holds the nearest
  // of its columns. Float rounding: measured < 1e-6 m; bound 1e-5 m.
  std::vector<float> expected(scan.ranges.size(), kInf);
  const double edge0 = scan.angle_min - 0.5 * scan.angle_increment;
  for (int u = 0; u < kK.width; ++u) {
    const double x = (u - kK.cx) / kK.fx;
    const int i = static_cast<int>(std::floor((std::atan(-x) - edge0) / scan.angle_increment));
    ASSERT_GE(i, 0);
    ASSERT_LT(i, static_cast<int>(expected.size()));
    expected[i] = std::min(expected[i], static_cast<float>(2.0 * std::sqrt(1.0 + x * x)));
  }
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    ASSERT_TRUE(std::isfinite(scan.ranges[i])) << "bin " << i << " has no column";
    EXPECT_NEAR(scan.ranges[i], expected[i], 1e-5) << i;
  }
}

// No floor point passes: every band point is at least min_height_m above the real floor (heights from
// the renderer's full camera pose, not the prior), and masking the floor pixels out (found from the
// renderer's geometry) changes nothing. For a level camera and one pitched 25 deg down, which sees
// much floor.
TEST(ObstacleBand, NoFloorPointsLevelAndPitched) {
  for (double pitch_deg : {90.0, 65.0}) {
    for (int scene_id : {0, 1, 2}) {
      const View v = makeView(scene_id, 1.3, 0.2 * (scene_id - 1), pitch_deg * kDeg, 0.0, 7 + scene_id);
      pad::ObstacleBandParams p;
      pad::ObstacleBand band(p);
      std::vector<Eigen::Vector3f> pts, pts_masked;
      band.compute(v.frame.depth, kK, v.pose, &pts, nullptr);
      // Floor pixels: world height of the rendered point below 1 cm.
      cv::Mat masked = v.frame.depth.clone();
      int floor_pixels = 0;
      for (int y = 0; y < kK.height; ++y) {
        for (int x = 0; x < kK.width; ++x) {
          const float z = masked.at<float>(y, x);
          const Eigen::Vector3d pc(z * (x - kK.cx) / kK.fx, z * (y - kK.cy) / kK.fy, z);
          if ((v.T_world_cam * pc).z() < 0.01) {
            masked.at<float>(y, x) = std::numeric_limits<float>::quiet_NaN();
            ++floor_pixels;
          }
        }
      }
      band.compute(masked, kK, v.pose, &pts_masked, nullptr);
      SCOPED_TRACE("pitch " + std::to_string(pitch_deg) + " scene " + std::to_string(scene_id));
      EXPECT_GT(floor_pixels, pitch_deg < 80 ? 3000 : 1000);  // the floor is in view
      EXPECT_GT(pts.size(), 2000u);
      EXPECT_EQ(pts.size(), pts_masked.size());
      double min_z = 1e9, max_z = -1e9;
      for (double z : worldHeights(v, pts)) {
        min_z = std::min(min_z, z);
        max_z = std::max(max_z, z);
      }
      std::printf("[ floor ] pitch %.0f scene %d: %d floor pixels, %zu band points, world heights %.6f - %.6f m\n",
                  pitch_deg, scene_id, floor_pixels, pts.size(), min_z, max_z);
      // Float rounding of depth and rotation only: band ends overshot by < 1e-6 m (measured); bound 1e-4 m.
      EXPECT_GE(min_z, p.min_height_m - 1e-4);
      EXPECT_LE(max_z, p.max_height_m + 1e-4);
    }
  }
}

// Scan from ground-truth depth vs the generator's truth (truthScan: rays through a 3 x 3 sub-pixel
// grid, placed with the full world pose), level and pitched 15 deg down. The scan samples one ray per
// pixel, the truth nine, so they differ where a thin or distant edge falls between pixel centres.
// Measured over 3 scenes x 2 pitches: median error 0.2-6.1 mm, 91-100 % of bins within 5 cm, a few
// outliers up to 3.8 m at object edges, no bin with a return on one side only. Bounds: median < 1.5 cm,
// >= 85 % of bins within 5 cm, fewer than 8 one-sided bins.
TEST(ObstacleBand, ScanMatchesGeneratorTruth) {
  for (double pitch_deg : {90.0, 75.0}) {
    for (int scene_id : {0, 1, 2}) {
      const View v = makeView(scene_id, 1.2, -0.3 + 0.3 * scene_id, pitch_deg * kDeg, 0.0, 3 + scene_id);
      pad::ObstacleBandParams p;
      pad::ObstacleBand band(p);
      pad::VirtualScan scan;
      band.compute(v.frame.depth, kK, v.pose, nullptr, &scan);
      const std::vector<float> truth = truthScan(v, scan, p);
      const ScanComparison c = compare(scan.ranges, truth, 0.05);
      SCOPED_TRACE("pitch " + std::to_string(pitch_deg) + " scene " + std::to_string(scene_id));
      std::printf("[ scan vs truth ] pitch %.0f scene %d: %d bins compared, median %.4f m, p90 %.4f m, max %.3f m, "
                  "within 5 cm %.3f, scan-only %d, truth-only %d\n",
                  pitch_deg, scene_id, c.both, c.median, c.p90, c.max, c.within, c.only_a, c.only_b);
      EXPECT_GT(c.both, 140);
      EXPECT_LT(c.median, 0.015);
      EXPECT_GE(c.within, 0.85);
      EXPECT_LT(c.only_a + c.only_b, 8);
    }
  }
}

// A camera rolled by 20 deg sees the same obstacles as a level one at the same place: the scans agree
// bin by bin (where both have a return; the rolled view's field of view covers the band a little
// differently, so some bins see another nearest object). A fixed band of image rows (the centre rows,
// bearing from the column, as a row-cutting converter does) does not. Measured (3 scenes): our median
// difference 3-9 mm with 83-95 % of the bins within 5 cm; the row band 36-58 % within 5 cm. Bounds:
// median < 2 cm, >= 75 % within 5 cm, and the row band at least 0.2 below ours in that fraction.
TEST(ObstacleBand, RolledCameraGivesTheLevelScan) {
  for (int scene_id : {0, 1, 2}) {
    const View level = makeView(scene_id, 1.0, 0.4 - 0.3 * scene_id, 90 * kDeg, 0.0, 11 + scene_id);
    View rolled = level;
    rolled.T_world_cam = poseAt(level.T_world_cam.translation(), level.yaw, 90 * kDeg, 20 * kDeg);
    rolled.pose = pad::poseFromWorldTransform(rolled.T_world_cam);
    rolled.frame = pad::renderFrame(rolled.scene, kK, rolled.T_world_cam);
    ASSERT_NEAR(rolled.pose.roll, 20 * kDeg, 1e-9);

    pad::ObstacleBand band;
    pad::VirtualScan a, b;
    band.compute(level.frame.depth, kK, level.pose, nullptr, &a);
    band.compute(rolled.frame.depth, kK, rolled.pose, nullptr, &b);
    const ScanComparison ours = compare(a.ranges, b.ranges, 0.05);

    // Row band: rows cy +- 2, range from the column's ray in the optical x-z plane.
    auto rowBand = [&](const cv::Mat& depth) {
      std::vector<float> r(a.ranges.size(), kInf);
      for (int y = 58; y <= 62; ++y) {
        for (int x = 0; x < kK.width; ++x) {
          const float z = depth.at<float>(y, x);
          const double xr = (x - kK.cx) / kK.fx;
          const double bearing = std::atan(-xr);
          const int i = static_cast<int>((bearing - (a.angle_min - 0.5 * a.angle_increment)) / a.angle_increment);
          if (i < 0 || i >= static_cast<int>(r.size()) || !std::isfinite(z)) continue;
          r[i] = std::min(r[i], static_cast<float>(z * std::sqrt(1.0 + xr * xr)));
        }
      }
      return r;
    };
    const ScanComparison rows = compare(rowBand(level.frame.depth), rowBand(rolled.frame.depth), 0.05);
    std::printf("[ rolled vs level ] scene %d: band %d bins, median %.4f m, within 5 cm %.3f, one-sided %d; "
                "row band median %.4f m, within 5 cm %.3f\n",
                scene_id, ours.both, ours.median, ours.within, ours.only_a + ours.only_b, rows.median,
                rows.within);
    SCOPED_TRACE("scene " + std::to_string(scene_id));
    EXPECT_GT(ours.both, 100);
    EXPECT_LT(ours.median, 0.02);
    EXPECT_GE(ours.within, 0.75);
    EXPECT_LT(rows.within, ours.within - 0.2);
  }
}

// Outputs are optional and independent: the scan alone equals the scan computed with the cloud.
TEST(ObstacleBand, OutputsAreIndependent) {
  const View v = makeView(0, 1.2, 0.0, 80 * kDeg, 5 * kDeg);
  pad::ObstacleBand band;
  pad::VirtualScan s1, s2;
  std::vector<Eigen::Vector3f> pts;
  band.compute(v.frame.depth, kK, v.pose, &pts, &s1);
  band.compute(v.frame.depth, kK, v.pose, nullptr, &s2);
  EXPECT_EQ(s1.ranges, s2.ranges);
  band.compute(v.frame.depth, kK, v.pose, nullptr, nullptr);  // nothing asked: no work, no error
  pad::ObstacleBandParams p;
  p.scan_bins = 90;
  p.range_max_m = 3.0;
  pad::ObstacleBand coarse(p);
  coarse.compute(v.frame.depth, kK, v.pose, nullptr, &s2);
  ASSERT_EQ(s2.ranges.size(), 90u);
  for (float r : s2.ranges) EXPECT_TRUE(r == kInf || r <= 3.0f);
}
