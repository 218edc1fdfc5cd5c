// ModelInputBuilder and depthToSource (model_input.h): the per-frame preprocessing shared by the
// predictor and the trainer, checked against direct computations on random images.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/geometry/model_input.h"

namespace pad = pose_aware_depth;

namespace {

pad::ModelInputSpec spec(int w, int h, pad::PoseEncoding e) {
  pad::ModelInputSpec s;
  s.width = w;
  s.height = h;
  s.encoding = e;
  return s;
}

cv::Mat randomRgb(int w, int h, int seed) {
  cv::Mat m(h, w, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

// The 8-bit value the builder saw for channel c at model pixel (u, v): inverts (x / 255) * 2 - 1.
double levelAt(const std::vector<float>& in, int w, int h, int c, int u, int v) {
  return (in[(static_cast<std::size_t>(c) * h + v) * w + u] + 1.0) * 255.0 / 2.0;
}

// An exact integer shrink (640x480 -> 160x120, factor 4, is the nodelet's common case) is the area mean
// of each f x f block, rounded: within 0.5 level (+ float rounding) of the exact mean. Factors 2 and 4
// take the compile-time paths, 5 the generic one.
TEST(ModelInputBuilder, IntegerShrinkIsTheRoundedBlockMean) {
  for (int f : {2, 4, 5}) {
    const cv::Mat rgb = randomRgb(40 * f, 30 * f, f);
    pad::ModelInputBuilder b(spec(40, 30, pad::PoseEncoding::kNone));
    std::vector<float> in(b.floatCount());
    b.build(rgb, pad::CameraIntrinsics::centred(40 * f, 30 * f, 35.0 * f), nullptr, in.data());
    double worst = 0.0;
    for (int v = 0; v < 30; ++v) {
      for (int u = 0; u < 40; ++u) {
        for (int c = 0; c < 3; ++c) {
          double sum = 0.0;
          for (int dv = 0; dv < f; ++dv) {
            for (int du = 0; du < f; ++du) sum += rgb.at<cv::Vec3b>(f * v + dv, f * u + du)[c];
          }
          worst = std::max(worst, std::fabs(levelAt(in, 40, 30, c, u, v) - sum / (f * f)));
        }
      }
    }
    EXPECT_LE(worst, 0.5 + 1e-4) << "factor " << f;
    EXPECT_GT(worst, 0.1) << "factor " << f;  // the input really was averaged, not sampled
  }
}

// It also agrees with OpenCV's INTER_AREA to one level (ties may round the other way).
TEST(ModelInputBuilder, IntegerShrinkMatchesInterAreaToOneLevel) {
  const cv::Mat rgb = randomRgb(480, 360, 2);  // factor 3
  pad::ModelInputBuilder b(spec(160, 120, pad::PoseEncoding::kNone));
  std::vector<float> in(b.floatCount());
  b.build(rgb, pad::CameraIntrinsics::centred(480, 360, 400.0), nullptr, in.data());
  cv::Mat area;
  cv::resize(rgb, area, cv::Size(160, 120), 0, 0, cv::INTER_AREA);
  double worst = 0.0;
  for (int v = 0; v < 120; ++v) {
    for (int u = 0; u < 160; ++u) {
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(levelAt(in, 160, 120, c, u, v) - area.at<cv::Vec3b>(v, u)[c]));
    }
  }
  EXPECT_LE(worst, 1.0 + 1e-4);
}

// A non-integer factor goes through INTER_AREA itself: equal to the level (to float rounding).
TEST(ModelInputBuilder, NonIntegerShrinkIsInterArea) {
  const cv::Mat rgb = randomRgb(400, 300, 3);
  pad::ModelInputBuilder b(spec(160, 120, pad::PoseEncoding::kNone));
  std::vector<float> in(b.floatCount());
  b.build(rgb, pad::CameraIntrinsics::centred(400, 300, 350.0), nullptr, in.data());
  cv::Mat area;
  cv::resize(rgb, area, cv::Size(160, 120), 0, 0, cv::INTER_AREA);
  for (int v = 0; v < 120; v += 7) {
    for (int u = 0; u < 160; u += 5) {
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(levelAt(in, 160, 120, c, u, v), area.at<cv::Vec3b>(v, u)[c], 1e-3);
    }
  }
}

// A 16:9 image is centre-cropped to 4:3 first (then shrunk by 3), and the CPP channel is the encoder's
// map for the cropped and scaled intrinsics.
TEST(ModelInputBuilder, CropsToTheModelAspectAndEncodesTheCroppedCamera) {
  const cv::Mat rgb = randomRgb(640, 360, 4);
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(640, 360, 450.0);
  pad::ModelInputBuilder b(spec(160, 120, pad::PoseEncoding::kCpp));
  std::vector<float> in(b.floatCount());
  const pad::CameraPose pose{1.3, 0.1, 1.4};
  b.build(rgb, k, &pose, in.data());
  const pad::ModelGeometry& g = b.geometry();
  EXPECT_EQ(g.crop.x, 80);
  EXPECT_EQ(g.crop.y, 0);
  EXPECT_EQ(g.crop.width, 480);
  EXPECT_EQ(g.crop.height, 360);
  // Block (0, 0) of the model input comes from source columns 80..82.
  double sum = 0.0;
  for (int dv = 0; dv < 3; ++dv) {
    for (int du = 0; du < 3; ++du) sum += rgb.at<cv::Vec3b>(dv, 80 + du)[1];
  }
  EXPECT_NEAR(levelAt(in, 160, 120, 1, 0, 0), sum / 9.0, 0.5 + 1e-4);
  pad::CppEncoderOptions o;
  const pad::CppEncoder enc(g.model, o);
  std::vector<float> map(enc.floatCount());
  enc.encodeInto(pose, map.data(), map.size());
  for (std::size_t i = 0; i < map.size(); ++i) ASSERT_EQ(in[3 * 160 * 120 + i], map[i]) << "pixel " << i;
}

// A model-size frame is used in place; a later, larger frame must not be shrunk into that caller's
// buffer (the builder's scratch image never views caller memory).
TEST(ModelInputBuilder, NeverWritesIntoACallersImage) {
  const cv::Mat small = randomRgb(160, 120, 5);
  const cv::Mat small_copy = small.clone();
  const cv::Mat large = randomRgb(320, 240, 6);
  pad::ModelInputBuilder b(spec(160, 120, pad::PoseEncoding::kNone));
  std::vector<float> in(b.floatCount());
  b.build(small, pad::CameraIntrinsics::centred(160, 120, 150.0), nullptr, in.data());
  b.build(large, pad::CameraIntrinsics::centred(320, 240, 300.0), nullptr, in.data());
  EXPECT_EQ(cv::norm(small, small_copy, cv::NORM_INF), 0.0);
}

// depthToSource: NaN outside the crop (and only there), bilinear inside.
TEST(DepthToSource, NanExactlyOutsideTheCrop) {
  const pad::ModelGeometry g =
      pad::modelGeometry(pad::CameraIntrinsics::centred(640, 360, 450.0), spec(160, 120, pad::PoseEncoding::kCpp));
  cv::Mat model(120, 160, CV_32FC1, cv::Scalar(2.5f));
  model.at<float>(60, 80) = 5.0f;
  const cv::Mat fresh = pad::depthToSource(model, g);
  ASSERT_EQ(fresh.cols, 640);
  ASSERT_EQ(fresh.rows, 360);
  EXPECT_TRUE(std::isnan(fresh.at<float>(100, 79)));
  EXPECT_TRUE(std::isnan(fresh.at<float>(100, 560)));
  EXPECT_FLOAT_EQ(fresh.at<float>(0, 80), 2.5f);
  EXPECT_FLOAT_EQ(fresh.at<float>(359, 559), 2.5f);
  // Model pixel (80, 60) is the centre of source block rows 180..182, columns 80 + 240..242.
  EXPECT_FLOAT_EQ(fresh.at<float>(181, 80 + 241), 5.0f);

  int nan = 0;
  for (int v = 0; v < fresh.rows; ++v) {
    for (int u = 0; u < fresh.cols; ++u) nan += std::isnan(fresh.at<float>(v, u)) ? 1 : 0;
  }
  EXPECT_EQ(nan, 2 * 80 * 360);  // exactly the two side bands
}

}  // namespace
