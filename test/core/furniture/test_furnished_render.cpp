// The Embree renderer against an analytic scene (a closed 4 x 4 x 3 m box room and a 1 m cube
// model): every pixel's z-depth equals the ray's analytic first hit to 1e-4 m, for a level and a
// tilted camera; the outside seen through an opening has no depth (NaN); and frames are
// byte-identical for any thread count and run.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "furniture_fixtures.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_render.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {
namespace {

using furniture_test::boxLibrary;

ShellQuad quad(const Eigen::Vector3d& c, const Eigen::Vector3d& s, const Eigen::Vector3d& t, bool outside = false) {
  ShellQuad q;
  q.corner = c;
  q.edge_s = s;
  q.edge_t = t;
  q.outside = outside;
  return q;
}

/// Room [-2, 2] x [-2, 2] x [0, 3] (quads facing in), the cube model centred at (1, 0) on the floor,
/// and an "outside" patch in front of the wall x = 2.
FurnishedRoom analyticRoom() {
  FurnishedRoom r;
  r.ceiling_m = 3.0;
  r.parts.push_back({Eigen::AlignedBox2d(Eigen::Vector2d(-2, -2), Eigen::Vector2d(2, 2)), RoomKind::kLiving});
  const double L = 4.0, C = 3.0;
  r.shell.push_back(quad({-2, -2, 0}, {L, 0, 0}, {0, L, 0}));   // floor, up
  r.shell.push_back(quad({-2, 2, C}, {L, 0, 0}, {0, -L, 0}));   // ceiling, down
  r.shell.push_back(quad({-2, -2, 0}, {0, L, 0}, {0, 0, C}));   // x = -2, +x
  r.shell.push_back(quad({2, 2, 0}, {0, -L, 0}, {0, 0, C}));    // x = 2, -x
  r.shell.push_back(quad({2, -2, 0}, {-L, 0, 0}, {0, 0, C}));   // y = -2, +y
  r.shell.push_back(quad({-2, 2, 0}, {L, 0, 0}, {0, 0, C}));    // y = 2, -y
  r.shell.push_back(quad({1.9, -1.0, 1.4}, {0, -0.8, 0}, {0, 0, 0.8}, true));  // the outside, facing -x
  r.shell_materials.emplace_back();
  PlacedPiece cube;
  cube.model = 0;
  cube.position = Eigen::Vector3d(1.0, 0.0, 0.0);
  cube.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(0.5, -0.5, 0.0), Eigen::Vector3d(1.5, 0.5, 1.0));
  r.pieces.push_back(cube);
  RoomLight l;
  l.position = Eigen::Vector3d(0.0, 1.0, 2.8);
  r.lights.push_back(l);
  return r;
}

/// First hit of o + t d in the analytic room (t > 0): the cube's entering face, the room's planes; the
/// outside patch; NaN where it is the outside.
double analyticDepth(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  bool outside = false;
  // Room: the planes the ray leaves through.
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) continue;
    const double lo = a < 2 ? -2.0 : 0.0, hi = a < 2 ? 2.0 : 3.0;
    const double t = ((d[a] > 0 ? hi : lo) - o[a]) / d[a];
    if (t > 0 && t < best) best = t;
  }
  // Cube: slab test.
  const Eigen::Vector3d bmin(0.5, -0.5, 0.0), bmax(1.5, 0.5, 1.0);
  double tn = -1e300, tf = 1e300;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < bmin[a] || o[a] > bmax[a]) tn = 1e301;
      continue;
    }
    double t0 = (bmin[a] - o[a]) / d[a], t1 = (bmax[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    tn = std::max(tn, t0);
    tf = std::min(tf, t1);
  }
  if (tn <= tf && tn > 0 && tn < best) best = tn;
  // The outside patch x = 1.9, y in [-1.8, -1.0], z in [1.4, 2.2].
  if (d.x() > 0) {
    const double t = (1.9 - o.x()) / d.x();
    const Eigen::Vector3d p = o + t * d;
    if (t > 0 && t < best && p.y() >= -1.8 && p.y() <= -1.0 && p.z() >= 1.4 && p.z() <= 2.2) {
      best = t;
      outside = true;
    }
  }
  return outside ? std::numeric_limits<double>::quiet_NaN() : best;
}

struct Checked {
  double max_error = 0.0;
  int cube = 0, outside = 0, nan_mismatch = 0;
};

Checked compare(const cv::Mat& depth, const CameraIntrinsics& k, const Eigen::Isometry3d& T) {
  Checked c;
  const Eigen::Matrix3d R = T.linear();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double want = analyticDepth(T.translation(), d);
      const float got = depth.at<float>(v, u);
      // Pixels within 2 mm of an edge of the cube or the patch may fall either side in float.
      if (std::isnan(want) != std::isnan(got)) {
        ++c.nan_mismatch;
        continue;
      }
      if (std::isnan(want)) {
        ++c.outside;
        continue;
      }
      const Eigen::Vector3d p = T.translation() + want * d;
      if (p.x() > 0.499 && p.x() < 1.501 && std::abs(p.y()) < 0.501 && p.z() < 1.001) ++c.cube;
      c.max_error = std::max(c.max_error, std::abs(static_cast<double>(got) - want));
    }
  }
  return c;
}

Eigen::Isometry3d camera(const Eigen::Vector3d& p, double yaw, double pitch, double roll) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = worldFromCameraRotation(yaw, pitch, roll);
  T.translation() = p;
  return T;
}

TEST(FurnishedRender, DepthEqualsTheAnalyticSceneToATenthOfAMillimetre) {
  const AssetLibrary lib = boxLibrary({{"Cube", "Miscellaneous", 100, 100, 100}});
  ASSERT_EQ(lib.models.size(), 1u);
  const FurnitureRenderer renderer(lib);
  const auto scene = renderer.prepare(analyticRoom());
  const CameraIntrinsics k = CameraIntrinsics::centred(96, 72, 70.0);
  // Level camera 1.5 m in front of the cube's face: every cube pixel has z-depth 1.5 exactly.
  const Eigen::Isometry3d level = camera({-1.0, 0.0, 0.5}, 0.0, M_PI / 2, 0.0);
  const RenderedFrame f = renderer.render(*scene, k, level);
  EXPECT_NEAR(f.depth.at<float>(36, 48), 1.5f, 1e-5f);
  Checked c = compare(f.depth, k, level);
  EXPECT_LT(c.max_error, 1e-4);  // measured: ~1e-6 m (float rays)
  EXPECT_GT(c.cube, 1000);
  EXPECT_GT(c.outside, 20);
  EXPECT_LE(c.nan_mismatch, 4);  // only pixels on the patch's border
  // A tilted, rolled, turned camera.
  const Eigen::Isometry3d tilted = camera({-1.2, 0.8, 1.6}, -0.35, 1.2, 0.2);
  const RenderedFrame g = renderer.render(*scene, k, tilted);
  c = compare(g.depth, k, tilted);
  EXPECT_LT(c.max_error, 1e-4);
  EXPECT_GT(c.cube, 300);
  EXPECT_LE(c.nan_mismatch, 4);
  // The outside is lit sky, not black.
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
      if (std::isnan(f.depth.at<float>(v, u))) EXPECT_GT(f.rgb.at<cv::Vec3b>(v, u)[2], 100) << u << "," << v;
}

TEST(FurnishedRender, SameBytesForAnyThreadCountAndRun) {
  const AssetLibrary lib = furniture_test::roomLibrary();
  const FurnitureRenderer renderer(lib);
  const FurnishedRoom room = composeFurnishedRoom(lib, 2, 4);
  const auto scene = renderer.prepare(room);
  const CameraIntrinsics k = CameraIntrinsics::centred(80, 60, 60.0);
  const Eigen::Vector2d c = room.parts[0].rect.center();
  const Eigen::Isometry3d T = camera({c.x(), c.y(), 1.4}, 0.7, 1.4, 0.1);
  RenderOptions o;
  o.noise_sigma = 2.0;
  o.frame_id = 9;
  o.threads = 1;
  const RenderedFrame a = renderer.render(*scene, k, T, o);
  o.threads = 3;
  const RenderedFrame b = renderer.render(*scene, k, T, o);
  const auto scene2 = renderer.prepare(composeFurnishedRoom(lib, 2, 4));
  o.threads = 2;
  const RenderedFrame d = renderer.render(*scene2, k, T, o);
  for (const RenderedFrame* x : {&b, &d}) {
    EXPECT_EQ(cv::countNonZero(cv::Mat(a.rgb != x->rgb).reshape(1)), 0);
    cv::Mat diff = (a.depth != x->depth) & (a.depth == a.depth);  // NaN != NaN: compare the valid ones
    EXPECT_EQ(cv::countNonZero(diff), 0);
    EXPECT_EQ(cv::countNonZero(a.depth != a.depth), cv::countNonZero(x->depth != x->depth));
  }
  // The frame is lit and textured, not flat: its pixels span a range of levels.
  double lo, hi;
  cv::minMaxLoc(a.rgb.reshape(1), &lo, &hi);
  EXPECT_GT(hi - lo, 60);
  o.frame_id = 10;
  const RenderedFrame e = renderer.render(*scene, k, T, o);
  EXPECT_GT(cv::countNonZero(cv::Mat(a.rgb != e.rgb).reshape(1)), 0);  // other frame id: other noise
}

TEST(FurnishedRender, RejectsBadCamerasAndForeignScenes) {
  const AssetLibrary lib = boxLibrary({{"Cube", "Miscellaneous", 100, 100, 100}});
  const FurnitureRenderer renderer(lib), other(lib);
  const auto scene = renderer.prepare(analyticRoom());
  const CameraIntrinsics k = CameraIntrinsics::centred(32, 24, 30.0);
  Eigen::Isometry3d T = camera({0, 0, 1}, 0, M_PI / 2, 0);
  EXPECT_THROW(other.render(*scene, k, T), InputError);
  T.linear() *= 2.0;
  EXPECT_THROW(renderer.render(*scene, k, T), InputError);
  CameraIntrinsics bad = k;
  bad.fx = -1;
  EXPECT_THROW(renderer.render(*scene, bad, camera({0, 0, 1}, 0, M_PI / 2, 0)), InputError);
  FurnishedRoom r = analyticRoom();
  r.pieces[0].model = 5;  // the library has one model
  EXPECT_THROW(renderer.prepare(r), InputError);
}

}  // namespace
}  // namespace pose_aware_depth
