// `padepth eval` end to end on a tiny rendered dataset with tiny untrained models: its JSON equals the
// core metrics accumulator fed with DepthPredictor's predictions in the test; pose noise changes the
// results but never the bins; the predicted-pose path; the blind model's average-depth-map baseline;
// report and figure; every bad-input error (exit code and message).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval_test_support.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/evaluation/depth_metrics.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/pose_regressor.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;
using eval_test::dataset;
using eval_test::models;
using eval_test::quote;
using eval_test::readJson;
using eval_test::runPadepth;
using eval_test::scratch;
using nlohmann::json;

constexpr double kDeg = M_PI / 180.0;

std::string evalArgs(const std::string& model, const std::string& json_out, const std::string& extra = "") {
  return "eval --model " + quote(model) + " --data " + quote(dataset().dir) + " --list " + quote(dataset().test_list) +
         " --json " + quote(json_out) + " --threads 1 --quiet " + extra;
}

/// The test's own evaluation: DepthPredictor::predict per frame (input resolution) into the core
/// accumulator, with the pose `pose_of` gives for a record, binned by the true pose.
template <typename PoseOf>
DepthMetricsResult referenceResult(const std::string& model, PoseOf pose_of) {
  DepthPredictor predictor(model);
  DatasetReader reader(dataset().dir);
  DepthMetricsAccumulator acc;
  for (std::int64_t id : dataset().test_ids) {
    const DatasetFrame f = reader.frame(reader.indexOfId(id));
    const CameraPose pose = pose_of(f);
    const DepthPrediction p = predictor.predict(f.rgb, f.record.intrinsics, &pose);
    acc.addFrame(p.depth, f.depth, f.record.pose);
  }
  return acc.result();
}

/// Compares every number of two metrics JSON documents (DepthMetricsResult::toJson): counts exactly,
/// floating-point values within `tol` (absolute; the metrics are O(1)), null where the other is null.
void expectJsonNear(const json& got, const json& want, double tol, const std::string& where = "") {
  if (want.is_object()) {
    ASSERT_TRUE(got.is_object()) << where;
    for (auto it = want.begin(); it != want.end(); ++it) {
      ASSERT_TRUE(got.contains(it.key())) << where << "/" << it.key();
      expectJsonNear(got[it.key()], it.value(), tol, where + "/" + it.key());
    }
    EXPECT_EQ(got.size(), want.size()) << where;
  } else if (want.is_array()) {
    ASSERT_TRUE(got.is_array()) << where;
    ASSERT_EQ(got.size(), want.size()) << where;
    for (std::size_t i = 0; i < want.size(); ++i) expectJsonNear(got[i], want[i], tol, where + "[" + std::to_string(i) + "]");
  } else if (want.is_number_float()) {
    ASSERT_TRUE(got.is_number()) << where << ": " << got.dump();
    EXPECT_NEAR(got.get<double>(), want.get<double>(), tol) << where;
  } else {
    EXPECT_EQ(got, want) << where;
  }
}

/// (axis, bin) -> frames used + skipped, for checking that binning ignores the pose given to the model.
std::map<std::pair<std::string, int>, std::int64_t> binCounts(const json& metrics) {
  std::map<std::pair<std::string, int>, std::int64_t> m;
  for (const char* axis : {"pitch", "roll", "height"}) {
    for (const json& b : metrics["breakdown"][axis]) {
      m[{axis, b["bin"].get<int>()}] = b["frames_used"].get<std::int64_t>() + b["frames_skipped"].get<std::int64_t>();
    }
  }
  return m;
}

const json& trueRun() {
  static const json j = [] {
    const std::string out = scratch("eval_true.json");
    const eval_test::CommandResult r = runPadepth(evalArgs(models().cpp, out, "--batch 3 --report " +
                                                               quote(scratch("eval_true.md")) + " --plot " +
                                                               quote(scratch("eval_true.png"))));
    if (r.exit_code != 0) throw std::runtime_error("padepth eval failed:\n" + r.output);
    return readJson(out);
  }();
  return j;
}

TEST(PadepthEval, MetricsEqualCoreAccumulatorOnPredictorOutput) {
  const json& j = trueRun();
  const DepthMetricsResult want = referenceResult(models().cpp, [](const DatasetFrame& f) { return f.record.pose; });
  // The tool runs batches of 3 through forwardNormalised, the reference single frames through
  // predict(): the network outputs differ by ~1e-7 normalised (5e-7 m, DepthPredictor.
  // BatchedForwardMatchesPredict); measured metric differences 8e-11 (AbsRel) and 1.4e-10 m (RMSE).
  // Bound 1e-6 absolute (other CPUs may pick other convolution kernels).
  expectJsonNear(j["metrics"], want.toJson(), 1e-6, "metrics");
  std::cout << "measured: batch 3 vs reference: |dAbsRel| "
            << std::abs(j["metrics"]["pooled"]["abs_rel"].get<double>() - want.overall.pooled.abs_rel) << ", |dRMSE| "
            << std::abs(j["metrics"]["pooled"]["rmse"].get<double>() - want.overall.pooled.rmse) << " m\n";
  // With --batch 1 the tool's forwards are the reference's: equal to the last bits we measured
  // (0 difference); bound 1e-12.
  const std::string out1 = scratch("eval_batch1.json");
  const eval_test::CommandResult r1 = runPadepth(evalArgs(models().cpp, out1, "--batch 1"));
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  const json j1 = readJson(out1);
  expectJsonNear(j1["metrics"], want.toJson(), 1e-12, "metrics(batch 1)");
  std::cout << "measured: batch 1 vs reference: |dAbsRel| "
            << std::abs(j1["metrics"]["pooled"]["abs_rel"].get<double>() - want.overall.pooled.abs_rel) << "\n";

  // The fixture: 9 test frames, one without valid depth (skipped), two 16:9 frames whose outer
  // columns are outside the model's 4:3 crop (NaN, so coverage < 1).
  const json& c = j["counts"];
  EXPECT_EQ(c["frames_listed"], 9);
  EXPECT_EQ(c["frames_used"], 8);
  EXPECT_EQ(c["frames_skipped"], 1);
  EXPECT_EQ(c["frames_without_coverage"], 0);
  const double coverage = j["metrics"]["coverage"].get<double>();
  EXPECT_LT(coverage, 0.99);
  EXPECT_GT(coverage, 0.80);
  EXPECT_EQ(j["metrics"]["headline"], "pooled");
  EXPECT_EQ(j["binned_by"], "true pose");
  EXPECT_EQ(j["breakdown_axis"], "pitch");
  // Provenance.
  EXPECT_EQ(j["model"]["path"], models().cpp);
  EXPECT_EQ(j["model"]["pose_encoding"], "cpp");
  EXPECT_TRUE(j["model"].contains("training"));  // null for an untrained model
  EXPECT_EQ(j["model"]["contract"]["kind"], "depth");
  EXPECT_EQ(j["dataset"]["id"], "eval-test-fixture");
  EXPECT_EQ(j["dataset"]["list"], dataset().test_list);
  EXPECT_EQ(j["pose_source"]["kind"], "true");
  EXPECT_TRUE(j["baseline"].is_null());
  EXPECT_EQ(j["run"]["batch"], 3);
  EXPECT_EQ(j["run"]["threads"], 1);
  // Per-frame records, in list order, with the true pose as given.
  ASSERT_EQ(j["frames"].size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    const json& f = j["frames"][i];
    EXPECT_EQ(f["id"], dataset().test_ids[i]);
    EXPECT_NEAR(f["model_pose"]["pitch_deg"].get<double>(), f["true_pose"]["pitch_deg"].get<double>(), 1e-12);
  }
  EXPECT_TRUE(j["frames"][8]["skipped"].get<bool>());
  // Several pitch bins (55..125 deg) were filled, all by the true pose.
  EXPECT_GE(j["metrics"]["breakdown"]["pitch"].size(), 5u);
}

TEST(PadepthEval, ReportAndPlotAreWritten) {
  trueRun();
  const std::string md = eval_test::readText(scratch("eval_true.md"));
  for (const char* part : {"# padepth eval: cpp.pt", "model, pooled", "model, per-image mean", "skipped (no valid",
                           "Breakdown by true pitch", "| [90, 100) deg |", "eval-test-fixture", "the true pose"}) {
    EXPECT_NE(md.find(part), std::string::npos) << "'" << part << "' not in the report:\n" << md;
  }
  const cv::Mat plot = cv::imread(scratch("eval_true.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(plot.empty());
  EXPECT_EQ(plot.cols, 1000);
  EXPECT_EQ(plot.rows, 600);
  // Non-trivial content: measured 21 % non-white pixels; bound 2 %.
  cv::Mat gray, ink;
  cv::cvtColor(plot, gray, cv::COLOR_BGR2GRAY);
  cv::threshold(gray, ink, 250, 255, cv::THRESH_BINARY_INV);
  std::cout << "measured: eval figure ink fraction " << static_cast<double>(cv::countNonZero(ink)) / plot.total() << "\n";
  EXPECT_GT(cv::countNonZero(ink), plot.total() / 50);
  // Other axes and metrics work too.
  const std::string out = scratch("eval_roll.json");
  const eval_test::CommandResult r = runPadepth(evalArgs(models().cpp, out, "--breakdown roll --plot-metric rmse --report " +
                                                             quote(scratch("roll.md")) + " --plot " + quote(scratch("roll.png"))));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(eval_test::readText(scratch("roll.md")).find("Breakdown by true roll"), std::string::npos);
  EXPECT_TRUE(fs::exists(scratch("roll.png")));
  // The summary on stdout names the headline.
  EXPECT_NE(r.output.find("pooled (headline)"), std::string::npos) << r.output;
}

TEST(PadepthEval, PoseNoiseChangesResultsButNotTheBins) {
  // The "room" model predicts the CPP room depth from the pose channel alone, so a wrong pose shows
  // (an untrained UNet barely reacts to its pose channel: |dAbsRel| ~3e-7 measured).
  const std::string clean_path = scratch("eval_room.json");
  const eval_test::CommandResult rc = runPadepth(evalArgs(models().room, clean_path));
  ASSERT_EQ(rc.exit_code, 0) << rc.output;
  const json clean = readJson(clean_path);
  const std::string noisy_path = scratch("eval_noisy.json");
  const std::string noise = "--pose-noise-pitch-deg 20 --pose-noise-roll-deg 5 --pose-noise-height-m 0.3 --noise-seed 3";
  const eval_test::CommandResult r = runPadepth(evalArgs(models().room, noisy_path, noise + " --batch 4"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json noisy = readJson(noisy_path);
  // Bins by the true pose: identical bins and frame counts on every axis, also those of the UNet run.
  EXPECT_EQ(binCounts(noisy["metrics"]), binCounts(clean["metrics"]));
  EXPECT_EQ(binCounts(noisy["metrics"]), binCounts(trueRun()["metrics"]));
  EXPECT_EQ(noisy["counts"]["frames_used"], clean["counts"]["frames_used"]);
  // The results move: measured AbsRel 1.831 (true pose) -> 1.779 (noisy; the room model overshoots
  // at walls and furniture, so noise can help as well as hurt); bound |d| > 0.01.
  const double clean_abs_rel = clean["metrics"]["pooled"]["abs_rel"].get<double>();
  const double noisy_abs_rel = noisy["metrics"]["pooled"]["abs_rel"].get<double>();
  std::cout << "measured: room model AbsRel true pose " << clean_abs_rel << ", noisy pose " << noisy_abs_rel << "\n";
  EXPECT_GT(std::abs(noisy_abs_rel - clean_abs_rel), 0.01);
  // Each frame's pose offset lies in [-x, +x] per axis; the true pose is recorded unchanged.
  double max_dp = 0, max_dr = 0, max_dh = 0;
  for (std::size_t i = 0; i < noisy["frames"].size(); ++i) {
    const json& f = noisy["frames"][i];
    EXPECT_EQ(f["true_pose"], clean["frames"][i]["true_pose"]);
    const double dp = f["model_pose"]["pitch_deg"].get<double>() - f["true_pose"]["pitch_deg"].get<double>();
    const double dr = f["model_pose"]["roll_deg"].get<double>() - f["true_pose"]["roll_deg"].get<double>();
    const double dh = f["model_pose"]["height_m"].get<double>() - f["true_pose"]["height_m"].get<double>();
    EXPECT_LE(std::abs(dp), 20.0 + 1e-9);
    EXPECT_LE(std::abs(dr), 5.0 + 1e-9);
    EXPECT_LE(std::abs(dh), 0.3 + 1e-12);
    max_dp = std::max(max_dp, std::abs(dp));
    max_dr = std::max(max_dr, std::abs(dr));
    max_dh = std::max(max_dh, std::abs(dh));
  }
  EXPECT_GT(max_dp, 1.0);  // 9 draws from U[-20, 20]: all below 1 deg has probability ~1e-9
  EXPECT_GT(max_dr, 0.25);
  EXPECT_GT(max_dh, 0.015);
  EXPECT_EQ(noisy["pose_source"]["noise"]["pitch_deg"], 20.0);

  // The noisy poses are what the model saw: the reference fed with those poses gives the tool's metrics.
  std::map<std::int64_t, CameraPose> given;
  for (const json& f : noisy["frames"]) {
    given[f["id"].get<std::int64_t>()] = {f["model_pose"]["pitch_deg"].get<double>() * kDeg,
                                          f["model_pose"]["roll_deg"].get<double>() * kDeg,
                                          f["model_pose"]["height_m"].get<double>()};
  }
  const DepthMetricsResult want =
      referenceResult(models().room, [&](const DatasetFrame& f) { return given.at(f.record.id); });
  expectJsonNear(noisy["metrics"], want.toJson(), 1e-6, "noisy metrics");  // bound as in MetricsEqual...

  // Same seed: same poses whatever the batch size; another seed: other poses.
  const std::string again = scratch("eval_noisy_again.json");
  ASSERT_EQ(runPadepth(evalArgs(models().room, again, noise + " --batch 1")).exit_code, 0);
  const json a = readJson(again);
  for (std::size_t i = 0; i < a["frames"].size(); ++i) EXPECT_EQ(a["frames"][i]["model_pose"], noisy["frames"][i]["model_pose"]);
  const std::string other = scratch("eval_noisy_other.json");
  ASSERT_EQ(runPadepth(evalArgs(models().room, other,
                                "--pose-noise-pitch-deg 20 --pose-noise-roll-deg 5 --pose-noise-height-m 0.3 --noise-seed 4"))
                .exit_code,
            0);
  EXPECT_NE(readJson(other)["frames"][0]["model_pose"], noisy["frames"][0]["model_pose"]);
}

TEST(PadepthEval, PredictedPosePath) {
  const std::string out = scratch("eval_pred.json");
  const eval_test::CommandResult r =
      runPadepth(evalArgs(models().cpp, out, "--pose-source predicted --pose-model " + quote(models().pose)));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = readJson(out);
  EXPECT_EQ(j["pose_source"]["kind"], "predicted");
  EXPECT_EQ(j["pose_source"]["pose_model"], models().pose);
  ASSERT_TRUE(j["pose_source"]["mean_abs_error"].contains("pitch_deg"));
  // The reference: PoseRegressor::predict per frame, its pose into DepthPredictor::predict.
  PoseRegressor reg(models().pose);
  std::map<std::int64_t, CameraPose> predicted;
  const DepthMetricsResult want = referenceResult(models().cpp, [&](const DatasetFrame& f) {
    const CameraPose p = reg.predict(f.rgb, f.record.intrinsics);
    predicted[f.record.id] = p;
    return p;
  });
  expectJsonNear(j["metrics"], want.toJson(), 1e-6, "predicted-pose metrics");  // bound as in MetricsEqual...
  double err_pitch = 0;
  for (const json& f : j["frames"]) {
    const CameraPose& p = predicted.at(f["id"].get<std::int64_t>());
    EXPECT_NEAR(f["model_pose"]["pitch_deg"].get<double>(), p.pitch / kDeg, 1e-9);
    EXPECT_NEAR(f["model_pose"]["height_m"].get<double>(), p.height, 1e-9);
    err_pitch += std::abs(f["model_pose"]["pitch_deg"].get<double>() - f["true_pose"]["pitch_deg"].get<double>());
  }
  EXPECT_NEAR(j["pose_source"]["mean_abs_error"]["pitch_deg"].get<double>(), err_pitch / 9.0, 1e-9);
  // Bins stay those of the true pose.
  EXPECT_EQ(binCounts(j["metrics"]), binCounts(trueRun()["metrics"]));
}

// The average-depth-map baseline: the test builds the mean map from the training frames itself
// (depthToModel, mean of valid values) and scores it with the core accumulator like a prediction.
TEST(PadepthEval, BlindModelWithAverageDepthMapBaseline) {
  const std::string out = scratch("eval_blind.json");
  const std::string md = scratch("eval_blind.md");
  const eval_test::CommandResult r = runPadepth(evalArgs(
      models().blind, out, "--baseline-list " + quote(dataset().train_list) + " --report " + quote(md) + " --plot " +
                               quote(scratch("eval_blind.png"))));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = readJson(out);
  ASSERT_TRUE(j["baseline"].is_object());
  EXPECT_EQ(j["baseline"]["kind"], "average_depth_map");
  EXPECT_EQ(j["baseline"]["training_frames"], 4);

  DatasetReader reader(dataset().dir);
  ModelInputSpec spec;
  spec.width = eval_test::kModelWidth;
  spec.height = eval_test::kModelHeight;
  spec.encoding = PoseEncoding::kBlind;
  cv::Mat sum(spec.height, spec.width, CV_64FC1, cv::Scalar(0)), count(spec.height, spec.width, CV_64FC1, cv::Scalar(0));
  for (std::int64_t id : dataset().train_ids) {
    const DatasetFrame f = reader.frame(reader.indexOfId(id));
    const cv::Mat d = depthToModel(f.depth, modelGeometry(f.record.intrinsics, spec), spec.width, spec.height);
    for (int v = 0; v < d.rows; ++v)
      for (int u = 0; u < d.cols; ++u)
        if (isValidDepthTarget(d.at<float>(v, u))) {
          sum.at<double>(v, u) += d.at<float>(v, u);
          count.at<double>(v, u) += 1;
        }
  }
  cv::Mat mean(spec.height, spec.width, CV_32FC1);
  for (int v = 0; v < mean.rows; ++v)
    for (int u = 0; u < mean.cols; ++u)
      mean.at<float>(v, u) = count.at<double>(v, u) > 0 ? static_cast<float>(sum.at<double>(v, u) / count.at<double>(v, u)) : NAN;
  DepthMetricsAccumulator acc;
  for (std::int64_t id : dataset().test_ids) {
    const DatasetFrame f = reader.frame(reader.indexOfId(id));
    acc.addFrame(depthToSource(mean, modelGeometry(f.record.intrinsics, spec)), f.depth, f.record.pose);
  }
  // Same arithmetic in the same order: measured difference 0; bound 1e-12.
  expectJsonNear(j["baseline"]["metrics"], acc.result().toJson(), 1e-12, "baseline");
  // And the blind model itself against the reference.
  const DepthMetricsResult want = referenceResult(models().blind, [](const DatasetFrame& f) { return f.record.pose; });
  expectJsonNear(j["metrics"], want.toJson(), 1e-6, "blind metrics");  // bound as in MetricsEqual...
  const std::string report = eval_test::readText(md);
  EXPECT_NE(report.find("average depth map, pooled"), std::string::npos) << report;
  EXPECT_NE(report.find("baseline AbsRel"), std::string::npos) << report;
  EXPECT_NE(j["frames"][0].find("baseline_metrics"), j["frames"][0].end());

  // Without --baseline-list a blind model is a usage error naming the fix; --no-baseline skips it.
  const eval_test::CommandResult missing = runPadepth(evalArgs(models().blind, scratch("b2.json")));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("--baseline-list"), std::string::npos) << missing.output;
  const eval_test::CommandResult skipped = runPadepth(evalArgs(models().blind, scratch("b3.json"), "--no-baseline"));
  EXPECT_EQ(skipped.exit_code, 0) << skipped.output;
  EXPECT_TRUE(readJson(scratch("b3.json"))["baseline"].is_null());
  // Training frames must not overlap the test frames.
  const eval_test::CommandResult overlap =
      runPadepth(evalArgs(models().blind, scratch("b4.json"), "--baseline-list " + quote(dataset().test_list)));
  EXPECT_EQ(overlap.exit_code, 1);
  EXPECT_NE(overlap.output.find("is also in the test list"), std::string::npos) << overlap.output;
}

TEST(PadepthEval, RgbOnlyModelAndRelativeListPath) {
  // "splits/test.txt" is looked up inside --data.
  const std::string out = scratch("eval_none.json");
  const eval_test::CommandResult r =
      runPadepth("eval --model " + quote(models().none) + " --data " + quote(dataset().dir) +
                 " --list splits/test.txt --json " + quote(out) + " --threads 1 --quiet --pose-noise-pitch-deg 10");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("takes no pose"), std::string::npos) << r.output;
  const json j = readJson(out);
  EXPECT_FALSE(j["pose_source"]["used_by_model"].get<bool>());
  const DepthMetricsResult want = referenceResult(models().none, [](const DatasetFrame& f) { return f.record.pose; });
  expectJsonNear(j["metrics"], want.toJson(), 1e-6, "rgb-only metrics");  // bound as in MetricsEqual...
}

TEST(PadepthEval, WarnsWhenTestFramesWereTrainedOn) {
  const std::string out = scratch("eval_overlap.json");
  const std::string md = scratch("eval_overlap.md");
  const eval_test::CommandResult r = runPadepth(evalArgs(models().room_trained_on_test, out, "--report " + quote(md)));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: 9 test frame(s) are in the model's training list"), std::string::npos) << r.output;
  const json j = readJson(out);
  ASSERT_EQ(j["warnings"].size(), 1u);
  EXPECT_EQ(j["model"]["training"]["mode"], "cpp");
  const std::string report = eval_test::readText(md);
  EXPECT_NE(report.find("trained: mode cpp, dataset \"eval-test-fixture\""), std::string::npos) << report;
  EXPECT_NE(report.find("**Warning:** 9 test frame(s)"), std::string::npos) << report;
  // No record, no warning.
  EXPECT_TRUE(trueRun()["warnings"].empty());
}

// Records without machine paths name the list inside the dataset folder ("test.txt" is found under
// splits/); a digest that does not match the list found there means another list, so no warning.
TEST(PadepthEval, FindsTheTrainingListByNameInsideTheDataset) {
  const std::string out = scratch("eval_overlap_named.json");
  const eval_test::CommandResult r = runPadepth(evalArgs(models().room_trained_on_test_named, out, ""));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: 9 test frame(s) are in the model's training list"), std::string::npos) << r.output;
  const eval_test::CommandResult other =
      runPadepth(evalArgs(models().room_trained_on_other_list, scratch("eval_overlap_other.json"), ""));
  ASSERT_EQ(other.exit_code, 0) << other.output;
  EXPECT_EQ(other.output.find("warning:"), std::string::npos) << other.output;
  EXPECT_TRUE(readJson(scratch("eval_overlap_other.json"))["warnings"].empty());
}

// ---- bad input -------------------------------------------------------------------------------------

/// A copy of the fixture dataset that a test may break.
std::string copyDataset(const std::string& name) {
  const std::string dir = scratch(name);
  fs::remove_all(dir);
  fs::copy(dataset().dir, dir, fs::copy_options::recursive);
  return dir;
}

void expectFailure(const std::string& args, int code, const std::vector<std::string>& parts) {
  const eval_test::CommandResult r = runPadepth(args);
  EXPECT_EQ(r.exit_code, code) << args << "\n" << r.output;
  for (const std::string& p : parts) EXPECT_NE(r.output.find(p), std::string::npos) << "'" << p << "' not in:\n" << r.output;
}

TEST(PadepthEval, BadInputErrorsNameTheInputAndTheFix) {
  const std::string out = scratch("bad.json");
  const std::string& cpp = models().cpp;
  // Models.
  expectFailure(evalArgs(models().pose, out), 1, {models().pose, "is a pose model", "give a depth model"});
  expectFailure(evalArgs(cpp, out, "--pose-source predicted --pose-model " + quote(cpp)), 1, {cpp, "is a depth model"});
  expectFailure(evalArgs(scratch("missing.pt"), out), 1, {scratch("missing.pt"), "does not exist"});
  expectFailure(evalArgs(models().no_contract, out), 1, {"has no pose_aware_depth contract"});
  // Flags.
  expectFailure(evalArgs(cpp, out, "--pose-source predicted"), 2, {"--pose-source predicted needs --pose-model", "train-pose"});
  expectFailure(evalArgs(cpp, out, "--pose-source guessed"), 2, {"--pose-source must be 'true' or 'predicted'"});
  expectFailure(evalArgs(cpp, out, "--pose-model " + quote(models().pose)), 2, {"only used with --pose-source predicted"});
  expectFailure(evalArgs(cpp, out, "--pose-source predicted --pose-model " + quote(models().pose) + " --pose-noise-pitch-deg 5"),
                2, {"cannot be combined"});
  expectFailure(evalArgs(cpp, out, "--pose-noise-height-m -0.1"), 2, {"--pose-noise-height-m must be >= 0"});
  expectFailure(evalArgs(cpp, out, "--breakdown yaw"), 2, {"--breakdown", "pitch, roll, height"});
  expectFailure(evalArgs(cpp, out, "--plot-metric mae"), 2, {"--plot-metric", "abs_rel"});
  expectFailure(evalArgs(cpp, out, "--plot " + quote(scratch("fig.jpg"))), 2, {"must end in .png"});
  expectFailure(evalArgs(cpp, out, "--batch 0"), 2, {"--batch must be >= 1"});
  expectFailure(evalArgs(cpp, scratch("no_such_dir/out.json")), 1, {"no_such_dir", "does not exist; create it first"});
  expectFailure("eval --model " + quote(cpp) + " --data " + quote(dataset().dir) + " --json " + quote(out), 2,
                {"missing required flag --list"});
  // Data folder and lists.
  expectFailure("eval --model " + quote(cpp) + " --data " + quote(scratch("no_data")) + " --list x.txt --json " + quote(out), 1,
                {scratch("no_data"), "does not exist", "padepth synth"});
  expectFailure("eval --model " + quote(cpp) + " --data " + quote(dataset().dir) + " --list nope.txt --json " + quote(out), 1,
                {"--list 'nope.txt' does not exist", "one frame id per line"});
  const std::string empty_list = scratch("empty.txt");
  eval_test::writeText(empty_list, "# nothing\n");
  expectFailure("eval --model " + quote(cpp) + " --data " + quote(dataset().dir) + " --list " + quote(empty_list) +
                    " --json " + quote(out),
                1, {empty_list, "empty"});
  const std::string stranger = scratch("stranger.txt");
  eval_test::writeText(stranger, "100\n999\n");
  expectFailure("eval --model " + quote(cpp) + " --data " + quote(dataset().dir) + " --list " + quote(stranger) +
                    " --json " + quote(out),
                1, {stranger, "frame id 999 is not in", "frames.csv"});
  // Missing image files of listed frames: found before any work, named with the count.
  const std::string holes = copyDataset("ds_missing");
  fs::remove(depthPath(holes, 103));
  fs::remove(rgbPath(holes, 105));
  expectFailure("eval --model " + quote(cpp) + " --data " + quote(holes) + " --list splits/test.txt --json " + quote(out), 1,
                {"2 image file(s) of listed frames are missing", depthPath(holes, 103), rgbPath(holes, 105), "re-render"});
  // An image whose size differs from frames.csv.
  const std::string resized = copyDataset("ds_size");
  cv::imwrite(rgbPath(resized, 102), cv::Mat(20, 30, CV_8UC3, cv::Scalar(1, 2, 3)));
  expectFailure("eval --model " + quote(cpp) + " --data " + quote(resized) + " --list splits/test.txt --json " + quote(out), 1,
                {rgbPath(resized, 102), "image is 30x20 but frames.csv says 64x48", "frame listed in"});
  // A baseline list of another folder's frames.
  expectFailure(evalArgs(models().blind, out, "--baseline-list " + quote(stranger)), 1, {"frame id"});
  expectFailure(evalArgs(cpp, out, "--baseline-data " + quote(dataset().dir)), 2, {"--baseline-data needs --baseline-list"});
  // --help documents every flag.
  const eval_test::CommandResult help = runPadepth("eval --help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* flag : {"--model", "--data", "--list", "--pose-source", "--pose-model", "--pose-noise-pitch-deg",
                           "--pose-noise-height-m", "--pose-noise-roll-deg", "--noise-seed", "--breakdown", "--threads",
                           "--batch", "--json", "--report", "--plot", "--plot-metric", "--baseline-list", "--baseline-data",
                           "--no-baseline", "average-depth-map", "TRUE pose"}) {
    EXPECT_NE(help.output.find(flag), std::string::npos) << flag;
  }
}

}  // namespace
}  // namespace pose_aware_depth
