// Perspective-aware data augmentation (PDA) against analytic geometry: a box room (floor z = 0,
// ceiling z = 3, four walls, optionally a box of furniture) is ray-cast here in the test, view 1 and
// view 2 share the camera centre and differ by a known rotation R, and PDA of view 1 by R must
// reproduce view 2. Plus the exactness, sign, no-blending, mask, determinism and bad-input contracts.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <initializer_list>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/core/base/random_draws.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Box {
  Eigen::Vector3d lo, hi;
};

// Distance t along w (t is z-depth because the camera ray has r_z = 1) to the inside of the shell.
double castShellFromInside(const Eigen::Vector3d& c, const Eigen::Vector3d& w, const Box& shell) {
  double t = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (w[i] > 0) t = std::min(t, (shell.hi[i] - c[i]) / w[i]);
    if (w[i] < 0) t = std::min(t, (shell.lo[i] - c[i]) / w[i]);
  }
  return t;
}

// Slab test for a solid box seen from outside; +inf when missed.
double castBoxFromOutside(const Eigen::Vector3d& c, const Eigen::Vector3d& w, const Box& box) {
  double t_in = -std::numeric_limits<double>::infinity(), t_out = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (w[i] == 0.0) {
      if (c[i] < box.lo[i] || c[i] > box.hi[i]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double t0 = (box.lo[i] - c[i]) / w[i], t1 = (box.hi[i] - c[i]) / w[i];
    if (t0 > t1) std::swap(t0, t1);
    t_in = std::max(t_in, t0);
    t_out = std::min(t_out, t1);
  }
  if (t_in > t_out || t_in <= 0.0) return std::numeric_limits<double>::infinity();
  return t_in;
}

// A smooth colour field in the world, continuous across the room's edges, so bilinear RGB resampling
// error stays small everywhere.
cv::Vec3b colourAt(const Eigen::Vector3d& p) {
  auto ch = [](double x) { return cv::saturate_cast<uchar>(128.0 + 90.0 * std::sin(x)); };
  return cv::Vec3b(ch(1.3 * p.x() + 0.4), ch(1.1 * p.y() - 0.2), ch(1.7 * p.z() + 1.0));
}

struct Room {
  Box shell{Eigen::Vector3d(-2.5, -3.0, 0.0), Eigen::Vector3d(4.0, 2.2, 3.0)};
  std::vector<Box> furniture;
};

// `surface` (optional) receives a CV_32SC1 label of the face each pixel sees (shell face 0-5, furniture
// box i face 6 + 6 i + ...), so tests can tell creases and occlusion edges from flat surfaces.
pad::RgbdSample render(const Room& room, const pad::CameraIntrinsics& k, const Eigen::Vector3d& centre,
                       const Eigen::Matrix3d& R_world_cam, cv::Mat* surface = nullptr) {
  pad::RgbdSample s;
  if (surface != nullptr) surface->create(k.height, k.width, CV_32SC1);
  s.intrinsics = k;
  s.rgb.create(k.height, k.width, CV_8UC3);
  s.depth.create(k.height, k.width, CV_32FC1);
  const Eigen::Matrix3d kinv = k.Kinv();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d w = R_world_cam * (kinv * Eigen::Vector3d(u, v, 1.0));
      double t = castShellFromInside(centre, w, room.shell);
      int box = -1;
      for (std::size_t i = 0; i < room.furniture.size(); ++i) {
        const double tb = castBoxFromOutside(centre, w, room.furniture[i]);
        if (tb < t) {
          t = tb;
          box = static_cast<int>(i);
        }
      }
      s.depth.at<float>(v, u) = static_cast<float>(t);
      const Eigen::Vector3d p = centre + t * w;
      s.rgb.at<cv::Vec3b>(v, u) = colourAt(p);
      if (surface != nullptr) {
        // The face is the axis whose plane the hit point lies on (closest of the six).
        const Box& b = box < 0 ? room.shell : room.furniture[box];
        int face = 0;
        double best = std::numeric_limits<double>::infinity();
        for (int i = 0; i < 3; ++i) {
          for (int side = 0; side < 2; ++side) {
            const double e = std::abs(p[i] - (side ? b.hi[i] : b.lo[i]));
            if (e < best) {
              best = e;
              face = 2 * i + side;
            }
          }
        }
        surface->at<int>(v, u) = 6 * (box + 1) + face;
      }
    }
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_world_cam;
  T.translation() = centre;
  s.pose = pad::poseFromWorldTransform(T);
  return s;
}

// Off-centre principal point on purpose: nothing may assume cx = (W - 1) / 2.
pad::CameraIntrinsics testIntrinsics() {
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 290.0);
  k.fy = 295.0;
  k.cx = 163.2;
  k.cy = 117.7;
  return k;
}

const Eigen::Vector3d kCentre(0.2, -0.3, 1.45);

struct Comparison {
  int valid = 0;           // pixels PDA marks valid with finite depth
  int within = 0;          // of those, |rel err| <= 0.5 %
  double max_rel = 0.0;
  // Max relative error where the true view sees one face within 2 px and q lies at least one pixel
  // inside the source (in the outer half pixel the nearest fallback extrapolates by up to 0.5 px).
  double max_rel_flat = 0.0;
  double mean_abs_rgb = 0.0;   // over valid pixels, grey levels per channel
  double max_abs_rgb = 0.0;
  int far_from_edges_bad = 0;  // > 0.5 % error although no depth edge within 2 px of the truth
};

Comparison compare(const pad::PdaResult& result, const pad::RgbdSample& truth, const cv::Mat& surface) {
  const pad::RgbdSample& pda = result.sample;
  const cv::Mat map = pad::pdaSourceMap(pda.intrinsics, result.rotation);
  Comparison c;
  double rgb_sum = 0.0;
  int rgb_n = 0;
  const int W = truth.depth.cols, H = truth.depth.rows;
  auto nearEdge = [&](int u, int v) {
    const float z = truth.depth.at<float>(v, u);
    for (int dv = -2; dv <= 2; ++dv) {
      for (int du = -2; du <= 2; ++du) {
        const int x = std::clamp(u + du, 0, W - 1), y = std::clamp(v + dv, 0, H - 1);
        const float n = truth.depth.at<float>(y, x);
        if (std::max(n, z) > 1.05f * std::min(n, z)) return true;
      }
    }
    return false;
  };
  auto flat = [&](int u, int v) {
    const int f = surface.at<int>(v, u);
    for (int dv = -2; dv <= 2; ++dv) {
      for (int du = -2; du <= 2; ++du) {
        const int x = std::clamp(u + du, 0, W - 1), y = std::clamp(v + dv, 0, H - 1);
        if (surface.at<int>(y, x) != f) return false;
      }
    }
    return true;
  };
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      if (pda.valid.at<uchar>(v, u) != 255) continue;
      const float z = pda.depth.at<float>(v, u), t = truth.depth.at<float>(v, u);
      for (int ch = 0; ch < 3; ++ch) {
        const double e = std::abs(pda.rgb.at<cv::Vec3b>(v, u)[ch] - truth.rgb.at<cv::Vec3b>(v, u)[ch]);
        rgb_sum += e;
        c.max_abs_rgb = std::max(c.max_abs_rgb, e);
        ++rgb_n;
      }
      if (!std::isfinite(z)) continue;
      ++c.valid;
      const double rel = std::abs(z - t) / t;
      c.max_rel = std::max(c.max_rel, rel);
      const cv::Vec2f q = map.at<cv::Vec2f>(v, u);
      const bool interior = q[0] >= 0.5f && q[0] <= W - 1.5f && q[1] >= 0.5f && q[1] <= H - 1.5f;
      if (flat(u, v) && interior) c.max_rel_flat = std::max(c.max_rel_flat, rel);
      if (rel <= 0.005) {
        ++c.within;
      } else if (!nearEdge(u, v)) {
        ++c.far_from_edges_bad;
      }
    }
  }
  c.mean_abs_rgb = rgb_n ? rgb_sum / rgb_n : 0.0;
  return c;
}

bool bitIdentical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int v = 0; v < a.rows; ++v) {
    if (std::memcmp(a.ptr(v), b.ptr(v), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

// Expects InputError whose message contains every fragment.
void expectInputError(const std::function<void()>& f, std::initializer_list<const char*> fragments) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown";
  } catch (const pad::InputError& e) {
    const std::string m = e.what();
    for (const char* frag : fragments) {
      EXPECT_NE(m.find(frag), std::string::npos) << "message '" << m << "' lacks '" << frag << "'";
    }
  }
}

pad::RgbdSample noiseSample(std::uint64_t seed, int W = 64, int H = 48) {
  std::mt19937_64 rng(seed);
  pad::RgbdSample s;
  s.intrinsics = pad::CameraIntrinsics::centred(W, H, 60.0);
  s.rgb.create(H, W, CV_8UC3);
  s.depth.create(H, W, CV_32FC1);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      for (int ch = 0; ch < 3; ++ch) s.rgb.at<cv::Vec3b>(v, u)[ch] = static_cast<uchar>(rng() & 255);
      s.depth.at<float>(v, u) = (rng() % 10 == 0) ? kNaN : static_cast<float>(pad::uniformDraw(rng, 0.5, 9.0));
    }
  }
  s.pose = pad::CameraPose{85 * kDeg, -3 * kDeg, 1.3};
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Geometry: PDA of view 1 by R = view 2.
// ---------------------------------------------------------------------------------------------------

TEST(PdaGeometry, EmptyBoxRoomMatchesRenderedRotatedView) {
  const Room room;
  const pad::CameraIntrinsics k = testIntrinsics();
  const Eigen::Matrix3d R1 = pad::worldFromCameraRotation(0.3, 80 * kDeg, 3 * kDeg);
  const pad::RgbdSample view1 = render(room, k, kCentre, R1);
  // Several rotations up to the paper's s = 0.1 rad on every axis, signs mixed.
  const pad::PdaAngles cases[] = {{0.07, -0.05, 0.09}, {-0.1, 0.1, -0.1}, {0.1, 0.0, 0.0}, {0.0, 0.0, -0.1}};
  for (const pad::PdaAngles& ang : cases) {
    const Eigen::Matrix3d R = pad::pdaRotation(ang);
    // p_old = R p_new: camera-2 coordinates map to camera-1 coordinates by R, so R_w2 = R_w1 R.
    cv::Mat surface;
    const pad::RgbdSample view2 = render(room, k, kCentre, R1 * R, &surface);
    const pad::PdaResult pda = pad::applyPerspectiveAugmentation(view1, ang);
    const Comparison c = compare(pda, view2, surface);
    // Measured over the four rotations: 100 % of 58.7k-73.1k valid pixels within 0.5 %; max relative
    // error 3.9e-3, always in the outer half pixel of the source, where the nearest-pixel fallback
    // stands in for bilinear (up to half a pixel of the floor's depth gradient); on flat faces with q
    // at least one pixel inside the source 2.7e-5 (the curvature of the ray distance over a pixel).
    // RGB: mean |d| 0.10 grey level, max 2. Bounds: 99.9 % within 0.5 %, max 6e-3, flat 1e-4, RGB mean
    // 0.5 and max 4.
    EXPECT_GT(c.valid, 0.7 * k.width * k.height);
    EXPECT_GE(c.within, 0.999 * c.valid) << "a " << ang.a << " b " << ang.b << " c " << ang.c;
    EXPECT_LT(c.max_rel, 0.006);
    EXPECT_LT(c.max_rel_flat, 1e-4);
    EXPECT_LT(c.mean_abs_rgb, 0.5);
    EXPECT_LE(c.max_abs_rgb, 4.0);
    std::printf("[ measured ] empty room, angles (%.2f, %.2f, %.2f): %d valid, %.4f %% within 0.5 %%, "
                "max rel %.2e (flat faces %.2e), RGB mean %.3f max %.0f\n",
                ang.a, ang.b, ang.c, c.valid, 100.0 * c.within / c.valid, c.max_rel, c.max_rel_flat,
                c.mean_abs_rgb, c.max_abs_rgb);
    // The pose change g' = R^T g is the pose of view 2 computed from its world transform.
    EXPECT_NEAR(pda.sample.pose.pitch, view2.pose.pitch, 1e-12);
    EXPECT_NEAR(pda.sample.pose.roll, view2.pose.roll, 1e-12);
    EXPECT_EQ(pda.sample.pose.height, view1.pose.height);
    EXPECT_NEAR(view2.pose.height, view1.pose.height, 1e-15);
    // Intrinsics do not change.
    EXPECT_EQ(pda.sample.intrinsics.fx, k.fx);
    EXPECT_EQ(pda.sample.intrinsics.cx, k.cx);
    EXPECT_EQ(pda.sample.intrinsics.cy, k.cy);
  }
}

TEST(PdaGeometry, FurnishedRoomErrorsOnlyAtDepthEdges) {
  Room room;
  room.furniture.push_back({Eigen::Vector3d(1.6, -1.0, 0.0), Eigen::Vector3d(2.3, 0.2, 0.9)});   // table
  room.furniture.push_back({Eigen::Vector3d(2.8, 0.6, 0.0), Eigen::Vector3d(3.4, 1.5, 2.0)});    // shelf
  room.furniture.push_back({Eigen::Vector3d(1.0, -2.2, 0.5), Eigen::Vector3d(1.4, -1.6, 1.2)});  // floating
  const pad::CameraIntrinsics k = testIntrinsics();
  const Eigen::Matrix3d R1 = pad::worldFromCameraRotation(-0.1, 75 * kDeg, -4 * kDeg);
  const pad::RgbdSample view1 = render(room, k, kCentre, R1);
  const pad::PdaAngles ang{-0.06, 0.08, 0.05};
  const Eigen::Matrix3d R = pad::pdaRotation(ang);
  cv::Mat surface;
  const pad::RgbdSample view2 = render(room, k, kCentre, R1 * R, &surface);
  const pad::PdaResult pda = pad::applyPerspectiveAugmentation(view1, R);
  const Comparison c = compare(pda, view2, surface);
  // Measured: 99.75 % of 64.3k valid pixels within 0.5 %; every pixel beyond it lies within 2 px of a
  // depth edge (> 5 % jump) of the true view 2, where the nearest-pixel fallback may pick the other
  // side. Flat faces away from the source border: max 5.8e-4 (grazing faces whose depth changes by more
  // than 5 % per pixel also take the nearest pixel). Bounds: >= 99 % within 0.5 %, none bad away from
  // edges, flat faces 2e-3.
  EXPECT_GT(c.valid, 0.7 * k.width * k.height);
  EXPECT_GE(c.within, 0.99 * c.valid);
  EXPECT_LT(c.within, c.valid);  // the fixture really has depth edges
  EXPECT_EQ(c.far_from_edges_bad, 0);
  EXPECT_LT(c.max_rel_flat, 2e-3);
  EXPECT_LT(c.mean_abs_rgb, 1.0);
  std::printf("[ measured ] furnished room: %d valid, %.3f %% within 0.5 %%, max rel %.2e (flat faces "
              "%.2e), RGB mean %.3f max %.0f\n",
              c.valid, 100.0 * c.within / c.valid, c.max_rel, c.max_rel_flat, c.mean_abs_rgb,
              c.max_abs_rgb);
  EXPECT_NEAR(pda.sample.pose.pitch, view2.pose.pitch, 1e-12);
  EXPECT_NEAR(pda.sample.pose.roll, view2.pose.roll, 1e-12);
}

TEST(PdaGeometry, RandomRotationsMatchRenderedViews) {
  const Room room;
  const pad::CameraIntrinsics k = testIntrinsics();
  const Eigen::Matrix3d R1 = pad::worldFromCameraRotation(1.2, 95 * kDeg, 8 * kDeg);
  const pad::RgbdSample view1 = render(room, k, kCentre, R1);
  std::mt19937_64 rng(2021);
  for (int i = 0; i < 5; ++i) {
    const pad::PdaResult pda = pad::randomPerspectiveAugmentation(view1, rng);
    EXPECT_LE(std::abs(pda.angles.a), 0.1);
    EXPECT_LE(std::abs(pda.angles.b), 0.1);
    EXPECT_LE(std::abs(pda.angles.c), 0.1);
    EXPECT_TRUE(pda.rotation == pad::pdaRotation(pda.angles));
    cv::Mat surface;
    const pad::RgbdSample view2 = render(room, k, kCentre, R1 * pda.rotation, &surface);
    const Comparison c = compare(pda, view2, surface);
    EXPECT_GE(c.within, 0.999 * c.valid);  // same measurement and bound as the empty-room test
    EXPECT_NEAR(pda.sample.pose.pitch, view2.pose.pitch, 1e-12);
    EXPECT_NEAR(pda.sample.pose.roll, view2.pose.roll, 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------------
// Conventions: signs, the pose rule, the map.
// ---------------------------------------------------------------------------------------------------

TEST(PdaConventions, PositiveARaisesTheView) {
  const pad::CameraPose level{M_PI / 2, 0.0, 1.5};
  const pad::CameraPose up = pad::rotatedPose(level, pad::pdaRotation({0.1, 0.0, 0.0}));
  EXPECT_NEAR(up.pitch / kDeg, 95.73, 0.005);  // CONVENTIONS.md: 90 deg -> 95.73 deg at a = 0.1
  EXPECT_NEAR(up.pitch, M_PI / 2 + 0.1, 1e-12);
  EXPECT_NEAR(up.roll, 0.0, 1e-12);
  EXPECT_EQ(up.height, 1.5);
  // In the image: the new centre shows what was above the old centre (smaller row).
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  const cv::Mat map = pad::pdaSourceMap(k, pad::pdaRotation({0.1, 0.0, 0.0}));
  const cv::Vec2f q = map.at<cv::Vec2f>(120, 160);  // (cx, cy) = (159.5, 119.5); take the pixel beside
  EXPECT_NEAR(q[1], 120.0 - 300.0 * std::tan(0.1), 1.0);  // ~30 rows above
  EXPECT_NEAR(q[0], 160.0, 0.1);
}

TEST(PdaConventions, PositiveCIncreasesTheRoll) {
  const pad::CameraPose p{80 * kDeg, 2 * kDeg, 1.2};
  const pad::CameraPose q = pad::rotatedPose(p, pad::pdaRotation({0.0, 0.0, 0.1}));
  EXPECT_NEAR(q.roll, 2 * kDeg + 0.1, 1e-12);  // a rotation about the optical axis adds to the roll
  EXPECT_NEAR(q.pitch, p.pitch, 1e-12);
  // In the image (CONVENTIONS.md: roll > 0 -> the horizon rises to the right): a target pixel right of
  // the centre samples a lower source row, so content on the right moves up.
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  const cv::Mat map = pad::pdaSourceMap(k, pad::pdaRotation({0.0, 0.0, 0.1}));
  EXPECT_GT(map.at<cv::Vec2f>(120, 300)[1], 125.0);
  EXPECT_LT(map.at<cv::Vec2f>(120, 20)[1], 114.0);
}

TEST(PdaConventions, PositiveBTurnsTheViewRight) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  const cv::Mat map = pad::pdaSourceMap(k, pad::pdaRotation({0.0, 0.05, 0.0}));
  EXPECT_NEAR(map.at<cv::Vec2f>(120, 160)[0], 160.0 + 300.0 * std::tan(0.05), 0.6);
}

TEST(PdaConventions, RotationIsRxRyRz) {
  const pad::PdaAngles ang{0.03, -0.07, 0.05};
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(ang.a, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(ang.b, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(ang.c, Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
  EXPECT_TRUE(pad::pdaRotation(ang).isApprox(expected, 1e-14));
  EXPECT_TRUE(pad::pdaRotation({}) == Eigen::Matrix3d::Identity());  // exactly, for the identity path
}

TEST(PdaConventions, SourceMapIsKRKinv) {
  const pad::CameraIntrinsics k = testIntrinsics();
  const Eigen::Matrix3d R = pad::pdaRotation({0.09, -0.08, 0.1});
  const cv::Mat map = pad::pdaSourceMap(k, R);
  ASSERT_EQ(map.type(), CV_32FC2);
  ASSERT_EQ(map.cols, k.width);
  ASSERT_EQ(map.rows, k.height);
  const Eigen::Matrix3d M = k.K() * R * k.Kinv();
  double worst = 0.0;
  for (int v = 0; v < k.height; v += 7) {
    for (int u = 0; u < k.width; u += 5) {
      const Eigen::Vector3d q = M * Eigen::Vector3d(u, v, 1.0);
      const cv::Vec2f m = map.at<cv::Vec2f>(v, u);
      worst = std::max({worst, std::abs(m[0] - q.x() / q.z()), std::abs(m[1] - q.y() / q.z())});
    }
  }
  EXPECT_LT(worst, 1e-4);  // float storage of ~300 px coordinates: 1.5e-5 px measured
}

TEST(PdaConventions, RaysBehindTheSourceAreOutside) {
  // A wide camera and the largest accepted angle: the rotated view's corner rays point behind the
  // source camera (q's homogeneous z <= 0); they must come out as outside, never as a mirrored q.
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(64, 48, 10.0);
  const Eigen::Matrix3d R = pad::pdaRotation({0.0, pad::kPdaMaxAngleLimitRad, 0.0});
  const Eigen::Matrix3d M = k.K() * R * k.Kinv();
  const cv::Mat map = pad::pdaSourceMap(k, R);
  int behind = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      if ((M * Eigen::Vector3d(u, v, 1.0)).z() <= 0.0) {
        ++behind;
        EXPECT_EQ(map.at<cv::Vec2f>(v, u), cv::Vec2f(-1.0f, -1.0f));
      }
    }
  }
  EXPECT_GT(behind, 0);
  pad::RgbdSample s = noiseSample(3);
  s.intrinsics = k;
  const pad::PdaResult r = pad::applyPerspectiveAugmentation(s, R);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      if ((M * Eigen::Vector3d(u, v, 1.0)).z() <= 0.0) {
        EXPECT_EQ(r.sample.valid.at<uchar>(v, u), 0);
        EXPECT_TRUE(std::isnan(r.sample.depth.at<float>(v, u)));
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------
// Exactness and determinism.
// ---------------------------------------------------------------------------------------------------

TEST(PdaExactness, ZeroRotationIsBitIdentical) {
  const pad::RgbdSample s = noiseSample(11);
  for (const pad::PdaResult& r :
       {pad::applyPerspectiveAugmentation(s, pad::PdaAngles{}),
        pad::applyPerspectiveAugmentation(s, Eigen::Matrix3d::Identity().eval())}) {
    EXPECT_TRUE(bitIdentical(r.sample.rgb, s.rgb));
    EXPECT_TRUE(bitIdentical(r.sample.depth, s.depth));  // NaN payloads included
    EXPECT_EQ(cv::countNonZero(r.sample.valid == 255), s.rgb.cols * s.rgb.rows);
    EXPECT_EQ(r.sample.pose.pitch, s.pose.pitch);
    EXPECT_EQ(r.sample.pose.roll, s.pose.roll);
    EXPECT_EQ(r.sample.pose.height, s.pose.height);
    EXPECT_NE(r.sample.rgb.data, s.rgb.data);  // a copy, not a view into the caller's buffers
  }
  std::mt19937_64 rng(5);
  const pad::PdaResult z = pad::randomPerspectiveAugmentation(s, rng, 0.0);  // s = 0 draws zeros
  EXPECT_TRUE(bitIdentical(z.sample.rgb, s.rgb));
  EXPECT_TRUE(bitIdentical(z.sample.depth, s.depth));
}

TEST(PdaExactness, ZeroRotationTurnsOtherInvalidDepthIntoNaN) {
  pad::RgbdSample s = noiseSample(12);
  s.depth.at<float>(3, 4) = 0.0f;
  s.depth.at<float>(5, 6) = -2.0f;
  s.depth.at<float>(7, 8) = std::numeric_limits<float>::infinity();
  const pad::PdaResult r = pad::applyPerspectiveAugmentation(s, pad::PdaAngles{});
  EXPECT_TRUE(std::isnan(r.sample.depth.at<float>(3, 4)));
  EXPECT_TRUE(std::isnan(r.sample.depth.at<float>(5, 6)));
  EXPECT_TRUE(std::isnan(r.sample.depth.at<float>(7, 8)));
  EXPECT_EQ(r.sample.depth.at<float>(9, 9), s.depth.at<float>(9, 9));
}

TEST(PdaExactness, TinyRotationIsNearlyExactThroughTheGeneralPath) {
  // Not the identity shortcut: the general path at (almost) integer sample positions.
  const pad::RgbdSample s = noiseSample(13);
  const pad::PdaResult r = pad::applyPerspectiveAugmentation(s, pad::PdaAngles{1e-12, 0.0, 0.0});
  EXPECT_TRUE(bitIdentical(r.sample.rgb, s.rgb));  // measured: exact (q rounds to the integer grid)
  double worst = 0.0;
  for (int v = 0; v < s.depth.rows; ++v) {
    for (int u = 0; u < s.depth.cols; ++u) {
      const float a = s.depth.at<float>(v, u), b = r.sample.depth.at<float>(v, u);
      ASSERT_EQ(std::isnan(a), std::isnan(b)) << u << "," << v;
      if (!std::isnan(a)) worst = std::max(worst, std::abs(double(a) - b) / a);
    }
  }
  EXPECT_LT(worst, 1e-6);  // z -> d -> z in float: measured 6.9e-8 (about 1 ulp)
}

TEST(PdaDeterminism, SameSeedSameSampleAndPortableDraws) {
  const pad::RgbdSample s = noiseSample(14);
  std::mt19937_64 a(99), b(99), c(100);
  const pad::PdaResult ra = pad::randomPerspectiveAugmentation(s, a);
  const pad::PdaResult rb = pad::randomPerspectiveAugmentation(s, b);
  const pad::PdaResult rc = pad::randomPerspectiveAugmentation(s, c);
  EXPECT_TRUE(bitIdentical(ra.sample.rgb, rb.sample.rgb));
  EXPECT_TRUE(bitIdentical(ra.sample.depth, rb.sample.depth));
  EXPECT_EQ(ra.angles.a, rb.angles.a);
  EXPECT_NE(ra.angles.a, rc.angles.a);
  EXPECT_EQ(a(), b());  // both engines advanced by the same amount
  // The documented formula: a, b, c = -s + 2 s (x >> 11) 2^-53 for three consecutive outputs x.
  std::mt19937_64 e1(7), e2(7);
  const pad::PdaAngles g = pad::samplePdaAngles(e1, 0.1);
  for (double got : {g.a, g.b, g.c}) {
    const double want = -0.1 + 0.2 * (static_cast<double>(e2() >> 11) * 0x1.0p-53);
    EXPECT_EQ(got, want);
  }
  // Range and spread over many draws.
  std::mt19937_64 e3(8);
  double lo = 1, hi = -1, sum = 0;
  for (int i = 0; i < 20000; ++i) {
    const pad::PdaAngles d = pad::samplePdaAngles(e3, 0.1);
    for (double x : {d.a, d.b, d.c}) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
      sum += x;
    }
  }
  EXPECT_GE(lo, -0.1);
  EXPECT_LT(hi, 0.1);
  EXPECT_LT(lo, -0.0999);
  EXPECT_GT(hi, 0.0999);
  EXPECT_NEAR(sum / 60000, 0.0, 0.002);  // std of the mean ~0.058 / sqrt(60000) = 2.4e-4
}

// ---------------------------------------------------------------------------------------------------
// Depth sampling rules: no blending across edges or into invalid pixels; the mask.
// ---------------------------------------------------------------------------------------------------

namespace {
// A sample whose RAY DISTANCE is given per pixel (z = d / ||K^-1 q||), so expected values are exact.
pad::RgbdSample fromRayDistance(const pad::CameraIntrinsics& k, const std::function<float(int, int)>& d) {
  pad::RgbdSample s;
  s.intrinsics = k;
  s.rgb = cv::Mat(k.height, k.width, CV_8UC3, cv::Scalar(10, 20, 30));
  s.depth.create(k.height, k.width, CV_32FC1);
  const Eigen::Matrix3d kinv = k.Kinv();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      s.depth.at<float>(v, u) = static_cast<float>(d(u, v) / (kinv * Eigen::Vector3d(u, v, 1)).norm());
    }
  }
  s.pose = pad::CameraPose{M_PI / 2, 0.0, 1.5};
  return s;
}
double rayDistanceOut(const pad::RgbdSample& s, int u, int v) {
  return s.depth.at<float>(v, u) * (s.intrinsics.Kinv() * Eigen::Vector3d(u, v, 1)).norm();
}
}  // namespace

TEST(PdaDepthSampling, NeverBlendsAcrossAStepOfMoreThanFivePercent) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 150.0);
  // Alternating columns of ray distance 2.0 and 2.0 * ratio: every 2x2 neighbourhood straddles a step.
  for (double ratio : {1.04, 1.06, 2.0}) {
    const float near_d = 2.0f, far_d = static_cast<float>(2.0 * ratio);
    const pad::RgbdSample s = fromRayDistance(k, [&](int u, int) { return u % 2 ? far_d : near_d; });
    const pad::PdaResult r = pad::applyPerspectiveAugmentation(s, pad::PdaAngles{0.02, 0.013, 0.03});
    int between = 0, finite = 0;
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        if (!std::isfinite(r.sample.depth.at<float>(v, u))) continue;
        ++finite;
        const double d = rayDistanceOut(r.sample, u, v);
        // Float rounding of z -> d -> z: measured 1.7e-7 relative for copied values; tolerance 1e-5.
        const bool at_end = std::abs(d - near_d) < 1e-5 * near_d || std::abs(d - far_d) < 1e-5 * far_d;
        EXPECT_GE(d, near_d * (1 - 1e-5));
        EXPECT_LE(d, far_d * (1 + 1e-5));
        if (!at_end) ++between;
      }
    }
    EXPECT_GT(finite, 0.8 * k.width * k.height);
    if (ratio < 1.05) {
      EXPECT_GT(between, 0.5 * finite) << "a 4 % step is within 5 %: it must be interpolated";
    } else {
      EXPECT_EQ(between, 0) << "ratio " << ratio << ": blended across a step beyond 5 %";
    }
  }
}

TEST(PdaDepthSampling, InvalidDepthIsNeverBlendedAndStaysInvalid) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 150.0);
  const cv::Rect hole(60, 40, 30, 25);
  const pad::RgbdSample s = fromRayDistance(
      k, [&](int u, int v) { return hole.contains(cv::Point(u, v)) ? kNaN : 3.0f + 0.01f * u; });
  const Eigen::Matrix3d R = pad::pdaRotation({-0.04, 0.05, 0.08});
  const pad::PdaResult r = pad::applyPerspectiveAugmentation(s, R);
  const cv::Mat map = pad::pdaSourceMap(k, R);
  int nan_from_hole = 0, finite_near_hole = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const cv::Vec2f q = map.at<cv::Vec2f>(v, u);
      if (r.sample.valid.at<uchar>(v, u) == 0) continue;
      const int xn = static_cast<int>(std::floor(q[0] + 0.5f)), yn = static_cast<int>(std::floor(q[1] + 0.5f));
      const float z = r.sample.depth.at<float>(v, u);
      if (hole.contains(cv::Point(xn, yn))) {
        EXPECT_TRUE(std::isnan(z)) << "nearest source pixel is invalid at " << u << "," << v;
        ++nan_from_hole;
        continue;
      }
      ASSERT_TRUE(std::isfinite(z)) << u << "," << v;  // the nearest pixel is valid: never dropped
      // Next to the hole the value must come from the valid side only: the ray distance stays on the
      // plane 3 + 0.01 u, interpolated or nearest (a blend with NaN would be NaN, a blend with 0 low).
      const double d = rayDistanceOut(r.sample, u, v);
      EXPECT_NEAR(d, 3.0 + 0.01 * q[0], 0.0051);  // nearest rounding moves u by <= 0.5 px -> 0.005
      const cv::Rect grown(hole.x - 1, hole.y - 1, hole.width + 2, hole.height + 2);
      if (grown.contains(cv::Point(static_cast<int>(std::floor(q[0])), static_cast<int>(std::floor(q[1])))))
        ++finite_near_hole;
    }
  }
  // The hole keeps its size: 30 x 25 = 750 source pixels, measured 764 NaN target pixels (the small
  // rotation changes the area by ~2 %). Bound: 750 +- 60.
  EXPECT_NEAR(nan_from_hole, 750, 60);
  EXPECT_GT(finite_near_hole, 50);  // the fallback really ran beside the hole
}

TEST(PdaMask, PixelsSampledOutsideAreInvalid) {
  const pad::CameraIntrinsics k = testIntrinsics();
  const Room room;
  const pad::RgbdSample s = render(room, k, kCentre, pad::worldFromCameraRotation(0.0, 90 * kDeg, 0.0));
  const Eigen::Matrix3d R = pad::pdaRotation({0.1, -0.08, 0.1});
  const Eigen::Matrix3d M = k.K() * R * k.Kinv();
  const pad::PdaResult r = pad::applyPerspectiveAugmentation(s, R);
  ASSERT_EQ(r.sample.valid.type(), CV_8UC1);
  int outside = 0, inside = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d h = M * Eigen::Vector3d(u, v, 1.0);
      const double qx = h.x() / h.z(), qy = h.y() / h.z();
      const double margin = 1e-3;  // float storage of q: stay clear of the exact boundary
      const bool in = qx >= -0.5 + margin && qx < k.width - 0.5 - margin && qy >= -0.5 + margin &&
                      qy < k.height - 0.5 - margin;
      const bool out = qx < -0.5 - margin || qx >= k.width - 0.5 + margin || qy < -0.5 - margin ||
                       qy >= k.height - 0.5 + margin;
      const uchar m = r.sample.valid.at<uchar>(v, u);
      const float z = r.sample.depth.at<float>(v, u);
      if (in) {
        ++inside;
        EXPECT_EQ(m, 255) << u << "," << v;
        EXPECT_TRUE(std::isfinite(z)) << u << "," << v;  // the room has depth everywhere
      } else if (out) {
        ++outside;
        EXPECT_EQ(m, 0) << u << "," << v;
        EXPECT_TRUE(std::isnan(z)) << u << "," << v;
      }
    }
  }
  EXPECT_GT(outside, 2000);  // a 0.1 rad tilt at f ~ 290 leaves ~29 rows and columns uncovered
  EXPECT_GT(inside, 50000);
}

TEST(PdaMask, InputMaskIsCarriedThrough) {
  pad::RgbdSample s = noiseSample(21, 80, 60);
  std::fill(s.depth.begin<float>(), s.depth.end<float>(), 4.0f);
  s.valid = cv::Mat(60, 80, CV_8UC1, cv::Scalar(255));
  s.valid.colRange(0, 20).setTo(0);  // e.g. padding left by an earlier PDA
  const Eigen::Matrix3d R = pad::pdaRotation({0.0, 0.02, 0.0});
  const pad::PdaResult r = pad::applyPerspectiveAugmentation(s, R);
  const cv::Mat map = pad::pdaSourceMap(s.intrinsics, R);
  for (int v = 0; v < 60; ++v) {
    for (int u = 0; u < 80; ++u) {
      const cv::Vec2f q = map.at<cv::Vec2f>(v, u);
      const int xn = static_cast<int>(std::floor(q[0] + 0.5f));
      const bool padding = xn < 20 || q[0] >= 79.5f || q[1] < -0.5f || q[1] >= 59.5f;
      EXPECT_EQ(r.sample.valid.at<uchar>(v, u), padding ? 0 : 255) << u << "," << v;
      if (padding) EXPECT_TRUE(std::isnan(r.sample.depth.at<float>(v, u)));
    }
  }
  // Depth under a 0 in the mask is treated as invalid even though it was a number.
  const pad::PdaResult id = pad::applyPerspectiveAugmentation(s, pad::PdaAngles{});
  EXPECT_TRUE(std::isnan(id.sample.depth.at<float>(10, 5)));
  EXPECT_EQ(id.sample.depth.at<float>(10, 50), 4.0f);
}

TEST(PdaInput, RegionOfInterestInputsWork) {
  // Non-continuous cv::Mat views (a ROI of a bigger image) must warp like their compact copies.
  const pad::RgbdSample big = noiseSample(31, 100, 80);
  pad::RgbdSample roi;
  const cv::Rect r(10, 5, 64, 48);
  roi.rgb = big.rgb(r);
  roi.depth = big.depth(r);
  roi.intrinsics = pad::CameraIntrinsics::centred(64, 48, 60.0);
  roi.pose = big.pose;
  pad::RgbdSample compact = roi;
  compact.rgb = roi.rgb.clone();
  compact.depth = roi.depth.clone();
  const pad::PdaAngles ang{0.05, -0.03, 0.07};
  const pad::PdaResult a = pad::applyPerspectiveAugmentation(roi, ang);
  const pad::PdaResult b = pad::applyPerspectiveAugmentation(compact, ang);
  EXPECT_TRUE(bitIdentical(a.sample.rgb, b.sample.rgb));
  EXPECT_TRUE(bitIdentical(a.sample.depth, b.sample.depth));
  EXPECT_TRUE(bitIdentical(a.sample.valid, b.sample.valid));
}

TEST(PdaInput, ReusedOutputMatchesFreshOutput) {
  const pad::RgbdSample s = noiseSample(32);
  pad::PdaResult out;
  std::mt19937_64 a(50), b(50);
  const uchar* rgb_buffer = nullptr;
  for (int i = 0; i < 4; ++i) {
    pad::randomPerspectiveAugmentation(s, a, &out);
    const pad::PdaResult fresh = pad::randomPerspectiveAugmentation(s, b);
    EXPECT_TRUE(bitIdentical(out.sample.rgb, fresh.sample.rgb));
    EXPECT_TRUE(bitIdentical(out.sample.depth, fresh.sample.depth));
    EXPECT_TRUE(bitIdentical(out.sample.valid, fresh.sample.valid));
    EXPECT_EQ(out.sample.pose.pitch, fresh.sample.pose.pitch);
    EXPECT_EQ(out.angles.c, fresh.angles.c);
    if (i == 0) rgb_buffer = out.sample.rgb.data;
    EXPECT_EQ(out.sample.rgb.data, rgb_buffer);  // the buffer really is reused
  }
  // The identity path also writes into the reused buffers, and resets the angles.
  pad::applyPerspectiveAugmentation(s, Eigen::Matrix3d::Identity().eval(), &out);
  EXPECT_TRUE(bitIdentical(out.sample.rgb, s.rgb));
  EXPECT_TRUE(bitIdentical(out.sample.depth, s.depth));
  EXPECT_EQ(out.angles.a, 0.0);
  // Output aliasing the input (the caller feeds a result back in): re-allocated, still correct.
  const pad::PdaAngles ang{0.03, 0.02, -0.04};
  pad::PdaResult chained = pad::applyPerspectiveAugmentation(s, ang);
  const pad::RgbdSample first = chained.sample;  // shares chained's buffers
  const pad::PdaResult want = pad::applyPerspectiveAugmentation(first, ang);
  pad::applyPerspectiveAugmentation(first, ang, &chained);
  EXPECT_TRUE(bitIdentical(chained.sample.rgb, want.sample.rgb));
  EXPECT_TRUE(bitIdentical(chained.sample.depth, want.sample.depth));
  EXPECT_NE(chained.sample.rgb.data, first.rgb.data);
  expectInputError([&] { pad::applyPerspectiveAugmentation(s, ang, nullptr); }, {"PDA output", "null"});
  std::mt19937_64 rng(1);
  expectInputError([&] { pad::randomPerspectiveAugmentation(s, rng, nullptr); }, {"PDA output", "null"});
}

// ---------------------------------------------------------------------------------------------------
// Bad input.
// ---------------------------------------------------------------------------------------------------

TEST(PdaInput, BadInputsAreInputErrorsNamingTheInput) {
  const pad::RgbdSample good = noiseSample(41);
  const pad::PdaAngles ang{0.01, 0.02, 0.03};
  auto run = [&](const pad::RgbdSample& s) { return [s, ang] { pad::applyPerspectiveAugmentation(s, ang); }; };

  pad::RgbdSample s = good;
  s.rgb = cv::Mat();
  expectInputError(run(s), {"PDA input sample", "rgb image is empty"});
  s = good;
  s.rgb = cv::Mat(48, 64, CV_8UC1, cv::Scalar(0));
  expectInputError(run(s), {"rgb image has type CV_8UC1", "CV_8UC3"});
  s = good;
  s.rgb.convertTo(s.rgb, CV_32F);
  expectInputError(run(s), {"rgb image has type CV_32FC3"});
  s = good;
  s.depth = cv::Mat();
  expectInputError(run(s), {"depth image is empty"});
  s = good;
  s.depth.convertTo(s.depth, CV_64F);
  expectInputError(run(s), {"depth image has type CV_64FC1", "CV_32FC1"});
  s = good;
  s.depth = cv::Mat(48, 64, CV_16UC1, cv::Scalar(1000));
  expectInputError(run(s), {"depth image has type CV_16UC1", "millimetre"});
  s = good;
  s.depth = cv::Mat(48, 63, CV_32FC1, cv::Scalar(1.0f));
  expectInputError(run(s), {"depth image is 63x48", "rgb image is 64x48"});
  s = good;
  s.intrinsics = s.intrinsics.resized(128, 96);
  expectInputError(run(s), {"intrinsics are for a 128x96 image", "rgb image is 64x48"});
  s = good;
  s.intrinsics.fx = 0.0;
  expectInputError(run(s), {"PDA input sample intrinsics", "fx"});
  s = good;
  s.intrinsics.cy = NAN;
  expectInputError(run(s), {"cy"});
  s = good;
  s.valid = cv::Mat(48, 64, CV_32FC1, cv::Scalar(1.0f));
  expectInputError(run(s), {"valid mask has type CV_32FC1", "CV_8UC1"});
  s = good;
  s.valid = cv::Mat(47, 64, CV_8UC1, cv::Scalar(255));
  expectInputError(run(s), {"valid mask is 64x47"});
  s = good;
  s.pose.pitch = NAN;
  expectInputError(run(s), {"pose", "finite"});
  s = good;
  s.pose.height = INFINITY;
  expectInputError(run(s), {"height inf"});

  expectInputError([&] { pad::applyPerspectiveAugmentation(good, pad::PdaAngles{NAN, 0, 0}); },
                   {"PDA angles", "finite"});
  Eigen::Matrix3d notR = Eigen::Matrix3d::Identity();
  notR(0, 0) = 1.01;
  expectInputError([&] { pad::applyPerspectiveAugmentation(good, notR); }, {"PDA rotation", "not a rotation"});
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  expectInputError([&] { pad::applyPerspectiveAugmentation(good, mirror); }, {"not a rotation", "det = -1"});
  Eigen::Matrix3d nanR = Eigen::Matrix3d::Identity();
  nanR(1, 2) = NAN;
  expectInputError([&] { pad::applyPerspectiveAugmentation(good, nanR); }, {"PDA rotation", "non-finite"});
  expectInputError([&] { pad::rotatedPose(pad::CameraPose{NAN, 0, 1}, Eigen::Matrix3d::Identity()); },
                   {"PDA pose", "finite"});
  pad::CameraIntrinsics badk = good.intrinsics;
  badk.width = 0;
  expectInputError([&] { pad::pdaSourceMap(badk, Eigen::Matrix3d::Identity()); },
                   {"PDA source map intrinsics", "image size"});

  // Maximum angle: non-finite, negative or too large; the engine must not advance on any error.
  for (double bad : {double(NAN), double(INFINITY), -0.01, 0.8}) {
    std::mt19937_64 rng(1), ref(1);
    expectInputError([&] { pad::randomPerspectiveAugmentation(good, rng, bad); }, {"PDA maximum angle"});
    expectInputError([&] { pad::samplePdaAngles(rng, bad); }, {"PDA maximum angle"});
    EXPECT_EQ(rng(), ref());
  }
  std::mt19937_64 rng(1), ref(1);
  s = good;
  s.depth = cv::Mat();
  expectInputError([&] { pad::randomPerspectiveAugmentation(s, rng); }, {"depth image is empty"});
  EXPECT_EQ(rng(), ref());
}
