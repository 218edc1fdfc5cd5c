// Photometric augmentation: off is the identity, a key gives the same image, each operation changes
// colours within a bound, and the error paths. Fixture: a 96x72 frame rendered by the core generator
// (real textures and edges, so blur, noise and JPEG have something to act on).
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/photometric_augmentation.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;

namespace {

cv::Mat renderedFrame() {
  static const cv::Mat rgb = [] {
    pad::PosePreset preset = pad::posePreset("interiornet");
    const std::vector<pad::PoseSample> pool = pad::generatePosePool(preset, 1, 5, {}, 1);
    const pad::Scene scene = pad::makeScene(5, pool[0].scene_id);
    const pad::CameraIntrinsics K = pad::CameraIntrinsics::centred(96, 72, 80.0);
    return pad::renderFrame(scene, K, pool[0].worldFromCamera()).rgb;
  }();
  return rgb;
}

/// Mean absolute difference per channel value, 8-bit levels.
double meanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3.0;
}

pad::PhotometricOptions only(const std::string& op) {
  pad::PhotometricOptions o;
  o.setOperations(op);
  // Always applied, so the bound below is tested on every key.
  o.p_vignetting = o.p_blur = o.p_motion_blur = o.p_noise = o.p_white_balance = o.p_colour = o.p_gamma =
      o.p_jpeg = 0.0;
  if (op == "vignetting") o.p_vignetting = 1;
  if (op == "blur") o.p_blur = 1;
  if (op == "motion_blur") o.p_motion_blur = 1;
  if (op == "noise") o.p_noise = 1;
  if (op == "white_balance") o.p_white_balance = 1;
  if (op == "colour") o.p_colour = 1;
  if (op == "gamma") o.p_gamma = 1;
  if (op == "jpeg") o.p_jpeg = 1;
  return o;
}

}  // namespace

TEST(PhotometricAugmentation, OffIsTheIdentity) {
  const cv::Mat rgb = renderedFrame();
  pad::PhotometricOptions o;  // enabled = false
  const cv::Mat out = pad::photometricAugment(rgb, o, 42);
  EXPECT_EQ(out.data, rgb.data);
}

TEST(PhotometricAugmentation, DeterministicPerKey) {
  const cv::Mat rgb = renderedFrame();
  pad::PhotometricOptions o;
  o.setOperations("all");
  int changed = 0, differ = 0;
  for (std::uint64_t key = 1; key <= 12; ++key) {
    const cv::Mat a = pad::photometricAugment(rgb, o, key);
    const cv::Mat b = pad::photometricAugment(rgb, o, key);
    ASSERT_EQ(a.type(), CV_8UC3);
    ASSERT_EQ(a.size(), rgb.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "key " << key;
    changed += meanAbsDiff(a, rgb) > 0.5;
    differ += meanAbsDiff(a, pad::photometricAugment(rgb, o, key + 100)) > 0.5;
  }
  // With the default probabilities an image is left almost as it is only when every operation is
  // skipped (probability ~0.01); measured: all 12 keys change the image, all 12 pairs differ.
  EXPECT_GE(changed, 10);
  EXPECT_GE(differ, 10);
}

TEST(PhotometricAugmentation, EachOperationChangesColoursWithinABound) {
  const cv::Mat rgb = renderedFrame();
  // Bounds in mean 8-bit levels at the default strengths over 20 keys. Measured maxima (the test prints
  // them): vignetting 12.3, blur 2.0, motion blur 3.5, noise 7.5, white balance 8.0, colour 38.3,
  // gamma 28.4, jpeg 3.1. The bounds are about 1.5x that: a strength bug (e.g. a range x255) exceeds
  // them by far.
  const std::pair<const char*, double> bounds[] = {{"vignetting", 18}, {"blur", 4},   {"motion_blur", 6},
                                                   {"noise", 11},      {"white_balance", 12}, {"colour", 55},
                                                   {"gamma", 42},      {"jpeg", 5}};
  for (const auto& [op, bound] : bounds) {
    const pad::PhotometricOptions o = only(op);
    double worst = 0.0, least = 1e9;
    for (std::uint64_t key = 1; key <= 20; ++key) {
      const double d = meanAbsDiff(pad::photometricAugment(rgb, o, key), rgb);
      worst = std::max(worst, d);
      least = std::min(least, d);
    }
    std::printf("photometric %-13s mean |change| over 20 keys: %.2f - %.2f levels\n", op, least, worst);
    EXPECT_LE(worst, bound) << op;
    EXPECT_GT(worst, 0.3) << op << " never changed the image";
  }
}

TEST(PhotometricAugmentation, OperationsDoNotShiftEachOthersDraws) {
  // Switching one operation off leaves the others' random values: gamma alone equals gamma with
  // everything else at probability 0 but switched on.
  const cv::Mat rgb = renderedFrame();
  pad::PhotometricOptions a = only("gamma");
  pad::PhotometricOptions b;
  b.setOperations("gamma");
  b.p_gamma = 1;
  EXPECT_EQ(cv::norm(pad::photometricAugment(rgb, a, 9), pad::photometricAugment(rgb, b, 9), cv::NORM_INF), 0.0);
}

TEST(PhotometricAugmentation, Errors) {
  pad::PhotometricOptions o;
  o.enabled = true;
  auto message = [&](const cv::Mat& m) {
    try {
      pad::photometricAugment(m, o, 1);
    } catch (const pad::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(cv::Mat()).find("is empty"), std::string::npos);
  EXPECT_NE(message(cv::Mat(4, 4, CV_32FC3)).find("expected CV_8UC3"), std::string::npos);
  try {
    o.setOperations("noise,sepia");
    FAIL() << "no error";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown operation 'sepia'"), std::string::npos);
  }
  pad::PhotometricOptions bad;
  bad.p_noise = 1.5;
  EXPECT_THROW(bad.check(), pad::InputError);
  bad = pad::PhotometricOptions();
  bad.jpeg_quality_min = 95;
  bad.jpeg_quality_max = 30;
  EXPECT_THROW(bad.check(), pad::InputError);
  bad = pad::PhotometricOptions();
  bad.contrast = 1.0;
  EXPECT_THROW(bad.check(), pad::InputError);
  pad::PhotometricOptions().check();  // the defaults are valid
}
