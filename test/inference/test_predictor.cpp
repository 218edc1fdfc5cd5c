// DepthPredictor and PoseRegressor (depth_predictor.h, pose_regressor.h): the model contract round trip,
// the pose channel the network sees against the core CPP encoder for the cropped and scaled intrinsics,
// NaN outside the centre crop, RGB-only and pose models, and every load error path.
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <functional>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "eval_test_support.h"
#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/model_contract.h"
#include "pose_aware_depth/inference/pose_regressor.h"

namespace pose_aware_depth {
namespace {

using eval_test::kModelHeight;
using eval_test::kModelWidth;
using eval_test::models;

constexpr double kDeg = M_PI / 180.0;

cv::Mat randomRgb(int width, int height, int seed) {
  cv::Mat rgb(height, width, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(rgb, cv::RNG::UNIFORM, 0, 256);
  return rgb;
}

/// Expects a ModelLoadError (an InputError) whose message contains every part.
template <typename F>
void expectLoadError(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no ModelLoadError";
  } catch (const ModelLoadError& e) {
    const std::string what = e.what();
    for (const std::string& p : parts) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
  }
}

TEST(DepthPredictor, ContractRoundTrip) {
  DepthPredictor predictor(models().cpp);
  const ModelContract& c = predictor.contract();
  EXPECT_TRUE(c.isDepth());
  EXPECT_EQ(c.architecture, "unet");
  EXPECT_EQ(c.input_width, kModelWidth);
  EXPECT_EQ(c.input_height, kModelHeight);
  EXPECT_EQ(c.input_channels, 4);
  EXPECT_EQ(c.pose_encoding, PoseEncoding::kCpp);
  EXPECT_EQ(c.ceiling_m, 3.0);
  EXPECT_EQ(c.clip_tau_m, 20.0);
  EXPECT_EQ(c.depth_min_m, 1.0);
  EXPECT_EQ(c.depth_max_m, 10.0);
  EXPECT_TRUE(predictor.needsPose());
  // Keys the parser does not know (written by make_models.py) survive a round trip.
  ASSERT_TRUE(c.document.contains("parameters"));
  ASSERT_TRUE(c.document.contains("init_seed"));

  const ModelContract back = ModelContract::fromJson(c.toJson(), "round trip");
  EXPECT_EQ(back.architecture, c.architecture);
  EXPECT_EQ(back.input_width, c.input_width);
  EXPECT_EQ(back.input_height, c.input_height);
  EXPECT_EQ(back.input_channels, c.input_channels);
  EXPECT_EQ(back.pose_encoding, c.pose_encoding);
  EXPECT_EQ(back.ceiling_m, c.ceiling_m);
  EXPECT_EQ(back.clip_tau_m, c.clip_tau_m);
  EXPECT_EQ(back.document, nlohmann::json::parse(c.toJson()));
  EXPECT_EQ(back.document["parameters"], c.document["parameters"]);
  EXPECT_EQ(back.toJson(), c.toJson());

  // Edited fields are written back by toJson().
  ModelContract edited = c;
  edited.ceiling_m = 2.5;
  edited.document["training"] = {{"mode", "cpp"}};
  const ModelContract e2 = ModelContract::fromJson(edited.toJson(), "edited");
  EXPECT_EQ(e2.ceiling_m, 2.5);
  EXPECT_EQ(e2.document["training"]["mode"], "cpp");

  // Pose contracts round-trip too.
  PoseRegressor pose(models().pose);
  const ModelContract pb = ModelContract::fromJson(pose.contract().toJson(), "pose round trip");
  EXPECT_EQ(pb.kind, ModelKind::kPose);
  EXPECT_EQ(pb.input_channels, 3);

  // Inconsistent documents are rejected naming the source and the field.
  nlohmann::json bad = nlohmann::json::parse(c.toJson());
  bad["input"]["channels"] = 6;
  bad["input"].erase("layout");
  try {
    ModelContract::fromJson(bad.dump(), "edited.pt");
    ADD_FAILURE() << "inconsistent channels accepted";
  } catch (const InputError& ex) {
    EXPECT_NE(std::string(ex.what()).find("edited.pt"), std::string::npos);
    EXPECT_NE(std::string(ex.what()).find("needs 4"), std::string::npos) << ex.what();
  }
  EXPECT_THROW(ModelContract::fromJson("{not json", "x"), InputError);
  bad = nlohmann::json::parse(c.toJson());
  bad["format"] = "something/else";
  EXPECT_THROW(ModelContract::fromJson(bad.dump(), "x"), InputError);
}

// What a contract may ask for is bounded (model_contract.h), so a hostile file cannot make a loader
// allocate gigabytes: sides, pixel count, channels and lengths, and integer fields that are not
// integers (nlohmann's get<int>() of 1e300 would be an out-of-range conversion).
TEST(ModelContractBounds, RefusesSizesChannelsAndLengthsBeyondTheLimits) {
  const nlohmann::json good = {{"format", ModelContract::kFormat}, {"kind", "depth"},
                               {"input", {{"width", 160}, {"height", 120}, {"channels", 4}}},
                               {"pose_encoding", "cpp"}};
  EXPECT_EQ(ModelContract::fromJson(good.dump(), "ok.pt").input_width, 160);
  struct Case {
    const char* what;
    std::function<void(nlohmann::json&)> edit;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"width 100000", [](nlohmann::json& j) { j["input"]["width"] = 100000; }, "input.width' = 100000 is outside [1, 4096]"},
      {"height 0", [](nlohmann::json& j) { j["input"]["height"] = 0; }, "input.height' = 0 is outside [1, 4096]"},
      {"negative", [](nlohmann::json& j) { j["input"]["width"] = -3; }, "outside [1, 4096]"},
      {"2^40", [](nlohmann::json& j) { j["input"]["width"] = 1LL << 40; }, "outside [1, 4096]"},
      {"uint64", [](nlohmann::json& j) { j["input"]["width"] = 18446744073709551615ULL; }, "outside [1, 4096]"},
      {"float", [](nlohmann::json& j) { j["input"]["width"] = 1e300; }, "input.width' must be an integer"},
      {"4096 x 4096", [](nlohmann::json& j) { j["input"]["width"] = 4096; j["input"]["height"] = 4096; },
       "more than 8388608 pixels"},
      {"channels", [](nlohmann::json& j) { j["input"]["channels"] = 1000; }, "input.channels' = 1000 is outside [1, 64]"},
      {"depth max", [](nlohmann::json& j) { j["depth"] = {{"min_m", 1.0}, {"max_m", 1e9}}; }, "max_m <= 1000"},
      {"ceiling", [](nlohmann::json& j) { j["ceiling_m"] = 1e12; }, "ceiling_m must be in (0, 1000]"},
      {"tau", [](nlohmann::json& j) { j["clip_tau_m"] = -1.0; }, "clip_tau_m must be in (0, 1000]"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = good;
    c.edit(j);
    try {
      ModelContract::fromJson(j.dump(), "hostile.pt");
      ADD_FAILURE() << c.what << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("hostile.pt"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << c.what << ": " << e.what();
    }
  }
  // The largest accepted input: 4096 x 2048 = 2^23 pixels.
  nlohmann::json big = good;
  big["input"]["width"] = 4096;
  big["input"]["height"] = 2048;
  EXPECT_EQ(ModelContract::fromJson(big.dump(), "big.pt").input_height, 2048);
  // Control bytes in a string field are escaped in the message.
  nlohmann::json esc = good;
  esc["pose_encoding"] = "cpp\x1b[2J";
  try {
    ModelContract::fromJson(esc.dump(), "esc.pt");
    ADD_FAILURE() << "bad encoding accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\x1b'), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cpp\\x1B[2J"), std::string::npos) << e.what();
  }
}

// A 640x360 (16:9) image into the 32x24 (4:3) model: centre crop 480x360 at column 80, then a
// 1/15 scale. Hand-computed intrinsics (CONVENTIONS.md): f' = 500 / 15, cx' = (319.5 - 80 + 0.5) / 15
// - 0.5 = 15.5, cy' = (179.5 + 0.5) / 15 - 0.5 = 11.5: the centred principal point of 32x24.
TEST(DepthPredictor, PoseChannelEqualsCoreEncoderForCroppedScaledIntrinsics) {
  const CameraIntrinsics source = CameraIntrinsics::centred(640, 360, 500.0);
  const CameraPose pose{80 * kDeg, 7 * kDeg, 1.3};
  const cv::Mat rgb = randomRgb(640, 360, 1);
  for (const std::string& path : {models().cpp, models().clip}) {
    SCOPED_TRACE(path);
    DepthPredictor predictor(path);
    const DepthPrediction p = predictor.predict(rgb, source, &pose);
    ASSERT_TRUE(p.pose_used);
    ASSERT_EQ(p.pose_map.type(), CV_32FC1);
    ASSERT_EQ(p.pose_map.size(), cv::Size(kModelWidth, kModelHeight));
    const CameraIntrinsics& m = p.model_intrinsics;
    EXPECT_NEAR(m.fx, 500.0 / 15.0, 1e-12);
    EXPECT_NEAR(m.fy, 500.0 / 15.0, 1e-12);
    EXPECT_NEAR(m.cx, 15.5, 1e-12);
    EXPECT_NEAR(m.cy, 11.5, 1e-12);
    EXPECT_EQ(m.width, kModelWidth);
    EXPECT_EQ(m.height, kModelHeight);

    CameraIntrinsics expected;
    expected.fx = expected.fy = 500.0 / 15.0;
    expected.cx = 15.5;
    expected.cy = 11.5;
    expected.width = kModelWidth;
    expected.height = kModelHeight;
    CppEncoderOptions opt;
    const bool clip = path == models().clip;
    opt.variant = clip ? CppVariant::kClip : CppVariant::kAtan;
    opt.ceiling_m = predictor.contract().ceiling_m;
    opt.clip_tau_m = predictor.contract().clip_tau_m;
    const CppMap want = CppEncoder(expected, opt).encode(pose);
    // Same encoder on intrinsics equal to ~1e-15: measured max difference 0; bound 1e-6 (the
    // encoder's float output resolution near pi/2 is ~1e-7).
    double max_diff = 0.0;
    cv::Mat diff;
    cv::absdiff(p.pose_map, want.planes[0], diff);
    cv::minMaxLoc(diff, nullptr, &max_diff);
    EXPECT_LE(max_diff, 1e-6);
    std::cout << "measured: " << path << " pose map vs CppEncoder max |diff| " << max_diff << "\n";
    // And against the double-precision definition at the corners and the centre: the encoder's
    // documented error is ~2.4e-7; bound 1e-6.
    for (const cv::Point& q : {cv::Point(0, 0), cv::Point(31, 0), cv::Point(16, 12), cv::Point(0, 23), cv::Point(31, 23)}) {
      const double ref = cppReferenceValue(expected, opt, pose, q.x, q.y);
      EXPECT_NEAR(p.pose_map.at<float>(q), ref, 1e-6) << q;
    }
    // The map is not constant (the pose really reached it): atan spans ~0.3 rad over this view.
    double lo, hi;
    cv::minMaxLoc(p.pose_map, &lo, &hi);
    EXPECT_GT(hi - lo, 0.05);
  }
}

// A ceiling override changes the C of the pose channel (and nothing else); NaN or <= 0 keeps the
// contract's. The override's map is the core encoder's at that C, to the same 1e-6 as above.
TEST(DepthPredictor, CeilingOverrideReachesThePoseChannel) {
  const CameraIntrinsics source = CameraIntrinsics::centred(64, 48, 60.0);
  const CameraPose pose{100 * kDeg, -3 * kDeg, 1.2};
  const cv::Mat rgb = randomRgb(64, 48, 2);
  DepthPredictor contract_c(models().cpp);
  DepthPredictor nan_c(models().cpp, std::numeric_limits<double>::quiet_NaN());
  DepthPredictor zero_c(models().cpp, 0.0);
  DepthPredictor low_c(models().cpp, 2.2);
  EXPECT_EQ(nan_c.ceiling(), contract_c.contract().ceiling_m);
  EXPECT_EQ(zero_c.ceiling(), contract_c.contract().ceiling_m);
  EXPECT_EQ(low_c.ceiling(), 2.2);
  const DepthPrediction a = contract_c.predict(rgb, source, &pose);
  const DepthPrediction b = low_c.predict(rgb, source, &pose);
  CppEncoderOptions opt;
  opt.ceiling_m = 2.2;
  const CppMap want = CppEncoder(a.model_intrinsics, opt).encode(pose);
  double max_diff = 0.0;
  cv::Mat diff;
  cv::absdiff(b.pose_map, want.planes[0], diff);
  cv::minMaxLoc(diff, nullptr, &max_diff);
  EXPECT_LE(max_diff, 1e-6);
  // Upward rays hit the lower ceiling sooner: the maps differ, and so does the depth.
  cv::absdiff(a.pose_map, b.pose_map, diff);
  cv::minMaxLoc(diff, nullptr, &max_diff);
  EXPECT_GT(max_diff, 1e-3);
  cv::absdiff(a.model_depth, b.model_depth, diff);
  cv::minMaxLoc(diff, nullptr, &max_diff);
  EXPECT_GT(max_diff, 0.0);
}

TEST(DepthPredictor, InputResolutionOutputIsNaNOutsideTheCropOnly) {
  DepthPredictor predictor(models().cpp);
  const CameraIntrinsics source = CameraIntrinsics::centred(640, 360, 500.0);
  const CameraPose pose{95 * kDeg, -3 * kDeg, 1.5};
  const DepthPrediction p = predictor.predict(randomRgb(640, 360, 2), source, &pose);
  ASSERT_EQ(p.depth.size(), cv::Size(640, 360));
  ASSERT_EQ(p.depth.type(), CV_32FC1);
  EXPECT_EQ(p.intrinsics.width, 640);
  EXPECT_EQ(p.intrinsics.cx, source.cx);
  int nan_inside = 0, finite_outside = 0, out_of_range = 0;
  for (int v = 0; v < 360; ++v) {
    for (int u = 0; u < 640; ++u) {
      const float d = p.depth.at<float>(v, u);
      const bool inside = u >= 80 && u < 560;
      if (inside && !std::isfinite(d)) ++nan_inside;
      if (!inside && !std::isnan(d)) ++finite_outside;
      if (inside && std::isfinite(d) && (d < 1.0f || d > 10.0f)) ++out_of_range;
    }
  }
  EXPECT_EQ(nan_inside, 0);
  EXPECT_EQ(finite_outside, 0);
  EXPECT_EQ(out_of_range, 0);  // tanh output de-normalised to [1, 10] m
  // The model-resolution output has no NaN at all.
  EXPECT_EQ(p.model_depth.size(), cv::Size(kModelWidth, kModelHeight));
  EXPECT_EQ(cv::countNonZero(p.model_depth != p.model_depth), 0);
  // kModel resolution returns the model-size depth and the model intrinsics.
  const DepthPrediction pm = predictor.predict(randomRgb(640, 360, 2), source, &pose, OutputResolution::kModel);
  EXPECT_EQ(pm.depth.size(), cv::Size(kModelWidth, kModelHeight));
  EXPECT_NEAR(pm.intrinsics.fx, 500.0 / 15.0, 1e-12);
}

TEST(DepthPredictor, RgbOnlyModelRunsWithoutPose) {
  DepthPredictor predictor(models().none);
  EXPECT_FALSE(predictor.needsPose());
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 50.0);
  const DepthPrediction p = predictor.predict(randomRgb(64, 48, 3), k, nullptr);
  EXPECT_FALSE(p.pose_used);
  EXPECT_TRUE(p.pose_map.empty());
  EXPECT_EQ(p.depth.size(), cv::Size(64, 48));
  EXPECT_EQ(cv::countNonZero(p.depth != p.depth), 0);  // same aspect: no crop, no NaN
  // A pose given to an RGB-only model is ignored: identical output.
  const CameraPose pose{60 * kDeg, 10 * kDeg, 0.5};
  const DepthPrediction q = predictor.predict(randomRgb(64, 48, 3), k, &pose);
  EXPECT_EQ(cv::norm(p.depth, q.depth, cv::NORM_INF), 0.0);
}

TEST(DepthPredictor, PoseModelWithoutPoseThrowsInputError) {
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 50.0);
  for (const std::string& path : {models().cpp, models().blind}) {
    DepthPredictor predictor(path);
    EXPECT_TRUE(predictor.needsPose());
    try {
      predictor.predict(randomRgb(64, 48, 4), k, nullptr);
      ADD_FAILURE() << path << ": no InputError without a pose";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("pose"), std::string::npos) << e.what();
    }
  }
}

TEST(DepthPredictor, BlindModelIgnoresTheImage) {
  DepthPredictor predictor(models().blind);
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 50.0);
  const CameraPose pose{90 * kDeg, 0, 1.5};
  const DepthPrediction a = predictor.predict(randomRgb(64, 48, 5), k, &pose);
  const DepthPrediction b = predictor.predict(randomRgb(64, 48, 6), k, &pose);
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
  const CameraPose other{70 * kDeg, 5 * kDeg, 1.2};
  const DepthPrediction c = predictor.predict(randomRgb(64, 48, 5), k, &other);
  EXPECT_GT(cv::norm(a.depth, c.depth, cv::NORM_INF), 0.0);
}

// Batched forwardNormalised on ModelInputBuilder inputs equals predict() frame by frame (what
// `padepth eval` relies on). Measured max difference of the normalised outputs between a batch of 3
// and single forwards: ~1e-7 (LibTorch may pick another convolution path per batch size); bound 1e-5.
TEST(DepthPredictor, BatchedForwardMatchesPredict) {
  DepthPredictor predictor(models().cpp);
  const ModelContract& c = predictor.contract();
  ModelInputSpec spec;
  spec.width = c.input_width;
  spec.height = c.input_height;
  spec.encoding = c.pose_encoding;
  ModelInputBuilder builder(spec);
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 50.0);
  const std::vector<CameraPose> poses = {{90 * kDeg, 0, 1.5}, {70 * kDeg, 5 * kDeg, 1.2}, {110 * kDeg, -8 * kDeg, 1.8}};
  const std::size_t n = builder.floatCount(), plane = static_cast<std::size_t>(spec.width) * spec.height;
  std::vector<float> input(3 * n), output(3 * plane);
  std::vector<cv::Mat> images;
  for (int i = 0; i < 3; ++i) {
    images.push_back(randomRgb(64, 48, 10 + i));
    builder.build(images[i], k, &poses[i], input.data() + i * n);
  }
  predictor.forwardNormalised(input.data(), 3, output.data());
  for (int i = 0; i < 3; ++i) {
    const DepthPrediction p = predictor.predict(images[i], k, &poses[i], OutputResolution::kModel);
    double max_diff = 0.0;
    for (std::size_t j = 0; j < plane; ++j) {
      const double metres = (output[i * plane + j] * 0.5 + 0.5) * 9.0 + 1.0;
      max_diff = std::max(max_diff, std::abs(metres - p.model_depth.ptr<float>()[j]));
    }
    EXPECT_LE(max_diff, 1e-4) << "frame " << i;  // 1e-5 normalised = 4.5e-5 m
    std::cout << "measured: batched vs single forward, frame " << i << ", max |diff| " << max_diff << " m\n";
  }
}

// The frozen inference graph (BatchNorm folded, oneDNN convolutions) must give the loaded graph's depth.
// Measured on the fixture UNet (BatchNorm, CPP), three random images: largest differences 0, 0 and
// 9.5e-7 m on depth in [1, 10] m; bound 1e-4 m, far below anything the metrics could see, far above
// float rounding.
TEST(DepthPredictor, InferenceGraphMatchesTheLoadedGraph) {
  DepthPredictor fast(models().cpp);
  DepthPredictor loaded(models().cpp, std::numeric_limits<double>::quiet_NaN(), "cpu", false);
  EXPECT_TRUE(fast.optimisedForInference());
  EXPECT_FALSE(loaded.optimisedForInference());
  const CameraIntrinsics k = CameraIntrinsics::centred(kModelWidth * 4, kModelHeight * 4, 60.0);
  const CameraPose pose{75.0 * kDeg, 3.0 * kDeg, 1.3};
  for (int seed = 1; seed <= 3; ++seed) {
    const cv::Mat rgb = randomRgb(k.width, k.height, seed);
    const DepthPrediction a = fast.predict(rgb, k, &pose);
    const DepthPrediction b = loaded.predict(rgb, k, &pose);
    ASSERT_EQ(a.depth.size(), b.depth.size());
    double worst = 0.0;
    int compared = 0;
    for (int v = 0; v < a.depth.rows; ++v) {
      for (int u = 0; u < a.depth.cols; ++u) {
        const float x = a.depth.at<float>(v, u), y = b.depth.at<float>(v, u);
        ASSERT_EQ(std::isnan(x), std::isnan(y)) << u << "," << v;
        if (std::isnan(x)) continue;
        worst = std::max(worst, std::abs(double(x) - y));
        ++compared;
      }
    }
    EXPECT_GT(compared, a.depth.total() / 2);
    EXPECT_LT(worst, 1e-4) << "seed " << seed;
    std::cout << "measured: inference graph vs loaded graph, seed " << seed << ", max |diff| " << worst << " m\n";
  }
}

// A graph that raises on the check input keeps running as loaded (and its error still names the file).
TEST(DepthPredictor, GraphThatCannotBeCheckedRunsAsLoaded) {
  DepthPredictor predictor(models().raises);
  EXPECT_FALSE(predictor.optimisedForInference());
}

TEST(DepthPredictor, LoadErrorsNameTheFileAndTheReason) {
  const std::string missing = eval_test::scratch("no_such_model.pt");
  expectLoadError([&] { DepthPredictor p(missing); }, {missing, "does not exist"});
  const std::string folder = eval_test::scratch("models");
  expectLoadError([&] { DepthPredictor p(folder); }, {folder, "is a folder"});
  expectLoadError([&] { DepthPredictor p(models().not_torchscript); }, {models().not_torchscript, "not a TorchScript"});
  expectLoadError([&] { DepthPredictor p(models().no_contract); }, {models().no_contract, "has no pose_aware_depth contract"});
  expectLoadError([&] { DepthPredictor p(models().inconsistent); },
                  {models().inconsistent, "3 input channels", "'cpp' needs 4"});
  expectLoadError([&] { DepthPredictor p(models().wrong_shape); }, {models().wrong_shape, "returns shape", "1x1x24x32"});
  expectLoadError([&] { DepthPredictor p(models().pose); }, {models().pose, "is a pose model"});
  expectLoadError([&] { DepthPredictor p(""); }, {"empty"});
  // ModelLoadError is an InputError: callers that only know the core error type still catch it.
  EXPECT_THROW(DepthPredictor p(missing), InputError);
}

// A contract that asks for a 100000-pixel-wide input is refused at load, before any buffer is made
// (it used to allocate gigabytes and stall for minutes).
TEST(DepthPredictor, HugeContractInputIsRefusedAtLoad) {
  expectLoadError([&] { DepthPredictor p(models().huge_input); },
                  {models().huge_input, "input.width", "100000", "outside [1, 4096]"});
}

// A model whose code raises on a frame: the error names the model file and carries the model's own
// message (the last line of the TorchScript traceback), not only the traceback.
TEST(DepthPredictor, ForwardThatRaisesNamesTheModelFile) {
  DepthPredictor predictor(models().raises);  // zeros at load time pass
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 50.0);
  try {
    predictor.predict(randomRgb(64, 48, 3), k, nullptr);
    ADD_FAILURE() << "no error";
  } catch (const ModelRunError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(models().raises), std::string::npos) << msg;
    EXPECT_NE(msg.find("boom: this model refuses real images"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// An output whose shape changes after load is refused on that frame, never copied past its end.
TEST(DepthPredictor, OutputShapeChangeAfterLoadIsAnError) {
  DepthPredictor predictor(models().shape_shift);
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 50.0);
  try {
    predictor.predict(randomRgb(64, 48, 3), k, nullptr);
    ADD_FAILURE() << "no error";
  } catch (const ModelRunError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(models().shape_shift), std::string::npos) << msg;
    EXPECT_NE(msg.find("[1, 1, 2, 2]"), std::string::npos) << msg;
  }
}

TEST(PoseRegressor, PredictsAPoseAndRejectsDepthModels) {
  PoseRegressor reg(models().pose);
  const CameraPose p = reg.predict(randomRgb(64, 48, 7), CameraIntrinsics::centred(64, 48, 50.0));
  EXPECT_GE(p.pitch, 0.0);
  EXPECT_LE(p.pitch, M_PI);
  EXPECT_GT(p.roll, -M_PI);
  EXPECT_LE(p.roll, M_PI);
  EXPECT_TRUE(std::isfinite(p.height));
  expectLoadError([&] { PoseRegressor r(models().cpp); }, {models().cpp, "is a depth model"});
  expectLoadError([&] { PoseRegressor r(models().no_contract); }, {"has no pose_aware_depth contract"});
}

}  // namespace
}  // namespace pose_aware_depth
