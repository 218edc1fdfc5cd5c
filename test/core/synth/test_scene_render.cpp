// Scene generator and renderer: the empty room against the CPP encoder, closed rooms, clearance,
// determinism, castRay agreement, bad input.
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;

namespace {

using pad::test_support::kDeg;
using pad::test_support::poseAt;
using pad::test_support::unit;

/// A free camera position in the scene (rejection sampling in sceneFreeBounds).
Eigen::Vector3d freePosition(const pad::Scene& s, double clearance, std::mt19937_64& rng) {
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(s);
  for (int i = 0; i < 100000; ++i) {
    const Eigen::Vector3d p = b.min() + (b.max() - b.min()).cwiseProduct(
                                            Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    if (pad::isCameraPositionFree(s, p, clearance)) return p;
  }
  ADD_FAILURE() << "no free position in scene " << s.scene_id;
  return Eigen::Vector3d::Zero();
}

bool sameBytes(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type() || !a.isContinuous() || !b.isContinuous()) return false;
  return std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

}  // namespace

// The empty room is the CPP encoder's room: rendered z-depth must equal M = h / s (floor) or
// (C - h) / (-s) (ceiling). M comes from the encoder's public double-precision reference
// (cppReferenceValue gives atan(M); tan() inverts it with a relative error of ~1e-16 * M, < 1e-12
// here), and independently from the formula. Measured max relative error: ~6e-8 (the float
// rounding of the depth image); bound 1e-5 as the issue demands.
TEST(SceneRender, EmptyRoomDepthEqualsCppEncoderM) {
  pad::SceneParams params;
  params.empty_room = true;
  params.empty_room_ceiling_m = 3.0;
  const pad::Scene scene = pad::makeScene(11, 0, params);
  ASSERT_DOUBLE_EQ(pad::sceneCeilingHeight(scene), 3.0);

  struct Case {
    pad::CameraIntrinsics k;
    double pitch_deg, roll_deg, height;
  };
  const pad::CameraIntrinsics k320 = pad::CameraIntrinsics::centred(320, 240, 300.0);
  pad::CameraIntrinsics odd;  // non-square pixels, off-centre principal point
  odd.fx = 410.0;
  odd.fy = 380.0;
  odd.cx = 150.3;
  odd.cy = 101.7;
  odd.width = 300;
  odd.height = 200;
  const std::vector<Case> cases = {
      {k320, 90, 0, 1.5},  {k320, 60, 10, 1.2},   {k320, 120, -25, 0.4}, {k320, 5, 3, 2.9},
      {k320, 175, 40, 0.2}, {odd, 80, -7, 1.7},   {odd, 100, 170, 2.2},  {k320, 90, 90, 1.0}};
  pad::CppEncoderOptions enc_opt;
  enc_opt.ceiling_m = 3.0;
  double max_rel = 0.0, max_rel_formula = 0.0, max_atan_err = 0.0;
  long compared = 0;
  for (const Case& c : cases) {
    const double pitch = c.pitch_deg * kDeg, roll = c.roll_deg * kDeg;
    const pad::CameraPose pose{pitch, roll, c.height};
    const Eigen::Isometry3d T = poseAt(Eigen::Vector3d(0.7, -1.3, c.height), 0.9, pitch, roll);
    pad::RenderOptions opt;
    opt.threads = 2;
    const pad::RenderedFrame f = pad::renderFrame(scene, c.k, T, opt);
    const Eigen::Vector3d g = pad::gravityFromPitchRoll(pitch, roll);
    const pad::CppEncoder encoder(c.k, enc_opt);
    const pad::CppMap map = encoder.encode(pose);
    for (int v = 0; v < c.k.height; ++v) {
      for (int u = 0; u < c.k.width; ++u) {
        const Eigen::Vector3d r((u - c.k.cx) / c.k.fx, (v - c.k.cy) / c.k.fy, 1.0);
        const double s = g.dot(r);
        const float z = f.depth.at<float>(v, u);
        // The float encoder's atan map against atan of the rendered depth, everywhere (also next
        // to the horizon, where atan saturates): measured <= 3e-7 rad, bound 2e-6.
        const double atan_z = std::isnan(z) ? M_PI / 2 : std::atan(static_cast<double>(z));
        max_atan_err = std::max(max_atan_err, std::abs(atan_z - map.planes[0].at<float>(v, u)));
        if (std::abs(s) <= 1e-3) continue;
        const double M = std::tan(pad::cppReferenceValue(c.k, enc_opt, pose, u, v));
        const double M_formula = s > 0 ? c.height / s : (3.0 - c.height) / (-s);
        ASSERT_TRUE(std::isfinite(z)) << "u=" << u << " v=" << v;
        const double rel = std::abs(z - M) / M;
        max_rel = std::max(max_rel, rel);
        max_rel_formula = std::max(max_rel_formula, std::abs(z - M_formula) / M_formula);
        ++compared;
        ASSERT_LT(rel, 1e-5) << "pitch " << c.pitch_deg << " roll " << c.roll_deg << " u=" << u
                             << " v=" << v << " depth " << z << " M " << M;
      }
    }
  }
  EXPECT_GT(compared, 400000);
  EXPECT_LT(max_rel_formula, 1e-5);
  EXPECT_LT(max_atan_err, 2e-6);
  RecordProperty("max_rel_error", std::to_string(max_rel));
  std::printf("empty room: %ld pixels, max relative error %.3g (formula %.3g), max atan error %.3g\n",
              compared, max_rel, max_rel_formula, max_atan_err);
}

// A ray exactly parallel to the floor and ceiling of the empty room hits nothing: NaN.
TEST(SceneRender, EmptyRoomHorizonRayIsNaN) {
  pad::SceneParams params;
  params.empty_room = true;
  const pad::Scene scene = pad::makeScene(1, 0, params);
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(33, 21, 30.0);  // cy = 10: a pixel row
  // A level camera with exact axes (cos(pi / 2) is not exactly 0 in double, so build R by hand):
  // x_c = -y_w, y_c = -z_w, z_c = +x_w.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0, 0, 1.5);
  const pad::RenderedFrame f = pad::renderFrame(scene, k, T);
  for (int u = 0; u < k.width; ++u) EXPECT_TRUE(std::isnan(f.depth.at<float>(10, u))) << u;
  EXPECT_TRUE(std::isfinite(f.depth.at<float>(9, 0)));
  EXPECT_TRUE(std::isfinite(f.depth.at<float>(11, 0)));
}

// Closed rooms: every pixel of every view from a free position hits something, and the ray
// distance (z-depth * |K^-1 (u, v, 1)|) is at least the clearance the position was chosen with.
// Measured smallest ratio ray distance / clearance: 1.045 (240 views); bound 1 - 1e-6
// for the float rounding of depth.
TEST(SceneRender, ClosedRoomsHitEverywhereAndRespectClearance) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 150.0);
  std::mt19937_64 rng(5);
  double min_ratio = 1e9;
  for (int scene_id = 0; scene_id < 40; ++scene_id) {
    const pad::Scene scene = pad::makeScene(2024, scene_id);
    const double clearance = scene_id % 2 ? 0.25 : 0.1;
    for (int view = 0; view < 6; ++view) {
      const Eigen::Vector3d p = freePosition(scene, clearance, rng);
      const Eigen::Isometry3d T = poseAt(p, unit(rng) * 2 * M_PI, unit(rng) * M_PI, (unit(rng) - 0.5) * M_PI);
      const pad::RenderedFrame f = pad::renderFrame(scene, k, T);
      for (int v = 0; v < k.height; ++v) {
        for (int u = 0; u < k.width; ++u) {
          const float z = f.depth.at<float>(v, u);
          ASSERT_TRUE(std::isfinite(z) && z > 0.0f)
              << "scene " << scene_id << " view " << view << " u=" << u << " v=" << v;
          const double ray = z * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).norm();
          min_ratio = std::min(min_ratio, ray / clearance);
          ASSERT_GE(ray, clearance * (1.0 - 1e-6)) << "scene " << scene_id << " u=" << u << " v=" << v;
        }
      }
    }
  }
  std::printf("closed rooms: smallest ray distance / clearance %.4f\n", min_ratio);
}

// Same seed -> byte-identical images for any thread count and repeated runs; noise included.
TEST(SceneRender, DeterministicAcrossThreadCountsAndRuns) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  std::mt19937_64 rng(9);
  for (int scene_id : {3, 17}) {
    const pad::Scene a = pad::makeScene(77, scene_id);
    const pad::Scene b = pad::makeScene(77, scene_id);  // regenerated, not copied
    const Eigen::Isometry3d T = poseAt(freePosition(a, 0.2, rng), 1.0, 95 * kDeg, 4 * kDeg);
    pad::RenderOptions opt;
    opt.noise_sigma = 3.0;
    opt.frame_id = 12;
    opt.threads = 1;
    const pad::RenderedFrame ref = pad::renderFrame(a, k, T, opt);
    for (int threads : {1, 2, 3, 8}) {
      opt.threads = threads;
      const pad::RenderedFrame f = pad::renderFrame(b, k, T, opt);
      EXPECT_TRUE(sameBytes(ref.rgb, f.rgb)) << threads << " threads";
      EXPECT_TRUE(sameBytes(ref.depth, f.depth)) << threads << " threads";
    }
    // Another frame id changes the noise only.
    opt.frame_id = 13;
    const pad::RenderedFrame other = pad::renderFrame(a, k, T, opt);
    EXPECT_FALSE(sameBytes(ref.rgb, other.rgb));
    EXPECT_TRUE(sameBytes(ref.depth, other.depth));
  }
  // Different dataset seeds give different rooms.
  const pad::Scene s1 = pad::makeScene(1, 0), s2 = pad::makeScene(2, 0);
  EXPECT_NE(s1.ceiling_m, s2.ceiling_m);
}

// Noise: zero-mean Gaussian with the requested sigma (on pixels away from 0 / 255 clipping).
// Measured on 320x240x3 samples: |mean| < 0.02, sigma within 1 % of 4; bounds 0.1 and 5 %.
TEST(SceneRender, SensorNoiseStatistics) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  const pad::Scene scene = pad::makeScene(5, 2);
  std::mt19937_64 rng(1);
  const Eigen::Isometry3d T = poseAt(freePosition(scene, 0.3, rng), 0.3, 90 * kDeg, 0.0);
  pad::RenderOptions opt;
  const pad::RenderedFrame clean = pad::renderFrame(scene, k, T, opt);
  opt.noise_sigma = 4.0;
  const pad::RenderedFrame noisy = pad::renderFrame(scene, k, T, opt);
  double sum = 0, sum2 = 0;
  long n = 0;
  for (int i = 0; i < static_cast<int>(clean.rgb.total() * 3); ++i) {
    const int c = clean.rgb.data[i];
    if (c < 20 || c > 235) continue;
    const double d = static_cast<double>(noisy.rgb.data[i]) - c;
    sum += d;
    sum2 += d * d;
    ++n;
  }
  ASSERT_GT(n, 100000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_LT(std::abs(mean), 0.1);
  // Rounding to 8 bits adds 1/12 to the variance (sd 4 -> 4.010).
  EXPECT_NEAR(sd, std::sqrt(16.0 + 1.0 / 12.0), 0.05 * 4.0);
}

// The renderer and castRay use the same intersection code, so the tile culling must never drop a
// hit: depth equals castRay's t (as float) at every pixel, also for cameras 5 cm from furniture
// (boxes straddling the near plane) and for steep views.
TEST(SceneRender, RenderedDepthEqualsCastRayEverywhere) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 150.0);
  std::mt19937_64 rng(3);
  for (int scene_id = 0; scene_id < 8; ++scene_id) {
    const pad::Scene scene = pad::makeScene(8, scene_id);
    for (int view = 0; view < 3; ++view) {
      const Eigen::Isometry3d T = poseAt(freePosition(scene, view == 0 ? 0.05 : 0.3, rng), unit(rng) * 6.3,
                                         unit(rng) * M_PI, (unit(rng) - 0.5) * 1.0);
      const pad::RenderedFrame f = pad::renderFrame(scene, k, T);
      for (int v = 0; v < k.height; ++v) {
        for (int u = 0; u < k.width; ++u) {
          const Eigen::Vector3d d = T.linear() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
          const pad::SceneHit hit = pad::castRay(scene, T.translation(), d);
          ASSERT_TRUE(hit.hit);
          ASSERT_EQ(static_cast<float>(hit.t), f.depth.at<float>(v, u))
              << "scene " << scene_id << " view " << view << " u=" << u << " v=" << v;
        }
      }
    }
  }
}

// Generator invariants over many rooms: ceiling range, objects inside the room, free positions.
TEST(SceneRender, GeneratedRoomsAreConsistent) {
  int alcoves = 0, cylinders = 0;
  for (int scene_id = 0; scene_id < 200; ++scene_id) {
    const pad::Scene s = pad::makeScene(99, scene_id);
    ASSERT_GE(s.ceiling_m, 2.4);
    ASSERT_LE(s.ceiling_m, 3.6);
    ASSERT_DOUBLE_EQ(pad::sceneCeilingHeight(s), s.ceiling_m);
    ASSERT_FALSE(s.floor_rects.empty());
    ASSERT_GE(s.walls.size(), 4u);
    ASSERT_FALSE(s.lights.empty());
    alcoves += static_cast<int>(s.floor_rects.size()) - 1;
    cylinders += static_cast<int>(s.cylinders.size());
    const Eigen::AlignedBox3d bounds = pad::sceneFreeBounds(s);
    EXPECT_DOUBLE_EQ(bounds.min().z(), 0.0);
    EXPECT_DOUBLE_EQ(bounds.max().z(), s.ceiling_m);
    Eigen::AlignedBox3d slack = bounds;
    slack.min() -= Eigen::Vector3d::Constant(1e-9);
    slack.max() += Eigen::Vector3d::Constant(1e-9);
    for (const pad::SceneBox& b : s.boxes) {
      ASSERT_TRUE(slack.contains(b.box)) << "scene " << scene_id;
      ASSERT_GE(b.material, 0);
      ASSERT_LT(b.material, static_cast<int>(s.materials.size()));
      // Never free inside a piece of furniture.
      EXPECT_FALSE(pad::isCameraPositionFree(s, b.box.center(), 0.0));
    }
    for (const pad::SceneCylinder& c : s.cylinders) {
      ASSERT_GE(c.z_min, -1e-9);
      ASSERT_LE(c.z_max, s.ceiling_m + 1e-9);
      EXPECT_FALSE(pad::isCameraPositionFree(s, Eigen::Vector3d(c.centre.x(), c.centre.y(), 0.5 * (c.z_min + c.z_max)), 0.0));
    }
    // Outside the footprint, under the floor and above the ceiling nothing is free.
    EXPECT_FALSE(pad::isCameraPositionFree(s, bounds.max() + Eigen::Vector3d(0.5, 0.5, -1.0), 0.0));
    EXPECT_FALSE(pad::isCameraPositionFree(s, Eigen::Vector3d(0, 0, -0.1), 0.0));
    EXPECT_FALSE(pad::isCameraPositionFree(s, Eigen::Vector3d(0, 0, s.ceiling_m + 0.1), 0.0));
  }
  EXPECT_GT(alcoves, 100);   // about 1.5 per room
  EXPECT_GT(cylinders, 200);
}

TEST(SceneRender, DistanceToNearestSurfaceInEmptyAndSimpleCases) {
  pad::SceneParams params;
  params.empty_room = true;
  params.empty_room_ceiling_m = 2.5;
  const pad::Scene e = pad::makeScene(0, 0, params);
  EXPECT_DOUBLE_EQ(pad::distanceToNearestSurface(e, {3, 4, 1.0}), 1.0);
  EXPECT_DOUBLE_EQ(pad::distanceToNearestSurface(e, {0, 0, 2.0}), 0.5);
  EXPECT_TRUE(pad::isCameraPositionFree(e, {0, 0, 1.2}, 1.2));
  EXPECT_FALSE(pad::isCameraPositionFree(e, {0, 0, 1.2}, 1.21));
  // In a room the distance never exceeds the distance to the floor and to the main walls.
  const pad::Scene s = pad::makeScene(4, 4);
  const Eigen::Vector2d half = s.floor_rects.front().max();
  EXPECT_LE(pad::distanceToNearestSurface(s, {0, 0, 0.3}), 0.3);
  EXPECT_LE(pad::distanceToNearestSurface(s, {half.x() - 0.2, 0, 1.0}), 0.2 + 1e-12);
}

TEST(SceneRender, BadInputIsRejected) {
  pad::SceneParams p;
  p.min_ceiling_m = 3.0;
  p.max_ceiling_m = 2.0;
  EXPECT_THROW(pad::makeScene(0, 0, p), pad::InputError);
  EXPECT_THROW(pad::makeScene(0, -1), pad::InputError);
  p = pad::SceneParams();
  p.min_room_side_m = 1.0;
  EXPECT_THROW(pad::makeScene(0, 0, p), pad::InputError);

  const pad::Scene s = pad::makeScene(0, 0);
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(32, 24, 30.0);
  Eigen::Isometry3d T = poseAt({0, 0, 1.5}, 0, M_PI / 2, 0);
  pad::CameraIntrinsics bad = k;
  bad.fx = 0.0;
  EXPECT_THROW(pad::renderFrame(s, bad, T), pad::InputError);
  Eigen::Isometry3d skew = T;
  skew.linear() *= 1.1;
  EXPECT_THROW(pad::renderFrame(s, k, skew), pad::InputError);
  Eigen::Isometry3d nan_pose = T;
  nan_pose.translation().x() = std::nan("");
  EXPECT_THROW(pad::renderFrame(s, k, nan_pose), pad::InputError);
  pad::RenderOptions opt;
  opt.noise_sigma = -1.0;
  EXPECT_THROW(pad::renderFrame(s, k, T, opt), pad::InputError);
  try {
    pad::renderFrame(s, bad, T);
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fx"), std::string::npos) << e.what();
  }
}

// ---- realism options (SceneParams::realism, RenderOptions::ambient_occlusion) ----

// The base room is the same with realism on: every wall, box, cylinder and light of the plain room
// is still there, in order, and the options only append (materials change their look, not their
// number or order).
TEST(SceneRealism, OptionsAppendToTheSameBaseRoom) {
  pad::SceneParams on;
  on.realism = pad::kRealismAllScene;
  int added_boxes = 0, added_cylinders = 0, thin_legs = 0;
  for (int scene_id = 0; scene_id < 6; ++scene_id) {
    const pad::Scene a = pad::makeScene(31, scene_id), b = pad::makeScene(31, scene_id, on);
    ASSERT_EQ(a.walls.size(), b.walls.size());
    ASSERT_GE(b.boxes.size(), a.boxes.size());
    ASSERT_GE(b.cylinders.size(), a.cylinders.size());
    ASSERT_EQ(a.materials.size(), b.materials.size());
    EXPECT_EQ(a.ceiling_m, b.ceiling_m);
    for (std::size_t i = 0; i < a.boxes.size(); ++i) {
      EXPECT_TRUE(a.boxes[i].box.isApprox(b.boxes[i].box)) << scene_id << " box " << i;
    }
    EXPECT_EQ(a.lights.size(), b.lights.size());
    EXPECT_EQ(a.exposure, 1.0f);
    EXPECT_GE(b.exposure, 0.6f);
    EXPECT_LE(b.exposure, 1.6f);
    added_boxes += static_cast<int>(b.boxes.size() - a.boxes.size());
    added_cylinders += static_cast<int>(b.cylinders.size() - a.cylinders.size());
    for (std::size_t i = a.boxes.size(); i < b.boxes.size(); ++i) {
      const Eigen::Vector3d sz = b.boxes[i].box.sizes();
      if (sz.x() <= 0.04 && sz.y() <= 0.04 && sz.z() > 0.3) ++thin_legs;
    }
    for (std::size_t i = a.cylinders.size(); i < b.cylinders.size(); ++i) {
      if (b.cylinders[i].radius <= 0.02 && b.cylinders[i].z_max - b.cylinders[i].z_min > 0.3) ++thin_legs;
    }
    int specular = 0;
    for (const pad::Material& m : b.materials) specular += m.specular > 0.0f;
    EXPECT_GT(specular, 3) << scene_id;
  }
  // Measured over these 6 rooms: tens of added boxes and cylinders each, and thin legs / poles.
  EXPECT_GT(added_boxes, 30);
  EXPECT_GT(added_cylinders, 10);
  EXPECT_GT(thin_legs, 6);
  pad::SceneParams bad;
  bad.realism = 64;
  EXPECT_THROW(pad::makeScene(0, 0, bad), pad::InputError);
}

// Realism frames stay deterministic (any thread count), depth still agrees with castRay, and the
// clutter brings surfaces nearer than 1 m into more views.
TEST(SceneRealism, DeterministicAndMoreNearDepth) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 150.0);
  pad::SceneParams on;
  on.realism = pad::kRealismAllScene;
  std::mt19937_64 rng(5);
  std::int64_t near_plain = 0, near_real = 0;
  for (int scene_id = 0; scene_id < 4; ++scene_id) {
    const pad::Scene plain = pad::makeScene(8, scene_id), real = pad::makeScene(8, scene_id, on);
    for (int view = 0; view < 6; ++view) {
      const Eigen::Vector3d p = freePosition(real, 0.25, rng);
      const Eigen::Isometry3d T = poseAt(p, unit(rng) * 2 * M_PI, (60 + 40 * unit(rng)) * kDeg, 0.0);
      pad::RenderOptions opt;
      opt.ambient_occlusion = true;
      opt.threads = 1;
      const pad::RenderedFrame a = pad::renderFrame(real, k, T, opt);
      opt.threads = 3;
      const pad::RenderedFrame b = pad::renderFrame(real, k, T, opt);
      EXPECT_TRUE(sameBytes(a.rgb, b.rgb));
      EXPECT_TRUE(sameBytes(a.depth, b.depth));
      const pad::RenderedFrame c = pad::renderFrame(plain, k, T);
      near_real += cv::countNonZero(a.depth < 1.0f);
      near_plain += cv::countNonZero(c.depth < 1.0f);
      if (view == 0) {
        for (int v = 0; v < k.height; v += 7) {
          for (int u = 0; u < k.width; u += 7) {
            const Eigen::Vector3d d = T.linear() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
            const pad::SceneHit h = pad::castRay(real, T.translation(), d);
            ASSERT_TRUE(h.hit);
            ASSERT_EQ(static_cast<float>(h.t), a.depth.at<float>(v, u)) << "u=" << u << " v=" << v;
          }
        }
      }
    }
  }
  std::printf("pixels nearer than 1 m: plain %lld, realism %lld\n", static_cast<long long>(near_plain),
              static_cast<long long>(near_real));
  EXPECT_GT(near_real, near_plain);
}

// Ambient occlusion only darkens, and only where a nearer neighbour is close by: on the empty room
// (floor and ceiling planes, no creases) it changes nothing.
TEST(SceneRealism, AmbientOcclusionOnlyDarkensCreases) {
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(160, 120, 150.0);
  pad::SceneParams empty;
  empty.empty_room = true;
  const Eigen::Isometry3d T = poseAt({0, 0, 1.2}, 0.3, 70 * kDeg, 0.0);
  pad::RenderOptions ao;
  ao.ambient_occlusion = true;
  const pad::Scene e = pad::makeScene(1, 0, empty);
  EXPECT_TRUE(sameBytes(pad::renderFrame(e, k, T).rgb, pad::renderFrame(e, k, T, ao).rgb));
  const pad::Scene room = pad::makeScene(1, 2);
  std::mt19937_64 rng(3);
  const Eigen::Isometry3d T2 = poseAt(freePosition(room, 0.3, rng), 1.0, 80 * kDeg, 0.0);
  const cv::Mat a = pad::renderFrame(room, k, T2).rgb, b = pad::renderFrame(room, k, T2, ao).rgb;
  cv::Mat brighter;
  cv::compare(b, a, brighter, cv::CMP_GT);
  EXPECT_EQ(cv::countNonZero(brighter.reshape(1)), 0);
  cv::Mat darker;
  cv::compare(b, a, darker, cv::CMP_LT);
  EXPECT_GT(cv::countNonZero(darker.reshape(1)), 0);
}
