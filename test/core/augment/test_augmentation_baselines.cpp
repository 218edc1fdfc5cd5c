// The baselines and helpers around PDA: crop augmentation (CDA), horizontal flip, RS weights and the
// weighted sampler.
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
#include "pose_aware_depth/core/augment/crop_augmentation.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/flip_augmentation.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/core/base/random_draws.h"
#include "pose_aware_depth/core/training/resampling_weights.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool bitIdentical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int v = 0; v < a.rows; ++v) {
    if (std::memcmp(a.ptr(v), b.ptr(v), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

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

// Depth encodes the pixel position (1 + u + 1000 v, exact in float), so resampling can be traced back;
// every 7th pixel is NaN. RGB is noise.
pad::RgbdSample indexSample(int W = 96, int H = 72) {
  std::mt19937_64 rng(77);
  pad::RgbdSample s;
  s.intrinsics = pad::CameraIntrinsics::centred(W, H, 80.0);
  s.intrinsics.cx = 41.3;  // off-centre on purpose
  s.intrinsics.cy = 37.9;
  s.rgb.create(H, W, CV_8UC3);
  s.depth.create(H, W, CV_32FC1);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      for (int ch = 0; ch < 3; ++ch) s.rgb.at<cv::Vec3b>(v, u)[ch] = static_cast<uchar>(rng() & 255);
      s.depth.at<float>(v, u) = ((u + 3 * v) % 7 == 0) ? kNaN : static_cast<float>(1 + u + 1000 * v);
    }
  }
  s.pose = pad::CameraPose{82 * kDeg, 6 * kDeg, 1.4};
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// CDA
// ---------------------------------------------------------------------------------------------------

TEST(Cda, FullSizeResultWithUnchangedIntrinsicsAndPose) {
  const pad::RgbdSample s = indexSample();
  std::mt19937_64 rng(3);
  for (int i = 0; i < 50; ++i) {
    const pad::CdaResult r = pad::randomCropAugmentation(s, rng);
    ASSERT_EQ(r.sample.rgb.size(), s.rgb.size());
    ASSERT_EQ(r.sample.depth.size(), s.depth.size());
    EXPECT_EQ(r.sample.rgb.type(), CV_8UC3);
    EXPECT_EQ(r.sample.depth.type(), CV_32FC1);
    EXPECT_TRUE(r.sample.valid.empty());  // no mask in, no mask out
    // The baseline's flaw, on purpose: nothing about the geometry changes.
    EXPECT_EQ(r.sample.intrinsics.fx, s.intrinsics.fx);
    EXPECT_EQ(r.sample.intrinsics.fy, s.intrinsics.fy);
    EXPECT_EQ(r.sample.intrinsics.cx, s.intrinsics.cx);
    EXPECT_EQ(r.sample.intrinsics.cy, s.intrinsics.cy);
    EXPECT_EQ(r.sample.intrinsics.width, s.intrinsics.width);
    EXPECT_EQ(r.sample.intrinsics.height, s.intrinsics.height);
    EXPECT_EQ(r.sample.pose.pitch, s.pose.pitch);
    EXPECT_EQ(r.sample.pose.roll, s.pose.roll);
    EXPECT_EQ(r.sample.pose.height, s.pose.height);
    // The crop: 80-100 % of each side (rounded), inside the image.
    EXPECT_GE(r.crop.width, std::lround(0.8 * 96));
    EXPECT_LE(r.crop.width, 96);
    EXPECT_GE(r.crop.height, std::lround(0.8 * 72));
    EXPECT_LE(r.crop.height, 72);
    EXPECT_GE(r.crop.x, 0);
    EXPECT_GE(r.crop.y, 0);
    EXPECT_LE(r.crop.x + r.crop.width, 96);
    EXPECT_LE(r.crop.y + r.crop.height, 72);
    // What the intrinsics would have been, for reference: the zoom raises the focal length.
    const pad::CameraIntrinsics want = s.intrinsics.cropped(r.crop).resized(96, 72);
    EXPECT_EQ(r.consistent_intrinsics.fx, want.fx);
    EXPECT_EQ(r.consistent_intrinsics.cx, want.cx);
    EXPECT_GE(r.consistent_intrinsics.fx, s.intrinsics.fx);
  }
}

TEST(Cda, DepthIsCopiedWithPixelCentreAlignedNearestNeighbour) {
  const pad::RgbdSample s = indexSample();
  std::mt19937_64 rng(4);
  for (int i = 0; i < 20; ++i) {
    const pad::CdaResult r = pad::randomCropAugmentation(s, rng);
    const double sx = static_cast<double>(r.crop.width) / 96, sy = static_cast<double>(r.crop.height) / 72;
    for (int v = 0; v < 72; ++v) {
      for (int u = 0; u < 96; ++u) {
        const float z = r.sample.depth.at<float>(v, u);
        // Exact source position of this pixel centre (centre-aligned): (u + 0.5) s - 0.5 in the crop.
        const double xs = (u + 0.5) * sx - 0.5 + r.crop.x, ys = (v + 0.5) * sy - 0.5 + r.crop.y;
        if (std::isnan(z)) {
          // NaN can only come from a NaN pixel nearby (never produced by interpolation).
          const int xn = static_cast<int>(std::lround(xs)), yn = static_cast<int>(std::lround(ys));
          bool nan_near = false;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
              nan_near |= std::isnan(s.depth.at<float>(std::clamp(yn + dy, 0, 71), std::clamp(xn + dx, 0, 95)));
          EXPECT_TRUE(nan_near) << u << "," << v;
          continue;
        }
        // A copied value (never interpolated) ...
        const int src_u = static_cast<int>(z - 1) % 1000, src_v = static_cast<int>(z - 1) / 1000;
        ASSERT_EQ(s.depth.at<float>(src_v, src_u), z);
        // ... of the source pixel whose centre lies within half a pixel of the exact position. OpenCV's
        // INTER_NEAREST_EXACT breaks exact ties downwards (measured: 6 of 38720 columns over all crop
        // widths 200-320 into 320), hence the 1e-9; INTER_NEAREST would be up to a whole pixel off.
        EXPECT_LE(std::abs(src_u - xs), 0.5 + 1e-9) << u << "," << v << " crop " << r.crop.width;
        EXPECT_LE(std::abs(src_v - ys), 0.5 + 1e-9) << u << "," << v << " crop " << r.crop.height;
      }
    }
  }
}

TEST(Cda, FullCropIsTheIdentityAndMaskFollows) {
  pad::RgbdSample s = indexSample();
  s.valid = cv::Mat(72, 96, CV_8UC1, cv::Scalar(255));
  s.valid.colRange(0, 10).setTo(0);
  pad::CdaParams p;
  p.min_side_fraction = 1.0;
  p.max_side_fraction = 1.0;
  std::mt19937_64 rng(5);
  const pad::CdaResult r = pad::randomCropAugmentation(s, rng, p);
  EXPECT_EQ(r.crop.width, 96);
  EXPECT_EQ(r.crop.height, 72);
  EXPECT_TRUE(bitIdentical(r.sample.rgb, s.rgb));
  EXPECT_TRUE(bitIdentical(r.sample.depth, s.depth));
  EXPECT_TRUE(bitIdentical(r.sample.valid, s.valid));
  // A real crop: the mask is resampled like depth (nearest), values stay 0 / 255.
  const pad::CdaResult c = pad::applyCropAugmentation(s, pad::PixelRect{5, 4, 80, 60});
  ASSERT_EQ(c.sample.valid.type(), CV_8UC1);
  ASSERT_EQ(c.sample.valid.size(), s.valid.size());
  EXPECT_EQ(cv::countNonZero(c.sample.valid == 0) + cv::countNonZero(c.sample.valid == 255), 96 * 72);
  EXPECT_EQ(c.sample.valid.at<uchar>(30, 0), 0);    // crop column 0 = source column 5: padding
  EXPECT_EQ(c.sample.valid.at<uchar>(30, 20), 255);  // source column 5 + 20.5 * 80 / 96 ~ 22
}

TEST(Cda, DeterministicPerSeed) {
  const pad::RgbdSample s = indexSample();
  std::mt19937_64 a(10), b(10), c(11);
  for (int i = 0; i < 5; ++i) {
    const pad::CdaResult ra = pad::randomCropAugmentation(s, a);
    const pad::CdaResult rb = pad::randomCropAugmentation(s, b);
    EXPECT_EQ(ra.crop.x, rb.crop.x);
    EXPECT_EQ(ra.crop.y, rb.crop.y);
    EXPECT_EQ(ra.crop.width, rb.crop.width);
    EXPECT_EQ(ra.crop.height, rb.crop.height);
    EXPECT_TRUE(bitIdentical(ra.sample.rgb, rb.sample.rgb));
    EXPECT_TRUE(bitIdentical(ra.sample.depth, rb.sample.depth));
  }
  // Another seed gives other crops (5 crops from 21 x 15 sizes and many positions all equal: ~0).
  std::mt19937_64 a2(10);
  int same = 0;
  for (int i = 0; i < 5; ++i) {
    const pad::PixelRect x = pad::sampleCdaCrop(96, 72, a2), y = pad::sampleCdaCrop(96, 72, c);
    same += x.x == y.x && x.y == y.y && x.width == y.width && x.height == y.height;
  }
  EXPECT_LT(same, 5);
  // The documented draw order and formulas: width and height fractions, then column and row.
  std::mt19937_64 e1(12), e2(12);
  const pad::PixelRect r = pad::sampleCdaCrop(96, 72, e1);
  const int w = static_cast<int>(std::llround(96 * pad::uniformDraw(e2, 0.8, 1.0)));
  const int h = static_cast<int>(std::llround(72 * pad::uniformDraw(e2, 0.8, 1.0)));
  EXPECT_EQ(r.width, w);
  EXPECT_EQ(r.height, h);
  EXPECT_EQ(r.x, static_cast<int>(pad::indexDraw(e2, 96 - w + 1)));
  EXPECT_EQ(r.y, static_cast<int>(pad::indexDraw(e2, 72 - h + 1)));
}

TEST(Cda, CropSizesAndPositionsCoverTheirRanges) {
  std::mt19937_64 rng(13);
  int min_w = 1000, max_w = 0, max_x = 0;
  bool saw_x0 = false;
  for (int i = 0; i < 5000; ++i) {
    const pad::PixelRect r = pad::sampleCdaCrop(320, 240, rng);
    min_w = std::min(min_w, r.width);
    max_w = std::max(max_w, r.width);
    max_x = std::max(max_x, r.x);
    saw_x0 |= r.x == 0;
    ASSERT_LE(r.x + r.width, 320);
    ASSERT_LE(r.y + r.height, 240);
  }
  EXPECT_EQ(min_w, 256);  // round(0.8 * 320)
  EXPECT_EQ(max_w, 320);
  EXPECT_TRUE(saw_x0);
  EXPECT_GE(max_x, 60);  // up to 320 - 256 = 64
}

TEST(Cda, BadInputsAreInputErrors) {
  const pad::RgbdSample s = indexSample();
  expectInputError([&] { pad::applyCropAugmentation(s, pad::PixelRect{50, 0, 60, 72}); },
                   {"crop rectangle", "does not lie inside", "96x72"});
  expectInputError([&] { pad::applyCropAugmentation(s, pad::PixelRect{0, 0, 0, 10}); }, {"crop rectangle"});
  pad::RgbdSample bad = s;
  bad.depth = cv::Mat(72, 95, CV_32FC1, cv::Scalar(1.0f));
  expectInputError([&] { pad::applyCropAugmentation(bad, pad::PixelRect{0, 0, 10, 10}); },
                   {"CDA input sample", "depth image is 95x72"});
  bad = s;
  bad.rgb = cv::Mat(72, 96, CV_8UC4, cv::Scalar(0));
  std::mt19937_64 rng(1), ref(1);
  expectInputError([&] { pad::randomCropAugmentation(bad, rng); }, {"CDA input sample", "CV_8UC4"});
  EXPECT_EQ(rng(), ref());  // validated before drawing
  for (auto p : {pad::CdaParams{0.0, 1.0}, pad::CdaParams{-0.5, 1.0}, pad::CdaParams{double(NAN), 1.0}}) {
    expectInputError([&] { pad::sampleCdaCrop(96, 72, rng, p); }, {"CDA min_side_fraction"});
  }
  for (auto p : {pad::CdaParams{0.8, 1.2}, pad::CdaParams{0.9, 0.85}, pad::CdaParams{0.8, double(NAN)}}) {
    expectInputError([&] { pad::sampleCdaCrop(96, 72, rng, p); }, {"CDA max_side_fraction"});
  }
  expectInputError([&] { pad::sampleCdaCrop(0, 72, rng); }, {"CDA image size 0x72"});
}

// ---------------------------------------------------------------------------------------------------
// Flip
// ---------------------------------------------------------------------------------------------------

TEST(Flip, MirrorsPixelsIntrinsicsAndRoll) {
  pad::RgbdSample s = indexSample();
  s.valid = cv::Mat(72, 96, CV_8UC1, cv::Scalar(255));
  s.valid.colRange(0, 7).setTo(0);
  const pad::RgbdSample f = pad::flipHorizontally(s);
  for (int v = 0; v < 72; v += 5) {
    for (int u = 0; u < 96; ++u) {
      EXPECT_EQ(f.rgb.at<cv::Vec3b>(v, u), s.rgb.at<cv::Vec3b>(v, 95 - u));
      const float a = f.depth.at<float>(v, u), b = s.depth.at<float>(v, 95 - u);
      EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b)));
      EXPECT_EQ(f.valid.at<uchar>(v, u), s.valid.at<uchar>(v, 95 - u));
    }
  }
  EXPECT_EQ(f.intrinsics.cx, 95 - 41.3);
  EXPECT_EQ(f.intrinsics.cy, s.intrinsics.cy);
  EXPECT_EQ(f.intrinsics.fx, s.intrinsics.fx);
  EXPECT_EQ(f.pose.roll, -6 * kDeg);
  EXPECT_EQ(f.pose.pitch, s.pose.pitch);
  EXPECT_EQ(f.pose.height, s.pose.height);
}

TEST(Flip, DoubleFlipIsTheIdentity) {
  const pad::RgbdSample s = indexSample();
  const pad::RgbdSample ff = pad::flipHorizontally(pad::flipHorizontally(s));
  EXPECT_TRUE(bitIdentical(ff.rgb, s.rgb));
  EXPECT_TRUE(bitIdentical(ff.depth, s.depth));
  // cx -> W-1-cx -> cx can round in the last bit for some cx; 1e-12 px is far below any effect.
  EXPECT_NEAR(ff.intrinsics.cx, s.intrinsics.cx, 1e-12);
  EXPECT_EQ(ff.pose.roll, s.pose.roll);
  for (double r : {0.0, 0.3, -0.3, M_PI, -M_PI + 1e-9, 3.0}) {
    EXPECT_EQ(pad::flipRoll(pad::flipRoll(r)), r == -M_PI ? M_PI : r);
  }
  EXPECT_EQ(pad::flipRoll(M_PI), M_PI);  // (-pi, pi]: upside down stays +pi
  EXPECT_GT(pad::flipRoll(-M_PI + 1e-9), 0.0);
}

TEST(Flip, FlippedGeometryIsConsistent) {
  // The geometry of pixel (u, v) in the original equals that of (W-1-u, v) in the flipped view:
  // the ray's gravity component s = g . K^-1 q (what the CPP encoder uses) and the angle to the optical
  // axis. This ties the cx rule and the roll rule together, for an off-centre cx.
  const pad::RgbdSample s = indexSample();
  const pad::RgbdSample f = pad::flipHorizontally(s);
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(s.pose.pitch, s.pose.roll);
  const Eigen::Vector3d gf = pad::gravityFromPitchRoll(f.pose.pitch, f.pose.roll);
  for (int v = 0; v < 72; v += 9) {
    for (int u = 0; u < 96; u += 7) {
      const Eigen::Vector3d r = s.intrinsics.Kinv() * Eigen::Vector3d(u, v, 1);
      const Eigen::Vector3d rf = f.intrinsics.Kinv() * Eigen::Vector3d(95 - u, v, 1);
      EXPECT_NEAR(g.dot(r), gf.dot(rf), 1e-12);
      EXPECT_NEAR(r.norm(), rf.norm(), 1e-12);
      EXPECT_NEAR(r.x(), -rf.x(), 1e-12);
    }
  }
}

TEST(Flip, FlipCommutesWithMirroredPda) {
  // Flipping then rotating by (a, -b, -c) is the mirror image of rotating by (a, b, c) then flipping.
  const pad::RgbdSample s = indexSample();
  const pad::PdaAngles ang{0.05, 0.04, 0.06};
  const pad::RgbdSample x = pad::flipHorizontally(pad::applyPerspectiveAugmentation(s, ang).sample);
  const pad::RgbdSample y =
      pad::applyPerspectiveAugmentation(pad::flipHorizontally(s), pad::PdaAngles{ang.a, -ang.b, -ang.c}).sample;
  EXPECT_NEAR(x.pose.pitch, y.pose.pitch, 1e-12);
  EXPECT_NEAR(x.pose.roll, y.pose.roll, 1e-12);
  EXPECT_NEAR(x.intrinsics.cx, y.intrinsics.cx, 1e-12);
  // The warps agree up to float rounding of the two maps (sample positions differ by ~1e-5 px):
  // measured depth agreement on all but a handful of pixels at masks' and steps' edges.
  int agree = 0, total = 0;
  for (int v = 0; v < 72; ++v) {
    for (int u = 0; u < 96; ++u) {
      const float a = x.depth.at<float>(v, u), b = y.depth.at<float>(v, u);
      ++total;
      agree += (std::isnan(a) && std::isnan(b)) || std::abs(a - b) <= 1e-3f * std::abs(a);
    }
  }
  EXPECT_GE(agree, 0.99 * total);
}

TEST(Flip, RandomFlipIsDeterministicAndHonoursTheProbability) {
  const pad::RgbdSample s = indexSample(16, 12);
  std::mt19937_64 a(20), b(20);
  int flips = 0;
  for (int i = 0; i < 2000; ++i) {
    bool fa = false, fb = false;
    const pad::RgbdSample ra = pad::randomFlip(s, a, 0.5, &fa);
    pad::randomFlip(s, b, 0.5, &fb);
    ASSERT_EQ(fa, fb);
    flips += fa;
    EXPECT_EQ(ra.intrinsics.cx, fa ? 15 - s.intrinsics.cx : s.intrinsics.cx);
  }
  EXPECT_NEAR(flips, 1000, 120);  // binomial std 22: a 5.4 sigma bound
  std::mt19937_64 rng(21);
  bool f = true;
  pad::randomFlip(s, rng, 0.0, &f);
  EXPECT_FALSE(f);
  pad::randomFlip(s, rng, 1.0, &f);
  EXPECT_TRUE(f);
  for (double p : {-0.1, 1.1, double(NAN)}) {
    expectInputError([&] { pad::randomFlip(s, rng, p); }, {"flip probability"});
  }
  pad::RgbdSample bad = s;
  bad.intrinsics.width = 17;
  expectInputError([&] { pad::flipHorizontally(bad); }, {"flip input sample", "intrinsics are for a 17x12"});
  std::mt19937_64 r1(2), r2(2);
  expectInputError([&] { pad::randomFlip(bad, r1); }, {"flip input sample"});
  EXPECT_EQ(r1(), r2());
}

// ---------------------------------------------------------------------------------------------------
// RS weights and the weighted sampler
// ---------------------------------------------------------------------------------------------------

TEST(ResamplingWeights, HandComputedWeights) {
  // Pitch bins of 10 deg: 85 and 88 -> bin 8 (2 frames); 90 (given as pi/2, the bin's lower edge), 95,
  // 97.5 and 99.9 -> bin 9 (4 frames); 45 -> bin 4 (1 frame). B = 3 bins, N = 7.
  std::vector<pad::CameraPose> poses;
  for (double deg : {85.0, 90.0, 88.0, 95.0, 45.0, 97.5, 99.9}) {
    poses.push_back(pad::CameraPose{deg == 90.0 ? M_PI / 2 : deg * kDeg, 0.1, 1.5});
  }
  const std::vector<double> want_sum = {1.0 / 6, 1.0 / 12, 1.0 / 6, 1.0 / 12, 1.0 / 3, 1.0 / 12, 1.0 / 12};
  const std::vector<double> w = pad::resamplingWeights(poses);
  ASSERT_EQ(w.size(), 7u);
  double total = 0;
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(w[i], want_sum[i]) << i;
    total += w[i];
  }
  EXPECT_NEAR(total, 1.0, 1e-15);
  const std::vector<double> m = pad::resamplingWeights(poses, pad::WeightNormalisation::kMeanOne);
  double mean = 0;
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(m[i], 7 * want_sum[i]) << i;
    mean += m[i] / 7;
  }
  EXPECT_NEAR(mean, 1.0, 1e-15);
  // Pose-pool rows and bare pitches give the same; only the pitch counts (roll and height differ here).
  std::vector<pad::PoseSample> pool(7);
  std::vector<double> pitches;
  for (std::size_t i = 0; i < 7; ++i) {
    pool[i].pitch = poses[i].pitch;
    pool[i].roll = 0.01 * i;
    pool[i].position.z() = 0.5 + 0.3 * i;
    pitches.push_back(poses[i].pitch);
  }
  EXPECT_EQ(pad::resamplingWeights(pool), w);
  EXPECT_EQ(pad::pitchResamplingWeights(pitches), w);
  // One bin only: uniform weights.
  EXPECT_EQ(pad::pitchResamplingWeights({1.6, 1.62, 1.65}),
            std::vector<double>({1.0 / 3, 1.0 / 3, 1.0 / 3}));
}

TEST(ResamplingWeights, BadInputsAreInputErrors) {
  expectInputError([] { pad::pitchResamplingWeights({}); }, {"RS weights", "empty"});
  expectInputError([] { pad::pitchResamplingWeights({1.0, NAN, 1.2}); }, {"RS weights", "pose 1", "non-finite"});
  expectInputError([] { pad::resamplingWeights(std::vector<pad::CameraPose>{{INFINITY, 0, 1}}); },
                   {"pose 0"});
}

TEST(WeightedIndexSampler, DrawsInProportionDeterministically) {
  const pad::WeightedIndexSampler sampler({0.5, 0.0, 0.25, 0.25});
  EXPECT_EQ(sampler.size(), 4u);
  EXPECT_DOUBLE_EQ(sampler.probability(0), 0.5);
  EXPECT_DOUBLE_EQ(sampler.probability(1), 0.0);
  EXPECT_DOUBLE_EQ(sampler.probability(3), 0.25);
  std::mt19937_64 a(30), b(30);
  const std::vector<std::size_t> da = sampler.draw(a, 40000), db = sampler.draw(b, 40000);
  EXPECT_EQ(da, db);
  std::vector<int> counts(4, 0);
  for (std::size_t i : da) ++counts[i];
  EXPECT_EQ(counts[1], 0);  // zero weight: never drawn
  EXPECT_NEAR(counts[0], 20000, 600);  // binomial std 100 (0.25) and 87 (0.25): ~6 sigma bounds
  EXPECT_NEAR(counts[2], 10000, 520);
  EXPECT_NEAR(counts[3], 10000, 520);
  // The documented rule: u = unitDraw * sum, first cumulative weight above u.
  std::mt19937_64 e1(31), e2(31);
  for (int i = 0; i < 100; ++i) {
    const double u = pad::unitDraw(e2) * 1.0;
    const std::size_t want = u < 0.5 ? 0 : (u < 0.75 ? 2 : 3);
    EXPECT_EQ(sampler.draw(e1), want);
  }
  // Mean-one weights define the same distribution as sum-one weights.
  const pad::WeightedIndexSampler scaled({2.0, 0.0, 1.0, 1.0});
  std::mt19937_64 c(30);
  EXPECT_EQ(scaled.draw(c, 40000), da);
}

TEST(WeightedIndexSampler, RsWeightsBalanceABiasedPool) {
  // 90 % of frames near the horizon, 10 % looking down at 60 deg: RS draws both bins about equally.
  std::vector<double> pitch;
  for (int i = 0; i < 900; ++i) pitch.push_back((90.0 + 0.01 * i) * kDeg);
  for (int i = 0; i < 100; ++i) pitch.push_back((60.0 + 0.05 * i) * kDeg);
  const pad::WeightedIndexSampler sampler(pad::pitchResamplingWeights(pitch));
  std::mt19937_64 rng(32);
  int down = 0;
  for (std::size_t i : sampler.draw(rng, 20000)) down += i >= 900;
  EXPECT_NEAR(down, 10000, 450);  // binomial std 71
}

TEST(WeightedIndexSampler, BadInputsAreInputErrors) {
  expectInputError([] { pad::WeightedIndexSampler({}); }, {"weighted sampler", "empty"});
  expectInputError([] { pad::WeightedIndexSampler({0.0, 0.0}); }, {"all weights are zero"});
  expectInputError([] { pad::WeightedIndexSampler({1.0, -0.5}); }, {"weight 1 is -0.5"});
  expectInputError([] { pad::WeightedIndexSampler({NAN}); }, {"weight 0", "finite"});
  expectInputError([] { pad::WeightedIndexSampler({1.0, INFINITY}); }, {"weight 1"});
  expectInputError([] { pad::WeightedIndexSampler({1e308, 1e308}); }, {"overflows"});
  const pad::WeightedIndexSampler s({1.0});
  expectInputError([&] { s.probability(1); }, {"index 1 is out of range"});
}

TEST(RandomDraws, IndexDrawIsUnbiasedAndInRange) {
  std::mt19937_64 rng(40);
  std::vector<int> counts(3, 0);
  for (int i = 0; i < 30000; ++i) {
    const std::uint64_t x = pad::indexDraw(rng, 3);
    ASSERT_LT(x, 3u);
    ++counts[x];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);  // std 82
  EXPECT_EQ(pad::indexDraw(rng, 1), 0u);
  std::mt19937_64 r1(41), r2(41);
  EXPECT_EQ(pad::indexDraw(r1, 0), 0u);
  EXPECT_EQ(r1(), r2());  // n = 0 consumes nothing
  EXPECT_EQ(pad::uniformDraw(r1, 2.0, 2.0), 2.0);
}
