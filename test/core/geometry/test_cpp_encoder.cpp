// CppEncoder against CONVENTIONS.md ("CPP encoding") and against the double-precision definition.
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Encoder vs cppReferenceValue (double) over whole maps. Measured over FullMapsMatchTheDoubleReference
// (200 poses per variant on 20 random cameras, heights from 1e-6 m to outside the room): atan 1.3e-7
// rad, clip 2.4e-7; a separate sweep (528 poses per variant, 6 random cameras up to 400x300):
// 1.4e-7 / 2.6e-7;
// bench_cpp_encoder's sweep on 320x240: 1.5e-7 / 2.8e-7. Bound 5e-7, half the 1e-6 rad target.
constexpr double kMapTolerance = 5e-7;

// The reference camera of CONVENTIONS.md: f = 300, cx = 160, cy = 120, 320x240.
pad::CameraIntrinsics referenceCamera() {
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  k.cx = 160.0;
  k.cy = 120.0;
  return k;
}

pad::CppEncoderOptions variant(pad::CppVariant v, double ceiling = 3.0, double tau = 20.0) {
  pad::CppEncoderOptions o;
  o.variant = v;
  o.ceiling_m = ceiling;
  o.clip_tau_m = tau;
  return o;
}

float at(const pad::CppMap& m, int u, int v, int c = 0) { return m.planes[c].at<float>(v, u); }

struct Px {
  int u, v;
};
const Px kRefPixels[5] = {{0, 0}, {319, 0}, {160, 120}, {100, 200}, {319, 239}};

// Max |encoder - reference| over the map; also checks the fallback count against the reference's.
// Outside the room, pixels within rounding of the horizon (|s| < 1e-12) are skipped: there the
// definition jumps between the fallback and s = 0 (M = +inf), decided by the last bit of s.
double maxErrorAgainstReference(const pad::CppEncoder& enc, const pad::CameraPose& pose,
                                std::int64_t* reference_fallbacks = nullptr,
                                std::int64_t* encoder_fallbacks = nullptr) {
  const pad::CppMap m = enc.encode(pose);
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(pose.pitch, pose.roll);
  const Eigen::Matrix3d kinv = enc.intrinsics().Kinv();
  double worst = 0.0;
  std::int64_t fallbacks = 0;
  for (int c = 0; c < enc.channels(); ++c) {
    for (int v = 0; v < enc.height(); ++v) {
      for (int u = 0; u < enc.width(); ++u) {
        bool fb = false;
        const double ref = pad::cppReferenceValue(enc.intrinsics(), enc.options(), pose, u, v, c, &fb);
        fallbacks += fb ? 1 : 0;
        if (m.status.outside_room && std::fabs(g.dot(kinv * Eigen::Vector3d(u, v, 1.0))) < 1e-12) continue;
        worst = std::max(worst, std::fabs(at(m, u, v, c) - ref));
      }
    }
  }
  if (reference_fallbacks) *reference_fallbacks = fallbacks;
  if (encoder_fallbacks) *encoder_fallbacks = m.status.fallback_pixels;
  return worst;
}

template <typename F>
void expectInputError(F&& f, const std::string& must_contain) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one mentioning '" << must_contain << "')";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(must_contain), std::string::npos)
        << "message '" << e.what() << "' does not mention '" << must_contain << "'";
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// CONVENTIONS.md reference values (given to 6 decimals; tolerance 1e-5 as the brief asks).

TEST(CppEncoder, ConventionsReferenceAtanLevelCamera) {
  const pad::CppEncoder enc(referenceCamera());
  const pad::CppMap m = enc.encode(pad::CameraPose{90 * kDeg, 0.0, 1.5});
  const double expected[5] = {1.310194, 1.310194, 1.570796, 1.394857, 1.312270};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(at(m, kRefPixels[i].u, kRefPixels[i].v), expected[i], 1e-5) << "pixel " << i;
  }
  EXPECT_FALSE(m.status.outside_room);
  EXPECT_EQ(m.status.fallback_pixels, 0);
}

TEST(CppEncoder, ConventionsReferenceAtanTiltedRolledCamera) {
  const pad::CppEncoder enc(referenceCamera());
  const pad::CameraPose pose{60 * kDeg, 10 * kDeg, 1.2};
  const pad::CppMap m = enc.encode(pose);
  const double expected[5] = {1.505350, 1.374558, 1.176005, 1.044368, 0.917760};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(at(m, kRefPixels[i].u, kRefPixels[i].v), expected[i], 1e-5) << "pixel " << i;
    EXPECT_NEAR(pad::cppReferenceValue(enc.intrinsics(), enc.options(), pose, kRefPixels[i].u,
                                       kRefPixels[i].v),
                expected[i], 1e-5);
  }
}

TEST(CppEncoder, ConventionsReferenceClip) {
  const pad::CppEncoder enc(referenceCamera(), variant(pad::CppVariant::kClip));
  const pad::CppMap m = enc.encode(pad::CameraPose{90 * kDeg, 0.0, 1.5});
  const double expected[5] = {-0.625, -0.625, 1.0, -0.4375, -0.621849};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(at(m, kRefPixels[i].u, kRefPixels[i].v), expected[i], 1e-5) << "pixel " << i;
  }
}

// ---------------------------------------------------------------------------------------------------
// Hand checks.

TEST(CppEncoder, LookingStraightDownIsAtanOfHeightEverywhere) {
  // theta = 0: g = optical axis, s = r_z = 1 for every pixel, so M = h (z-depth of the floor) everywhere.
  const pad::CppEncoder enc(pad::CameraIntrinsics::centred(321, 241, 250.0));
  for (double roll : {0.0, 0.7, -2.0}) {
    const pad::CppMap m = enc.encode(pad::CameraPose{0.0, roll, 1.37});
    EXPECT_NEAR(at(m, 160, 120), std::atan(1.37), 1e-7);
    double lo, hi;
    cv::minMaxLoc(m.planes[0], &lo, &hi);
    EXPECT_NEAR(lo, std::atan(1.37), 1e-7);
    EXPECT_NEAR(hi, std::atan(1.37), 1e-7);
  }
}

TEST(CppEncoder, LookingStraightUpIsAtanOfCeilingDistanceAtCentre) {
  // theta = pi: sin(pi) = 1.2e-16, so g_x, g_y are tiny but not 0: the general row path.
  const pad::CppEncoder enc(pad::CameraIntrinsics::centred(321, 241, 250.0), variant(pad::CppVariant::kAtan, 2.8));
  for (double roll : {0.0, 0.3, -1.2}) {
    const pad::CppMap m = enc.encode(pad::CameraPose{M_PI, roll, 1.1});
    EXPECT_NEAR(at(m, 160, 120), std::atan(2.8 - 1.1), 1e-7) << roll;
    EXPECT_NEAR(at(m, 0, 0), std::atan(2.8 - 1.1), 1e-7) << roll;  // every ray's z-depth is C - h
  }
}

// ---------------------------------------------------------------------------------------------------
// Geometry.

TEST(CppEncoder, ContinuousAcrossTheHorizon) {
  // Place the horizon at distance eps (pixels) left and right of pixel (100, 50): theta = 90 deg,
  // omega = 10 deg, cx chosen so that s(100 + eps, 50) = 0. Both sides must tend to pi/2 (atan) and 1
  // (clip) as eps -> 0, and agree with the reference.
  const pad::CameraPose pose{90 * kDeg, 10 * kDeg, 1.5};
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(pose.pitch, pose.roll);
  const double f = 300.0, cy = 120.0;
  std::vector<double> previous_gap(2, 1.0);
  for (double eps : {0.3, 1e-2, 1e-4, 1e-6}) {
    for (int side = 0; side < 2; ++side) {
      const double u0 = 100.0 + (side == 0 ? eps : -eps);  // horizon column in row 50
      pad::CameraIntrinsics k = referenceCamera();
      k.cx = u0 + (g.y() * (50.0 - cy) / f + g.z()) * f / g.x();
      const pad::CppEncoder enc(k);
      const double value = enc.encode(pose).planes[0].at<float>(50, 100);
      const double ref = pad::cppReferenceValue(k, enc.options(), pose, 100, 50);
      EXPECT_NEAR(value, ref, 3e-7) << eps << " " << side;
      const double gap = M_PI / 2 - value;
      // |s| = |g_x| eps / f; atan(a / |s|) = pi/2 - |s| / a + O(s^3), a = h or C - h = 1.5.
      EXPECT_NEAR(gap, std::fabs(g.x()) * eps / f / 1.5, 3e-7) << eps << " " << side;
      EXPECT_LT(gap, previous_gap[side] + 2e-7);
      previous_gap[side] = gap;
      const pad::CppEncoder clip(k, variant(pad::CppVariant::kClip));
      EXPECT_FLOAT_EQ(clip.encode(pose).planes[0].at<float>(50, 100), 1.0f);  // M > tau next to it
    }
    EXPECT_LT(previous_gap[0], 1e-6 + std::fabs(g.x()) * eps / f / 1.5);
  }
  EXPECT_LT(previous_gap[0], 3e-7);
  EXPECT_LT(previous_gap[1], 3e-7);
}

TEST(CppEncoder, NoJumpBetweenNeighboursAtTheHorizon) {
  // Inside the room, the two pixels that straddle the horizon in a row are both within |s| / a of pi/2.
  const pad::CppEncoder enc(referenceCamera());
  const pad::CameraPose pose{95 * kDeg, 17 * kDeg, 1.4};
  const pad::CppMap m = enc.encode(pose);
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(pose.pitch, pose.roll);
  const Eigen::Matrix3d kinv = enc.intrinsics().Kinv();
  int crossings = 0;
  for (int v = 0; v < 240; ++v) {
    for (int u = 0; u + 1 < 320; ++u) {
      const double s0 = g.dot(kinv * Eigen::Vector3d(u, v, 1)), s1 = g.dot(kinv * Eigen::Vector3d(u + 1, v, 1));
      if ((s0 > 0) == (s1 > 0)) continue;
      ++crossings;
      EXPECT_GT(at(m, u, v), M_PI / 2 - std::fabs(s0) / 1.4 - 3e-7);
      EXPECT_GT(at(m, u + 1, v), M_PI / 2 - std::fabs(s1) / 1.4 - 3e-7);
      EXPECT_LT(std::fabs(at(m, u, v) - at(m, u + 1, v)), std::fabs(g.x()) / 300.0 / 1.4 + 3e-7);
    }
  }
  EXPECT_GT(crossings, 40);  // the tilted horizon crosses many rows of this image
}

TEST(CppEncoder, RollSignHorizonRisesToTheRight) {
  // theta = 90 deg, omega = +10 deg, f = 300, 320x240 (cx 160, cy 120): the horizon (s = 0) is at
  // v = 120 + tan(10 deg) 160 = 148.2 on the left edge and 120 - tan(10 deg) 159 = 91.96 on the right.
  // Below the floor (h < 0) every floor ray (s > 0) gets the fallback 0, which marks the side exactly.
  const pad::CppEncoder enc(referenceCamera());
  const pad::CppMap m = enc.encode(pad::CameraPose{90 * kDeg, 10 * kDeg, -0.5});
  auto firstFloorRow = [&](int u) {
    for (int v = 0; v < 240; ++v) {
      if (at(m, u, v) == 0.0f) return v;
    }
    return 240;
  };
  EXPECT_EQ(firstFloorRow(0), 149);   // horizon at 148.2: rows <= 148 look at the ceiling
  EXPECT_EQ(firstFloorRow(319), 92);  // horizon at 91.96
  int previous = 241;
  for (int u = 0; u < 320; ++u) {
    const int r = firstFloorRow(u);
    EXPECT_LE(r, previous) << u;  // rises (smaller v) to the right
    previous = r;
    for (int v = r; v < 240; ++v) ASSERT_EQ(at(m, u, v), 0.0f) << u << " " << v;  // one side only
    for (int v = 0; v < r; ++v) ASSERT_GT(at(m, u, v), 0.0f) << u << " " << v;
  }
  // Inside the room the map peaks at the horizon: argmax of the edge columns next to 148.2 and 91.96.
  const pad::CppMap inside = enc.encode(pad::CameraPose{90 * kDeg, 10 * kDeg, 1.5});
  cv::Point left, right;
  cv::minMaxLoc(inside.planes[0].col(0), nullptr, nullptr, nullptr, &left);
  cv::minMaxLoc(inside.planes[0].col(319), nullptr, nullptr, nullptr, &right);
  EXPECT_EQ(left.y, 148);
  EXPECT_EQ(right.y, 92);
}

TEST(CppEncoder, HorizontalFlipWithNegatedRollMirrorsTheMap) {
  // CONVENTIONS.md: flipping a W-wide image maps cx to W - 1 - cx and roll to -roll. The two encodes
  // round differently in principle (mirrored u0, other interval ends); measured: bit-identical for these
  // poses (max difference 0). Bound 3e-7, the float rounding of the values, so the test is not
  // hostage to the exact rounding.
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(317, 203, 280.0);
  k.cx = 141.3;  // deliberately off-centre
  k.cy = 110.8;
  double worst = 0.0;
  for (pad::CppVariant var : {pad::CppVariant::kAtan, pad::CppVariant::kClip}) {
    const pad::CppEncoder enc(k, variant(var)), flipped(k.flippedHorizontally(), variant(var));
    for (const pad::CameraPose& pose : {pad::CameraPose{70 * kDeg, 12 * kDeg, 1.3},
                                        pad::CameraPose{100 * kDeg, -33 * kDeg, 0.4},
                                        pad::CameraPose{88 * kDeg, 0.0, 2.2},
                                        pad::CameraPose{120 * kDeg, 150 * kDeg, 2.9}}) {
      const pad::CppMap a = enc.encode(pose);
      const pad::CppMap b = flipped.encode(pad::CameraPose{pose.pitch, -pose.roll, pose.height});
      cv::Mat mirrored;
      cv::flip(b.planes[0], mirrored, 1);
      const double diff = cv::norm(a.planes[0], mirrored, cv::NORM_INF);
      worst = std::max(worst, diff);
      EXPECT_LE(diff, 3e-7)
          << pad::cppVariantName(var) << " pitch " << pose.pitch << " roll " << pose.roll;
    }
  }
  std::ostringstream measured;
  measured << worst;
  RecordProperty("max_flip_difference", measured.str());
}

TEST(CppEncoder, FullMapsMatchTheDoubleReference) {
  // Random cameras (size, focal lengths, principal point also outside the image, ceilings, tau) and
  // poses, including roll 0 (constant rows), tiny roll, pitch ~0, heights near 0 and C and outside.
  std::mt19937 rng(20210601);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double worst_atan = 0.0, worst_clip = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    pad::CameraIntrinsics k;
    k.width = 1 + static_cast<int>(U(rng) * 160);
    k.height = 1 + static_cast<int>(U(rng) * 120);
    k.fx = 40.0 + U(rng) * 500.0;
    k.fy = k.fx * (0.8 + 0.4 * U(rng));
    k.cx = (U(rng) * 1.4 - 0.2) * k.width;
    k.cy = (U(rng) * 1.4 - 0.2) * k.height;
    if (trial == 0) k = referenceCamera();
    const double ceiling = 2.0 + 2.0 * U(rng), tau = 5.0 + 30.0 * U(rng);
    for (pad::CppVariant var : {pad::CppVariant::kAtan, pad::CppVariant::kClip}) {
      const pad::CppEncoder enc(k, variant(var, ceiling, tau));
      for (int p = 0; p < 10; ++p) {
        double pitch = U(rng) * M_PI, roll = (U(rng) * 2.0 - 1.0) * M_PI;
        if (p == 0) roll = 0.0;
        if (p == 1) roll = 1e-12;
        if (p == 2) pitch = 1e-10;
        if (p == 3) roll = M_PI / 2;
        const double heights[] = {1e-6, 0.05, 1.2, ceiling - 1e-6, -0.5, ceiling + 0.5, 0.0, ceiling};
        const double h = heights[p % 8];
        std::int64_t ref_fb = 0, enc_fb = 0;
        const double err = maxErrorAgainstReference(enc, pad::CameraPose{pitch, roll, h}, &ref_fb, &enc_fb);
        (var == pad::CppVariant::kAtan ? worst_atan : worst_clip) =
            std::max(var == pad::CppVariant::kAtan ? worst_atan : worst_clip, err);
        EXPECT_LE(err, kMapTolerance) << "trial " << trial << " pose " << p;
        EXPECT_EQ(enc_fb, ref_fb) << "trial " << trial << " pose " << p << " h " << h;
      }
    }
  }
  std::ostringstream measured;
  measured << "atan " << worst_atan << " clip " << worst_clip;
  RecordProperty("max_error", measured.str());
}

TEST(CppEncoder, AbsurdHeightsGiveFiniteInRangeValues) {
  // Heights within 1e-20 m of the floor or the ceiling, or denormal: not an error (finite input), and
  // where the interval ends of the float atan are lost in rounding the map must still be finite and in
  // range. Camera with fx = 1, cx = 10, cy = 4 and pitch pi/2: on row 4 the horizon column
  // u0 = cx - cos(pi/2) fx / g_x rounds to exactly 10, so pixel (10, 4) sits on the horizon.
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(21, 9, 1.0);
  k.cx = 10.0;
  k.cy = 4.0;
  const double roll = std::asin(0.6);
  for (pad::CppVariant var : {pad::CppVariant::kAtan, pad::CppVariant::kClip}) {
    const pad::CppEncoder enc(k, variant(var));
    const pad::CppEncoder ref_cam(referenceCamera(), variant(var));
    const double lo = var == pad::CppVariant::kAtan ? 0.0 : -1.0;
    const double hi = var == pad::CppVariant::kAtan ? M_PI / 2 : 1.0;
    for (double h : {1e-20, 1e-300, 4.9e-324, 3.0 - 4.4e-16}) {
      for (double r : {roll, -roll, 0.0}) {
        for (const pad::CppEncoder* e : {&enc, &ref_cam}) {
          const pad::CameraPose pose{M_PI / 2, r, h};
          const pad::CppMap m = e->encode(pose);
          EXPECT_FALSE(m.status.outside_room) << h;
          const Eigen::Vector3d g = pad::gravityFromPitchRoll(pose.pitch, pose.roll);
          const Eigen::Matrix3d kinv = e->intrinsics().Kinv();
          for (int v = 0; v < e->height(); ++v) {
            for (int u = 0; u < e->width(); ++u) {
              const float got = at(m, u, v);
              ASSERT_TRUE(std::isfinite(got)) << h << " " << u << " " << v;
              ASSERT_GE(got, lo) << h << " " << u << " " << v;
              ASSERT_LE(got, static_cast<float>(hi)) << h << " " << u << " " << v;
              // Away from the horizon (|s| above the rounding of s) the value is the definition's.
              if (std::fabs(g.dot(kinv * Eigen::Vector3d(u, v, 1.0))) > 1e-9) {
                ASSERT_NEAR(got, pad::cppReferenceValue(e->intrinsics(), e->options(), pose, u, v),
                            kMapTolerance)
                    << h << " " << u << " " << v;
              }
            }
          }
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------
// Variants.

TEST(CppEncoder, ClipValuesAndRange) {
  const pad::CppEncoder enc(referenceCamera(), variant(pad::CppVariant::kClip, 3.0, 10.0));
  const pad::CameraPose pose{75 * kDeg, -8 * kDeg, 1.6};
  const pad::CppMap m = enc.encode(pose);
  double lo, hi;
  cv::minMaxLoc(m.planes[0], &lo, &hi);
  EXPECT_GE(lo, -1.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_EQ(hi, 1.0);  // the horizon (M > tau) is in view
  // By hand at (200, 230): s = g . ((200 - 160) / 300, (230 - 120) / 300, 1), floor, M = 1.6 / s.
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(pose.pitch, pose.roll);
  const double s = g.dot(Eigen::Vector3d(40.0 / 300.0, 110.0 / 300.0, 1.0));
  ASSERT_GT(s, 0.0);
  EXPECT_NEAR(at(m, 200, 230), 2.0 * std::min(1.6 / s, 10.0) / 10.0 - 1.0, 3e-7);
  EXPECT_LE(maxErrorAgainstReference(enc, pose), kMapTolerance);
}

TEST(CppEncoder, NaiveConstantPlanes) {
  const pad::CppEncoder enc(referenceCamera(), variant(pad::CppVariant::kNaive, 3.0));
  ASSERT_EQ(enc.channels(), 3);
  const pad::CppMap m = enc.encode(pad::CameraPose{60 * kDeg, 10 * kDeg, 1.2});
  ASSERT_EQ(m.planes.size(), 3u);
  const double expected[3] = {2.0 * 60.0 / 180.0 - 1.0, 10.0 / 90.0, 2.0 * 1.2 / 3.0 - 1.0};
  for (int c = 0; c < 3; ++c) {
    double lo, hi;
    cv::minMaxLoc(m.planes[c], &lo, &hi);
    EXPECT_NEAR(lo, expected[c], 1e-7) << c;
    EXPECT_NEAR(hi, expected[c], 1e-7) << c;
  }
  EXPECT_FALSE(m.status.outside_room);
  // A non-canonical pitch is normalised through g: pitch -10 deg, roll 0 is pitch 10 deg, roll 180 deg,
  // whose roll plane is pi / (pi / 2) = 2 (the roll plane spans (-2, 2], as the definition gives it).
  const pad::CppMap n = enc.encode(pad::CameraPose{-10 * kDeg, 0.0, 1.5});
  EXPECT_NEAR(at(n, 5, 5, 0), 2.0 * 10.0 / 180.0 - 1.0, 1e-7);
  EXPECT_NEAR(at(n, 5, 5, 1), 2.0, 1e-7);
  EXPECT_NEAR(at(n, 5, 5, 2), 0.0, 1e-7);
  // Straight down: the roll is undefined and reported as 0.
  EXPECT_EQ(at(enc.encode(pad::CameraPose{0.0, 0.4, 1.5}), 7, 3, 1), 0.0f);
}

TEST(CppEncoder, PlanesAreOneContiguousChwBlockAndEncodeIntoMatches) {
  for (pad::CppVariant var : {pad::CppVariant::kAtan, pad::CppVariant::kClip, pad::CppVariant::kNaive}) {
    const pad::CppEncoder enc(pad::CameraIntrinsics::centred(37, 23, 40.0), variant(var));
    const pad::CameraPose pose{80 * kDeg, 20 * kDeg, 1.1};
    const pad::CppMap m = enc.encode(pose);
    ASSERT_EQ(static_cast<int>(m.planes.size()), enc.channels());
    ASSERT_EQ(enc.floatCount(), static_cast<std::size_t>(enc.channels()) * 37 * 23);
    std::vector<float> buf(enc.floatCount(), -7.0f);
    enc.encodeInto(pose, buf.data(), buf.size());
    for (int c = 0; c < enc.channels(); ++c) {
      EXPECT_EQ(m.planes[c].type(), CV_32FC1);
      EXPECT_EQ(m.planes[c].rows, 23);
      EXPECT_EQ(m.planes[c].cols, 37);
      EXPECT_TRUE(m.planes[c].isContinuous());
      EXPECT_EQ(m.planes[c].ptr<float>(), m.planes[0].ptr<float>() + c * 37 * 23);
      EXPECT_EQ(std::memcmp(m.planes[c].ptr<float>(), buf.data() + c * 37 * 23, 37 * 23 * sizeof(float)), 0);
    }
  }
}

// ---------------------------------------------------------------------------------------------------
// Outside the room: not an error, documented values, flag and count.

TEST(CppEncoder, OutsideTheRoomFlagAndFallbackValues) {
  const pad::CameraIntrinsics k = referenceCamera();
  const pad::CameraPose looking_down_a_bit{80 * kDeg, 0.0, 0.0};  // roll 0: constant-row path
  for (pad::CppVariant var : {pad::CppVariant::kAtan, pad::CppVariant::kClip}) {
    const pad::CppEncoder enc(k, variant(var, 3.0));
    const float fallback = var == pad::CppVariant::kAtan ? 0.0f : -1.0f;
    for (double h : {0.0, -0.5, 3.0, 3.5}) {
      const pad::CameraPose pose{80 * kDeg, 5 * kDeg, h};  // horizon in view: both planes seen
      const pad::CppMap m = enc.encode(pose);
      EXPECT_TRUE(m.status.outside_room) << h;
      std::int64_t expected_fb = 0, floor_px = 0, ceiling_px = 0;
      for (int v = 0; v < 240; ++v) {
        for (int u = 0; u < 320; ++u) {
          bool fb = false;
          const double ref = pad::cppReferenceValue(k, enc.options(), pose, u, v, 0, &fb);
          const Eigen::Vector3d g = pad::gravityFromPitchRoll(pose.pitch, pose.roll);
          const double s = g.dot(k.Kinv() * Eigen::Vector3d(u, v, 1));
          (s > 0 ? floor_px : ceiling_px)++;
          // The wrong-side plane: floor rays when h <= 0, ceiling rays when h >= C.
          const bool wrong_side = h <= 0.0 ? s > 0 : s < 0;
          EXPECT_EQ(fb, wrong_side);
          if (wrong_side) {
            ASSERT_EQ(at(m, u, v), fallback) << h << " " << u << " " << v;
          } else {
            ASSERT_NEAR(at(m, u, v), ref, kMapTolerance);
            ASSERT_GT(at(m, u, v), fallback);
          }
          expected_fb += fb ? 1 : 0;
        }
      }
      EXPECT_EQ(m.status.fallback_pixels, expected_fb) << h;
      EXPECT_EQ(expected_fb, h <= 0.0 ? floor_px : ceiling_px);
      EXPECT_GT(floor_px, 1000);
      EXPECT_GT(ceiling_px, 1000);
    }
    // h = 0 on the floor with roll 0 (constant-row path).
    const pad::CppMap m0 = enc.encode(looking_down_a_bit);
    EXPECT_TRUE(m0.status.outside_room);
    EXPECT_EQ(at(m0, 10, 239), fallback);
    EXPECT_GT(m0.status.fallback_pixels, 0);
    // Inside, just: no flag, no fallback.
    for (double h : {1e-9, 3.0 - 1e-9}) {
      const pad::CppMap in = enc.encode(pad::CameraPose{80 * kDeg, 5 * kDeg, h});
      EXPECT_FALSE(in.status.outside_room) << h;
      EXPECT_EQ(in.status.fallback_pixels, 0) << h;
    }
  }
  // naive: flagged, planes written unclamped.
  const pad::CppEncoder naive(k, variant(pad::CppVariant::kNaive, 3.0));
  const pad::CppMap n = naive.encode(pad::CameraPose{90 * kDeg, 0.0, 3.5});
  EXPECT_TRUE(n.status.outside_room);
  EXPECT_EQ(n.status.fallback_pixels, 0);
  EXPECT_NEAR(at(n, 0, 0, 2), 2.0 * 3.5 / 3.0 - 1.0, 1e-7);
}

TEST(CppEncoder, ParallelRaysKeepInfiniteDepthOutsideTheRoom) {
  // s = 0 exactly: M = +inf by definition, also when the pose is outside the room. Level camera
  // (roll 0: g = (0, 1, cos(pitch)), cos(pi/2) = 6.1e-17 in double) with fy = 1 and cy = cos(pitch):
  // on row 0, s = (0 - cy) / fy + cos(pitch) = 0 exactly, in the encoder and in the reference.
  const double pitch = M_PI / 2;
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(16, 9, 1.0);
  k.cy = std::cos(pitch);
  ASSERT_GT(k.cy, 0.0);
  for (pad::CppVariant var : {pad::CppVariant::kAtan, pad::CppVariant::kClip}) {
    const pad::CppEncoder enc(k, variant(var));
    const float parallel = var == pad::CppVariant::kAtan ? static_cast<float>(M_PI / 2) : 1.0f;
    const float fallback = var == pad::CppVariant::kAtan ? 0.0f : -1.0f;
    const pad::CameraPose below_floor{pitch, 0.0, -1.0};
    const pad::CppMap m = enc.encode(below_floor);
    bool fb = true;
    EXPECT_EQ(static_cast<float>(pad::cppReferenceValue(k, enc.options(), below_floor, 3, 0, 0, &fb)), parallel);
    EXPECT_FALSE(fb);
    for (int u = 0; u < 16; ++u) {
      EXPECT_EQ(at(m, u, 0), parallel) << u;   // parallel to the floor: +inf
      EXPECT_EQ(at(m, u, 5), fallback) << u;   // floor rays from under the floor
    }
    EXPECT_EQ(m.status.fallback_pixels, 16 * 8);
  }
}

// ---------------------------------------------------------------------------------------------------
// Bad input: non-finite (or, for configuration, non-positive) values are InputErrors naming the input.

TEST(CppEncoder, BadPoseIsAnInputError) {
  const pad::CppEncoder enc(referenceCamera());
  std::vector<float> buf(enc.floatCount());
  expectInputError([&] { enc.encode(pad::CameraPose{kNaN, 0.0, 1.0}); }, "pitch");
  expectInputError([&] { enc.encode(pad::CameraPose{kInf, 0.0, 1.0}); }, "pitch");
  expectInputError([&] { enc.encode(pad::CameraPose{1.0, kNaN, 1.0}); }, "roll");
  expectInputError([&] { enc.encode(pad::CameraPose{1.0, -kInf, 1.0}); }, "roll");
  expectInputError([&] { enc.encode(pad::CameraPose{1.0, 0.0, kNaN}); }, "height");
  expectInputError([&] { enc.encodeInto(pad::CameraPose{1.0, 0.0, kInf}, buf.data(), buf.size()); }, "height");
  const pad::CppEncoder naive(referenceCamera(), variant(pad::CppVariant::kNaive));
  expectInputError([&] { naive.encode(pad::CameraPose{1.0, 0.0, kNaN}); }, "height");
}

TEST(CppEncoder, BadOptionsAreInputErrors) {
  const pad::CameraIntrinsics k = referenceCamera();
  for (double c : {kNaN, kInf, 0.0, -3.0}) {
    expectInputError([&] { pad::CppEncoder(k, variant(pad::CppVariant::kAtan, c)); }, "ceiling");
  }
  for (double t : {kNaN, -kInf, 0.0, -1.0}) {
    expectInputError([&] { pad::CppEncoder(k, variant(pad::CppVariant::kClip, 3.0, t)); }, "tau");
  }
  expectInputError([&] { pad::CppEncoder(k, variant(static_cast<pad::CppVariant>(7))); }, "variant");
  expectInputError([&] { pad::parseCppVariant("cpp"); }, "atan");
  EXPECT_EQ(pad::parseCppVariant("clip"), pad::CppVariant::kClip);
  EXPECT_EQ(pad::parseCppVariant(pad::cppVariantName(pad::CppVariant::kNaive)), pad::CppVariant::kNaive);
}

TEST(CppEncoder, BadIntrinsicsAreInputErrors) {
  pad::CameraIntrinsics k = referenceCamera();
  k.fx = kNaN;
  expectInputError([&] { pad::CppEncoder e(k); }, "fx");
  k = referenceCamera();
  k.fy = 0.0;
  expectInputError([&] { pad::CppEncoder e(k); }, "fy");
  k = referenceCamera();
  k.cx = kInf;
  expectInputError([&] { pad::CppEncoder e(k); }, "cx");
  k = referenceCamera();
  k.cy = kNaN;
  expectInputError([&] { pad::CppEncoder e(k); }, "cy");
  k = referenceCamera();
  k.width = 0;
  expectInputError([&] { pad::CppEncoder e(k); }, "size");
  k = referenceCamera();
  k.width = (1 << 20) + 1;
  expectInputError([&] { pad::CppEncoder e(k); }, "too large");
}

TEST(CppEncoder, BadDestinationBufferIsAnInputError) {
  const pad::CppEncoder enc(referenceCamera());
  std::vector<float> buf(enc.floatCount() + 1, 5.0f);
  expectInputError([&] { enc.encodeInto(pad::CameraPose{1.0, 0.0, 1.0}, nullptr, enc.floatCount()); }, "null");
  expectInputError([&] { enc.encodeInto(pad::CameraPose{1.0, 0.0, 1.0}, buf.data(), buf.size()); }, "76800");
  EXPECT_EQ(buf[0], 5.0f);  // nothing written
}

TEST(CppEncoder, BadReferenceArgumentsAreInputErrors) {
  const pad::CameraIntrinsics k = referenceCamera();
  const pad::CameraPose pose{1.0, 0.0, 1.0};
  expectInputError([&] { pad::cppReferenceValue(k, variant(pad::CppVariant::kAtan), pose, kNaN, 0); }, "pixel u");
  expectInputError([&] { pad::cppReferenceValue(k, variant(pad::CppVariant::kAtan), pose, 0, kInf); }, "pixel v");
  expectInputError([&] { pad::cppReferenceValue(k, variant(pad::CppVariant::kAtan), pose, 0, 0, 1); }, "channel");
  expectInputError([&] { pad::cppReferenceValue(k, variant(pad::CppVariant::kNaive), pose, 0, 0, 3); }, "channel");
}
