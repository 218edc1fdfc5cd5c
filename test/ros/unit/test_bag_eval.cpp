// padepth bag-eval (bag_eval.h, eval_report.h, yaml_config.h): agreement with `padepth eval` on the
// same frames, two models side by side on the IMU pose, the written bag, every bad-bag case, the config.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <fstream>
#include <iterator>
#include <map>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include "bag_test_support.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/bag_eval.h"
#include "pose_aware_depth/ros/yaml_config.h"

namespace pose_aware_depth {
namespace {

using bagtest::CommandResult;
using bagtest::runCommand;
using bagtest::sharedBag;
using nlohmann::json;
namespace fs = std::filesystem;

json readJson(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(static_cast<bool>(f)) << path;
  return json::parse(f);
}

std::string bagEval(const std::string& bag, const std::string& flags) {
  return bagtest::padepth() + " bag-eval --quiet --bag " + bag + " " + flags;
}

const char* const kMetrics[] = {"abs_rel", "sq_rel", "rmse", "rms_log", "delta1", "delta2", "delta3"};

BagEvalOptions options(const std::string& bag, const std::vector<std::string>& models, PoseSourceKind source) {
  BagEvalOptions o;
  o.bag_path = bag;
  o.model_paths = models;
  o.pipeline.pose.source = source;
  o.pipeline.pose.height_source = parseHeightSource("", source);
  o.temp_dir = bagtest::scratchDir();
  return o;
}

/// Runs evaluateBag in this process and returns its metrics.json document (also written to dir).
json evaluate(const BagEvalOptions& o, const std::string& dir) {
  const BagEvalResult r = evaluateBag(o);
  writeEvalReport(dir, r.report);
  return evalReportJson(r.report);
}

std::string errorOf(const BagEvalOptions& o) {
  try {
    evaluateBag(o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Copies a bag, replacing each ground-truth image by transform(image) (header and bag time from it).
void copyWithGroundTruth(const std::string& in, const std::string& out,
                         const std::function<void(sensor_msgs::Image*)>& transform) {
  rosbag::Bag src(in, rosbag::bagmode::Read), dst(out, rosbag::bagmode::Write);
  dst.setCompression(rosbag::compression::LZ4);
  rosbag::View view(src);
  for (const rosbag::MessageInstance& m : view) {
    if (m.getTopic() == "/camera/depth_gt/image") {
      sensor_msgs::Image img = *m.instantiate<sensor_msgs::Image>();
      transform(&img);
      dst.write(m.getTopic(), img.header.stamp, img);
    } else {
      dst.write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
    }
  }
}

// The shared bag with its ground truth through the dataset's mm encoding and back (the core's
// depthToMillimetres / depthFromMillimetres): the ground truth `padepth eval` reads from the dataset.
// Written once per process.
const std::string& quantisedBag() {
  static const std::string path = [] {
    const std::string out = bagtest::scratchDir() + "/quantised.bag";
    copyWithGroundTruth(sharedBag().bag, out, [](sensor_msgs::Image* img) {
      cv::Mat d;
      std::string why;
      ASSERT_TRUE(depthGroundTruthFromMsg(*img, &d, &why)) << why;
      const cv::Mat q = depthFromMillimetres(depthToMillimetres(d));
      for (int v = 0; v < q.rows; ++v) std::memcpy(img->data.data() + v * img->step, q.ptr(v), q.cols * 4);
    });
    return out;
  }();
  return path;
}

// bag-eval with the tf pose and `padepth eval` with frames.csv's true pose see the same images, the
// same poses and the same network: only the dataset's millimetre depth quantisation (and float
// rounding through the tf quaternions) separates them. Shown twice: against the bag as written (the
// difference is the quantisation) and against a copy whose ground truth went through the same mm
// rounding (then they agree to float rounding).
TEST(BagEval, TfPoseAgreesWithDatasetEval) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string dir = bagtest::scratchDir() + "/tf_vs_eval";
  const std::string model = bagtest::testModel("tiny_cpp.pt");
  const CommandResult be = runCommand(bagEval(s.bag, "--model " + model + " --pose-source tf --report " + dir));
  ASSERT_EQ(be.exit_code, 0) << be.output;
  const CommandResult ev = runCommand(bagtest::padepth() + " eval --quiet --model " + model + " --data " + s.dataset +
                                      " --list splits/test.txt --json " + dir + "/eval.json");
  ASSERT_EQ(ev.exit_code, 0) << ev.output;
  const json b = readJson(dir + "/metrics.json");
  const json e = readJson(dir + "/eval.json");
  ASSERT_EQ(b["models"].size(), 1u);
  const json& bm = b["models"][0]["metrics"];
  const json& em = e["metrics"];
  EXPECT_EQ(b["counts"]["frames_scored"].get<int>(), 45);
  EXPECT_EQ(bm["frames_used"].get<int>(), em["frames_used"].get<int>());
  // Rounding to whole mm moves depths in [0.9995, 1) m and (10, 10.0005] m into the scored range:
  // measured 367 more valid pixels of 748578 (4.9e-4) in the dataset on this bag (cameras close to
  // furniture at ~1 m).
  const double nb = bm["valid_pixels"].get<double>(), ne = em["valid_pixels"].get<double>();
  EXPECT_LE(nb, ne);
  EXPECT_LT((ne - nb) / ne, 2e-3);
  double worst_rel = 0.0;
  for (const char* k : kMetrics) {
    for (const char* group : {"pooled", "per_image_mean"}) {
      const double x = bm[group][k].get<double>(), y = em[group][k].get<double>();
      worst_rel = std::max(worst_rel, std::abs(x - y) / std::max(1e-12, std::abs(y)));
      // Measured: relative differences up to 6.7e-4 (pooled SqRel), mostly from those boundary pixels,
      // whose errors are large for an untrained net. Bound 3e-3; a pose or resize mismatch moves the
      // metrics by percent.
      EXPECT_NEAR(x, y, 3e-3 * std::abs(y) + 1e-9) << group << "." << k;
    }
  }
  RecordProperty("bag_eval_vs_eval_worst_relative_difference", std::to_string(worst_rel));
  // The breakdown bins (by the true pose from tf vs frames.csv) hold the same frames.
  ASSERT_EQ(bm["breakdown"]["pitch"].size(), em["breakdown"]["pitch"].size());
  for (std::size_t i = 0; i < bm["breakdown"]["pitch"].size(); ++i) {
    EXPECT_EQ(bm["breakdown"]["pitch"][i]["bin"], em["breakdown"]["pitch"][i]["bin"]);
    EXPECT_EQ(bm["breakdown"]["pitch"][i]["frames_used"], em["breakdown"]["pitch"][i]["frames_used"]);
  }
  // The tf pose given to the model is the true pose.
  EXPECT_LT(b["models"][0]["pose_error"]["max"]["pitch_deg"].get<double>(), 1e-6);
  EXPECT_LT(b["models"][0]["pose_error"]["max"]["height_m"].get<double>(), 1e-9);
  EXPECT_TRUE(fs::exists(dir + "/report.md"));
  EXPECT_FALSE(cv::imread(dir + "/breakdown.png").empty());

  // The same ground truth as the dataset's (the core's mm encoding and back): only float rounding left.
  const json qb = evaluate(options(quantisedBag(), {model}, PoseSourceKind::kTf), dir + "_q")["models"][0]["metrics"];
  EXPECT_EQ(qb["valid_pixels"], em["valid_pixels"]);
  EXPECT_EQ(qb["covered_pixels"], em["covered_pixels"]);
  double worst_q = 0.0;
  for (const char* k : kMetrics) {
    for (const char* group : {"pooled", "per_image_mean"}) {
      const double x = qb[group][k].get<double>(), y = em[group][k].get<double>();
      worst_q = std::max(worst_q, std::abs(x - y) / std::max(1e-12, std::abs(y)));
      // Measured: 3e-11 relative at most (the ground truth is then identical). Bound 1e-5 relative.
      EXPECT_NEAR(x, y, 1e-5 * std::abs(y) + 1e-12) << group << "." << k;
    }
  }
  RecordProperty("bag_eval_vs_eval_quantised_worst_relative_difference", std::to_string(worst_q));
  std::printf("bag-eval vs eval: worst relative difference %.3g (raw bag), %.3g (mm-quantised ground truth); "
              "valid pixels %.0f vs %.0f\n", worst_rel, worst_q, nb, ne);
}

// --depth-range scores another range, the same one as `padepth eval --depth-range` on the same frames
// (the near range 0.25-1 m here: this bag's camera passes furniture at about 1 m), and the report says
// which range it scored.
TEST(BagEval, DepthRangeAgreesWithDatasetEval) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string dir = bagtest::scratchDir() + "/near_range";
  const std::string model = bagtest::testModel("tiny_cpp.pt");
  const CommandResult be =
      runCommand(bagEval(quantisedBag(), "--model " + model + " --pose-source tf --depth-range 0.25,1 --report " + dir));
  ASSERT_EQ(be.exit_code, 0) << be.output;
  EXPECT_NE(be.output.find("depth scored in [0.25, 1] m"), std::string::npos) << be.output;
  const CommandResult ev = runCommand(bagtest::padepth() + " eval --quiet --model " + model + " --data " + s.dataset +
                                      " --list splits/test.txt --depth-range 0.25,1 --json " + dir + "/eval.json");
  ASSERT_EQ(ev.exit_code, 0) << ev.output;
  const json b = readJson(dir + "/metrics.json");
  const json e = readJson(dir + "/eval.json");
  const json& bm = b["models"][0]["metrics"];
  const json& em = e["metrics"];
  EXPECT_EQ(b["depth_range_m"], json::array({0.25, 1.0}));
  EXPECT_EQ(bm["valid_pixels"], em["valid_pixels"]);
  EXPECT_EQ(bm["frames_used"], em["frames_used"]);
  EXPECT_GT(bm["valid_pixels"].get<double>(), 0.0);
  for (const char* k : kMetrics) {
    const double x = bm["pooled"][k].get<double>(), y = em["pooled"][k].get<double>();
    EXPECT_NEAR(x, y, 1e-5 * std::abs(y) + 1e-12) << k;  // identical ground truth: float rounding only
  }
  std::ifstream md(dir + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("within [0.25, 1] m"), std::string::npos);
  // The default range's pixels differ: the flag reached the scorer.
  const json d = evaluate(options(quantisedBag(), {model}, PoseSourceKind::kTf), dir + "_default");
  EXPECT_EQ(d["depth_range_m"], json::array({1.0, 10.0}));
  EXPECT_NE(d["models"][0]["metrics"]["valid_pixels"], bm["valid_pixels"]);
  std::printf("bag-eval near range: %.0f valid pixels of 0.25-1 m (1-10 m: %.0f), AbsRel %.4f (eval %.4f)\n",
              bm["valid_pixels"].get<double>(), d["models"][0]["metrics"]["valid_pixels"].get<double>(),
              bm["pooled"]["abs_rel"].get<double>(), em["pooled"]["abs_rel"].get<double>());

  const CommandResult bad = runCommand(bagEval(s.bag, "--model " + model + " --depth-range 1,0.5 --report " + dir + "_bad"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--depth-range"), std::string::npos) << bad.output;
}

TEST(BagEval, TwoModelsOnTheImuPoseWithWrittenBag) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string dir = bagtest::scratchDir() + "/imu_two";
  const std::string out_bag = dir + "_pred.bag";
  BagEvalOptions o = options(s.bag, {bagtest::testModel("tiny_cpp.pt"), bagtest::testModel("tiny_none.pt")},
                             PoseSourceKind::kImu);
  o.write_bag_path = out_bag;
  o.write_bag_inputs = true;
  evaluate(o, dir);
  const json j = readJson(dir + "/metrics.json");
  EXPECT_EQ(j["format"], "pose_aware_depth.bag_eval/1");
  EXPECT_EQ(j["pose_source"], "imu");
  EXPECT_TRUE(j["complete"].get<bool>());
  ASSERT_EQ(j["models"].size(), 2u);
  EXPECT_EQ(j["models"][0]["label"], "tiny_cpp");
  EXPECT_EQ(j["models"][1]["label"], "tiny_none");
  // The IMU estimator has a pose from its first sample on, so every frame is scored, by both models.
  EXPECT_EQ(j["counts"]["frames_scored"].get<int>(), 45);
  for (const json& m : j["models"]) {
    EXPECT_EQ(m["metrics"]["frames_used"].get<int>(), 45);
    EXPECT_EQ(m["frames"].size(), 45u);
    EXPECT_GT(m["metrics"]["pooled"]["abs_rel"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["models"][0]["metrics"]["valid_pixels"], j["models"][1]["metrics"]["valid_pixels"]);
  // The IMU prior against the tf truth (gyro-aided filter on the hand-held motion). Measured: mean
  // 0.92 deg / max 1.47 deg pitch, mean 0.70 / max 1.23 deg roll (the same without sensor noise and
  // bias: the filter lags the motion). Bounds: mean 1.5 deg, max 5 deg.
  const json& pe = j["models"][0]["pose_error"];
  EXPECT_LT(pe["mean"]["pitch_deg"].get<double>(), 1.5) << pe.dump();
  EXPECT_LT(pe["max"]["pitch_deg"].get<double>(), 5.0) << pe.dump();
  EXPECT_LT(pe["mean"]["roll_deg"].get<double>(), 1.5) << pe.dump();
  EXPECT_LT(pe["max"]["height_m"].get<double>(), 1e-9) << pe.dump();  // height from tf
  EXPECT_TRUE(j["models"][1]["pose_error"].is_null());                // the RGB-only model takes none
  EXPECT_EQ(j["models"][0]["frames"][10]["prior"]["source"], "imu");
  EXPECT_EQ(j["models"][0]["model"]["pose_encoding"], "cpp");
  std::ifstream md(dir + "/report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("| tiny_cpp |"), std::string::npos);
  EXPECT_NE(report.find("| tiny_none |"), std::string::npos);
  EXPECT_NE(report.find("By true pitch"), std::string::npos);
  const cv::Mat png = cv::imread(dir + "/breakdown.png");
  EXPECT_EQ(png.cols, 1000);

  // The written bag: the inputs plus per model depth, its camera_info, the prior and (pose models) the CPP map.
  rosbag::Bag bag(out_bag, rosbag::bagmode::Read);
  std::map<std::string, int> count;
  rosbag::View view(bag);
  for (const rosbag::MessageInstance& m : view) ++count[m.getTopic()];
  EXPECT_EQ(count["/bag_eval/tiny_cpp/depth/image"], 45);
  EXPECT_EQ(count["/bag_eval/tiny_cpp/depth/camera_info"], 45);
  EXPECT_EQ(count["/bag_eval/tiny_cpp/pose_prior"], 45);
  EXPECT_EQ(count["/bag_eval/tiny_cpp/cpp_map"], 45);
  EXPECT_EQ(count["/bag_eval/tiny_none/depth/image"], 45);
  EXPECT_EQ(count["/bag_eval/tiny_none/cpp_map"], 0);
  EXPECT_EQ(count["/camera/color/image_raw"], 45);
  EXPECT_EQ(count["/tf_static"], 1);
  rosbag::View depth(bag, rosbag::TopicQuery("/bag_eval/tiny_cpp/depth/image"));
  const sensor_msgs::Image::ConstPtr d = depth.begin()->instantiate<sensor_msgs::Image>();
  ASSERT_TRUE(d);
  EXPECT_EQ(d->encoding, "32FC1");
  EXPECT_EQ(d->width, 160u);
  EXPECT_NEAR(d->header.stamp.toSec(), 1000.0, 1e-9);
  EXPECT_EQ(d->header.frame_id, "camera_color_optical_frame");
}

// The other pose sources of the pipeline: a fixed pose (its error against the truth is what the
// report says) and the pose regressor.
TEST(BagEval, FixedAndPredictedPoseSources) {
  const bagtest::SharedBag& s = sharedBag();
  BagEvalOptions o = options(s.bag, {bagtest::testModel("tiny_cpp.pt")}, PoseSourceKind::kFixed);
  o.pipeline.pose.fixed.pitch = 80.0 * M_PI / 180.0;
  o.pipeline.pose.fixed.roll = 0.0;
  o.pipeline.pose.fixed.height = 1.2;
  o.write_bag_path = bagtest::scratchDir() + "/fixed_pred.bag";  // predictions only (no inputs copied)
  json j = evaluate(o, bagtest::scratchDir() + "/fixed");
  {
    rosbag::Bag bag(o.write_bag_path, rosbag::bagmode::Read);
    std::map<std::string, int> count;
    rosbag::View view(bag);
    for (const rosbag::MessageInstance& m : view) ++count[m.getTopic()];
    const std::map<std::string, int> expected = {{"/bag_eval/tiny_cpp/depth/image", 45},
                                                 {"/bag_eval/tiny_cpp/depth/camera_info", 45},
                                                 {"/bag_eval/tiny_cpp/pose_prior", 45},
                                                 {"/bag_eval/tiny_cpp/cpp_map", 45}};
    EXPECT_EQ(count, expected);
  }
  ASSERT_EQ(j["counts"]["frames_scored"].get<int>(), 45);
  const json& f = j["models"][0]["frames"][3];
  EXPECT_EQ(f["prior"]["source"], "fixed");
  EXPECT_NEAR(f["prior"]["pitch_deg"].get<double>(), 80.0, 1e-9);
  EXPECT_NEAR(f["prior"]["height_m"].get<double>(), 1.2, 1e-12);
  double sum = 0.0;
  for (const json& fr : j["models"][0]["frames"]) sum += std::abs(80.0 - fr["true_pose"]["pitch_deg"].get<double>());
  EXPECT_NEAR(j["models"][0]["pose_error"]["mean"]["pitch_deg"].get<double>(), sum / 45.0, 1e-9);

  o = options(s.bag, {bagtest::testModel("tiny_cpp.pt")}, PoseSourceKind::kPredicted);
  o.pipeline.pose_model_path = bagtest::testModel("pose.pt");
  j = evaluate(o, bagtest::scratchDir() + "/predicted");
  EXPECT_EQ(j["counts"]["frames_scored"].get<int>(), 45);
  EXPECT_EQ(j["models"][0]["frames"][0]["prior"]["source"], "predicted");
  EXPECT_EQ(j["pose_source"], "predicted");
}

// --align median / lsq: the per-image oracle alignments of `padepth eval` (alignedDepth) on the raw
// output the pipeline produced; metrics are the aligned figures and an unaligned copy of the same
// frames is kept under `unaligned`, equal to a plain run's metrics.
TEST(BagEval, OracleAlignmentsKeepAnUnalignedCopy) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string model = bagtest::testModel("tiny_cpp.pt");
  const std::string dir = bagtest::scratchDir() + "/align_median";
  const CommandResult r = runCommand(bagEval(s.bag, "--model " + model + " --pose-source tf --align median --report " + dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("without alignment: AbsRel"), std::string::npos) << r.output;
  const json j = readJson(dir + "/metrics.json");
  ASSERT_EQ(j["models"].size(), 1u);
  const json& m = j["models"][0];
  ASSERT_TRUE(m.contains("unaligned")) << m.dump().substr(0, 400);
  const double aligned = m["metrics"]["pooled"]["abs_rel"].get<double>();
  const double unaligned = m["unaligned"]["metrics"]["pooled"]["abs_rel"].get<double>();
  std::printf("bag-eval tiny_cpp: AbsRel %.4f unaligned, %.4f median-aligned (median scale %.3f)\n", unaligned,
              aligned, m["alignment"]["median_scale"].get<double>());
  // Measured: 2.283 unaligned (an untrained net), 0.176 median-aligned (median scale 0.364).
  EXPECT_LE(aligned, unaligned);
  EXPECT_EQ(m["alignment"]["mode"], "median");
  EXPECT_TRUE(m["alignment"]["oracle"].get<bool>());
  EXPECT_NE(m["alignment"]["description"].get<std::string>().find("oracle"), std::string::npos);
  EXPECT_EQ(m["model"]["align"], "median");
  EXPECT_EQ(m["alignment"]["frames_refused"].get<int>(), 0);
  EXPECT_EQ(m["metrics"]["frames_used"].get<int>(), 45);
  EXPECT_EQ(m["unaligned"]["metrics"]["frames_used"].get<int>(), 45);
  ASSERT_EQ(m["frames"].size(), 45u);
  EXPECT_GT(m["frames"][0]["alignment"]["scale"].get<double>(), 0.0);
  EXPECT_FALSE(m["frames"][0]["alignment"]["refused"].get<bool>());
  std::ifstream md(dir + "/report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("## Alignment"), std::string::npos);
  EXPECT_NE(report.find("structure error only"), std::string::npos);

  // The unaligned copy is what a run without alignment scores: the same pipeline output.
  const json plain = evaluate(options(s.bag, {model}, PoseSourceKind::kTf), dir + "_plain")["models"][0];
  EXPECT_FALSE(plain.contains("unaligned"));
  // contains() first: operator[] on a const json with a missing key is undefined behaviour (ASan
  // reported a use-after-free here when the key was absent).
  EXPECT_TRUE(!plain.contains("alignment") || plain["alignment"].is_null());
  for (const char* k : kMetrics) {
    EXPECT_DOUBLE_EQ(m["unaligned"]["metrics"]["pooled"][k].get<double>(), plain["metrics"]["pooled"][k].get<double>())
        << k;
  }

  // lsq, in-process, on the metric model and on a relative one: the pipeline hands the oracle the raw
  // output of a relative model too (without an oracle, align none refuses such a model).
  BagEvalOptions o = options(s.bag, {model, bagtest::testModel("floor_relative.pt")}, PoseSourceKind::kTf);
  o.oracle = EvalAlignment::kLeastSquares;
  const json lsq = evaluate(o, dir + "_lsq");
  ASSERT_EQ(lsq["models"].size(), 2u);
  for (const json& x : lsq["models"]) {
    EXPECT_EQ(x["alignment"]["mode"], "lsq");
    const double a = x["metrics"]["pooled"]["abs_rel"].get<double>();
    const double u = x["unaligned"]["metrics"]["pooled"]["abs_rel"].get<double>();
    std::printf("bag-eval %s: AbsRel %.4f unaligned, %.4f lsq-aligned\n", x["label"].get<std::string>().c_str(), u, a);
    // Measured: tiny_cpp 2.283 -> 0.191, floor_relative (a fixed-pose floor disparity) 0.927 -> 0.248.
    EXPECT_LT(a, u) << x["label"];
  }
  EXPECT_NE(lsq["models"][1]["alignment"]["description"].get<std::string>().find("scale and shift in inverse depth"),
            std::string::npos);
  BagEvalOptions refused = options(s.bag, {bagtest::testModel("floor_relative.pt")}, PoseSourceKind::kTf);
  refused.pipeline.align = "none";
  EXPECT_NE(errorOf(refused).find("align none cannot give metres"), std::string::npos);
  // kFloor is the pipeline's alignment, not an oracle.
  BagEvalOptions floor_oracle = options(s.bag, {model}, PoseSourceKind::kTf);
  floor_oracle.oracle = EvalAlignment::kFloor;
  EXPECT_NE(errorOf(floor_oracle).find("pipeline.align floor"), std::string::npos);

  // A bad value is a usage error naming the accepted ones.
  const CommandResult bad = runCommand(bagEval(s.bag, "--model " + model + " --align mean --report " + dir + "_bad"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("auto, none, median, lsq, floor or floor_scale"), std::string::npos) << bad.output;
  // floor_scale corrects metric models only: a usage error naming the kinds it applies to.
  const CommandResult rel = runCommand(bagEval(s.bag, "--model " + bagtest::testModel("floor_relative.pt") +
                                                          " --align floor_scale --report " + dir + "_fs"));
  EXPECT_EQ(rel.exit_code, 2) << rel.output;
  EXPECT_NE(rel.output.find("metric_depth models only"), std::string::npos) << rel.output;
  // The floor_scale guard's share of the image: [0, 1], a usage error naming the flag.
  const CommandResult guard = runCommand(
      bagEval(s.bag, "--model " + model + " --align floor_scale --floor-scale-min-support 2 --report " + dir + "_g"));
  EXPECT_EQ(guard.exit_code, 2) << guard.output;
  EXPECT_NE(guard.output.find("--floor-scale-min-support 2 must be in [0, 1]"), std::string::npos) << guard.output;
  const CommandResult pool = runCommand(bagEval(s.bag, "--model " + model + " --align-pooling mean --report " + dir + "_p"));
  EXPECT_EQ(pool.exit_code, 2) << pool.output;
  EXPECT_NE(pool.output.find("lowpass, median"), std::string::npos) << pool.output;
}

// --align floor through the pipeline (with its temporal filter) also keeps the unaligned copy.
TEST(BagEval, FloorAlignmentKeepsAnUnalignedCopy) {
  const bagtest::SharedBag& s = sharedBag();
  BagEvalOptions o = options(s.bag, {bagtest::testModel("floor_relative.pt")}, PoseSourceKind::kTf);
  const json j = evaluate(o, bagtest::scratchDir() + "/align_floor");  // align auto: floor for a relative model
  const json& m = j["models"][0];
  EXPECT_EQ(m["alignment"]["mode"], "floor");
  EXPECT_FALSE(m["alignment"]["oracle"].get<bool>());
  ASSERT_TRUE(m.contains("unaligned"));
  EXPECT_EQ(m["unaligned"]["metrics"]["frames_used"], m["metrics"]["frames_used"]);
  ASSERT_GT(m["frames"].size(), 0u);
  EXPECT_TRUE(m["frames"][0]["alignment"].contains("fitted"));
  EXPECT_TRUE(m["frames"][0]["alignment"].contains("fit"));
  // Scale stability over the sequence: frame-to-frame |d ln scale| of the scale used.
  const json& st = m["alignment"]["frame_to_frame_abs_dlog_scale"];
  EXPECT_GT(st["pairs"].get<int>(), 0) << st.dump();
  EXPECT_GE(st["p90"].get<double>(), st["median"].get<double>());
}

TEST(BagEval, MissingOrWrongInputsAreClearErrors) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string model = bagtest::testModel("tiny_cpp.pt");
  const std::string text = bagtest::scratchDir() + "/not_a_bag.bag";
  std::ofstream(text) << "hello\n";
  struct Case {
    BagEvalOptions o;
    std::string expect;
  };
  std::vector<Case> cases;
  cases.push_back({options("/nonexistent/run.bag", {model}, PoseSourceKind::kTf), "does not exist"});
  cases.push_back({options(text, {model}, PoseSourceKind::kTf), "is not a ROS bag"});
  cases.push_back({options(s.bag, {model}, PoseSourceKind::kTf), "has no messages on /camera/depth/image"});
  cases.back().o.topics.gt = "/camera/depth/image";
  cases.push_back({options(s.bag, {model}, PoseSourceKind::kTf), "carries sensor_msgs/Imu, expected sensor_msgs/Image"});
  cases.back().o.topics.gt = "imu/data_raw";  // without the leading slash: the same topic
  cases.push_back({options(s.bag, {model}, PoseSourceKind::kImu), "has no messages on /imu/data (pose source imu)"});
  cases.back().o.topics.imu = "/imu/data";
  cases.push_back({options(s.bag, {model}, PoseSourceKind::kTf), "/camera/color/camera_info"});
  cases.back().o.topics.info = "/camera/color/info";
  cases.push_back({options(s.bag, {"/nonexistent/m.pt"}, PoseSourceKind::kTf), "/nonexistent/m.pt"});
  cases.push_back({options(s.bag, {}, PoseSourceKind::kTf), "no model given"});
  for (const Case& c : cases) {
    const std::string what = errorOf(c.o);
    EXPECT_NE(what.find(c.expect), std::string::npos) << what;
  }
  // A missing topic names what the bag has.
  BagEvalOptions o = options(s.bag, {model}, PoseSourceKind::kTf);
  o.topics.gt = "/camera/depth/image";
  EXPECT_NE(errorOf(o).find("/camera/depth_gt/image (sensor_msgs/Image, 45 messages)"), std::string::npos) << errorOf(o);
  // The command line turns them into exit status 1, bad flags into 2.
  const std::string m = " --model " + model + " --report " + bagtest::scratchDir() + "/err";
  const CommandResult r = runCommand(bagEval(s.bag, m + " --gt-topic /camera/depth/image"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("has no messages on /camera/depth/image"), std::string::npos) << r.output;
  EXPECT_EQ(runCommand(bagEval(s.bag, m + " --pose-source gps")).exit_code, 2);
}

TEST(BagEval, NoTruePoseMeansNothingEvaluated) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string dir = bagtest::scratchDir() + "/no_truth";
  const CommandResult r = runCommand(bagEval(s.bag, "--model " + bagtest::testModel("tiny_cpp.pt") +
                                                        " --pose-source tf --true-floor-frame map --report " + dir));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nothing could be evaluated"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no true pose from tf"), std::string::npos) << r.output;
  const json j = readJson(dir + "/metrics.json");  // the report is still written, with the reason
  EXPECT_EQ(j["counts"]["frames_without_true_pose"].get<int>(), 45);
  EXPECT_EQ(j["counts"]["frames_scored"].get<int>(), 0);
  EXPECT_FALSE(fs::exists(dir + "/breakdown.png"));
}

// Issue 32, item 17, for bag-eval as for eval: a model whose output is never a finite positive depth
// (here all NaN) scored no pixel, yet the run exited 0 with coverage 0. Now it exits 1 naming the
// model, also beside a model that works; the report is still written, with coverage 0.
TEST(BagEval, ModelThatScoresNoPixelIsAFailure) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string nan_model = bagtest::testModel("nan_output.pt");
  const std::string dir = bagtest::scratchDir() + "/nan_model";
  CommandResult r = runCommand(bagEval(s.bag, "--model " + nan_model + " --pose-source tf --report " + dir));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nothing was scored for model nan_output"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("coverage 0"), std::string::npos) << r.output;
  json j = readJson(dir + "/metrics.json");
  EXPECT_EQ(j["models"][0]["metrics"]["coverage"].get<double>(), 0.0) << j["models"][0]["metrics"].dump();
  const std::string both = bagtest::scratchDir() + "/nan_and_tiny";
  r = runCommand(bagEval(s.bag, "--model " + bagtest::testModel("tiny_cpp.pt") + " --model " + nan_model +
                                    " --pose-source tf --report " + both));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nothing was scored for model nan_output"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("nothing was scored for model tiny_cpp"), std::string::npos) << r.output;
}

TEST(BagEval, UnmatchedStampsAreReported) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string shifted = bagtest::scratchDir() + "/shifted.bag";
  copyWithGroundTruth(s.bag, shifted, [](sensor_msgs::Image* img) { img->header.stamp += ros::Duration(0.02); });
  const std::string dir = bagtest::scratchDir() + "/unmatched";
  BagEvalOptions o = options(shifted, {bagtest::testModel("tiny_cpp.pt")}, PoseSourceKind::kTf);
  json j = evaluate(o, dir);
  EXPECT_EQ(j["counts"]["frames_scored"].get<int>(), 0);
  EXPECT_EQ(j["counts"]["frames_without_ground_truth"].get<int>(), 45);
  EXPECT_EQ(j["counts"]["ground_truth_unmatched"].get<int>(), 45);
  bool named = false;
  for (const json& w : j["warnings"]) {
    named = named || w.get<std::string>().find("no ground truth on /camera/depth_gt/image") != std::string::npos;
  }
  EXPECT_TRUE(named) << j["warnings"].dump();
  // A tolerance wider than the offset (and below half the frame interval) pairs them again.
  o.stamp_tolerance_s = 0.025;
  j = evaluate(o, dir);
  EXPECT_EQ(j["counts"]["frames_scored"].get<int>(), 45);
  EXPECT_EQ(j["counts"]["ground_truth_unmatched"].get<int>(), 0);
}

void copyPrefix(const std::string& in, const std::string& out, double fraction) {
  std::ifstream f(in, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  bytes.resize(static_cast<std::size_t>(bytes.size() * fraction));
  std::ofstream(out, std::ios::binary) << bytes;
}

TEST(BagEval, TruncatedBagGivesPartialResults) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string cut = bagtest::scratchDir() + "/truncated.bag";
  copyPrefix(s.bag, cut, 0.6);
  const std::string dir = bagtest::scratchDir() + "/truncated";
  BagEvalOptions o = options(cut, {bagtest::testModel("tiny_cpp.pt")}, PoseSourceKind::kTf);
  o.reindex_truncated = false;
  EXPECT_NE(errorOf(o).find("rosbag reindex"), std::string::npos) << errorOf(o);
  o.reindex_truncated = true;
  const json j = evaluate(o, dir);
  EXPECT_FALSE(j["complete"].get<bool>());
  const int scored = j["counts"]["frames_scored"].get<int>();
  // 60 % of the file holds roughly the first 60 % of the frames (whole chunks only).
  EXPECT_GT(scored, 10);
  EXPECT_LT(scored, 40);
  bool mentioned = false;
  for (const json& w : j["warnings"]) mentioned = mentioned || w.get<std::string>().find("reindex") != std::string::npos;
  EXPECT_TRUE(mentioned) << j["warnings"].dump();
  // The reindexed copy is removed afterwards.
  EXPECT_FALSE(fs::exists(j["source"]["reindexed_copy"].get<std::string>()));
}

// A bag cut so short that its reindexed copy holds nothing: the error says that the bag is damaged
// and was reindexed (not only "the bag is empty"), and the temporary folder is gone on this exit
// path too (it used to stay behind in /tmp after every such run).
TEST(BagEval, DamagedBagErrorSaysSoAndLeavesNoTemporaryFolder) {
  const bagtest::SharedBag& s = sharedBag();
  const std::string cut = bagtest::scratchDir() + "/cut_short.bag";
  copyPrefix(s.bag, cut, 0.002);
  const std::string temp = bagtest::scratchDir() + "/reindex_temp";
  fs::create_directories(temp);
  BagEvalOptions o = options(cut, {bagtest::testModel("tiny_cpp.pt")}, PoseSourceKind::kTf);
  o.temp_dir = temp;
  const std::string e = errorOf(o);
  EXPECT_NE(e.find("damaged"), std::string::npos) << e;
  EXPECT_NE(e.find("reindex"), std::string::npos) << e;
  EXPECT_EQ(e.find("the bag is empty"), std::string::npos) << e;
  EXPECT_TRUE(fs::is_empty(temp)) << "left behind: " << fs::directory_iterator(temp)->path();
  // The successful path removes it as well.
  const std::string partial = bagtest::scratchDir() + "/cut_60.bag";
  copyPrefix(s.bag, partial, 0.6);
  o.bag_path = partial;
  evaluate(o, bagtest::scratchDir() + "/cut_60");
  EXPECT_TRUE(fs::is_empty(temp));
}

TEST(BagEval, CorruptChunkStopsWithPartialResults) {
  const bagtest::SharedBag& s = sharedBag();
  std::ifstream f(s.bag, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  // Overwrite 4 kB in the middle of the file (inside a compressed chunk; the index at the end stays).
  const std::size_t at = bytes.size() / 2;
  for (std::size_t i = 0; i < 4096; ++i) bytes[at + i] = static_cast<char>((i * 131 + 7) & 0xff);
  const std::string bad = bagtest::scratchDir() + "/corrupt.bag";
  std::ofstream(bad, std::ios::binary) << bytes;
  const std::string dir = bagtest::scratchDir() + "/corrupt";
  const json j = evaluate(options(bad, {bagtest::testModel("tiny_cpp.pt")}, PoseSourceKind::kTf), dir);
  EXPECT_FALSE(j["complete"].get<bool>()) << j["warnings"].dump();
  const int scored = j["counts"]["frames_scored"].get<int>();
  EXPECT_GT(scored, 5);
  EXPECT_LT(scored, 45);
  std::printf("corrupt bag: %d of 45 frames scored; %s\n", scored, j["source"].value("stopped", std::string("?")).c_str());
}

TEST(BagEval, EmptyBagIsAnError) {
  const std::string empty = bagtest::scratchDir() + "/empty.bag";
  {
    rosbag::Bag b(empty, rosbag::bagmode::Write);
  }
  const std::string what = errorOf(options(empty, {bagtest::testModel("tiny_cpp.pt")}, PoseSourceKind::kTf));
  EXPECT_NE(what.find("the bag is empty"), std::string::npos) << what;
}

TEST(BagEval, ModelLabels) {
  EXPECT_EQ(modelLabel("models/cpp-pda.v2.pt", {}), "cpp_pda_v2");
  EXPECT_EQ(modelLabel("a/x.pt", {"x"}), "x_2");
  EXPECT_EQ(modelLabel("a/x.pt", {"x", "x_2"}), "x_3");
  EXPECT_EQ(modelLabel("7up.pt", {}), "m_7up");
}

// ---- the config file ---------------------------------------------------------------------------------

TEST(YamlConfig, ReadsTheShippedDefaults) {
  const std::string path = std::string(PADEPTH_SOURCE_DIR) + "/config/default.yaml";
  const auto values = readSimpleYaml(path);
  FramePipelineConfig c;
  c.pose.source = PoseSourceKind::kTf;  // overwritten by the file
  std::vector<std::string> ignored;
  applyPipelineParameters(values, path, &c, &ignored);
  EXPECT_EQ(c.pose.source, PoseSourceKind::kImu);
  EXPECT_EQ(c.pose.height_source, HeightSourceKind::kTf);
  EXPECT_EQ(c.pose.gravity_frame, "odom");
  EXPECT_EQ(c.pose.floor_frame, "base_footprint");
  EXPECT_EQ(c.pose.on_stale, StalePolicy::kSkip);
  EXPECT_NEAR(c.pose.fixed.pitch, M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(c.pose.fixed.height, 1.5);
  EXPECT_TRUE(std::isnan(c.ceiling_m));  // 0.0 = the model's contract
  EXPECT_DOUBLE_EQ(c.imu.time_constant_s, 1.5);
  EXPECT_TRUE(c.pose_model_path.empty());
  EXPECT_NE(std::find(ignored.begin(), ignored.end(), "queue_size"), ignored.end());
  EXPECT_NO_THROW(c.pose.validate());
  EXPECT_NO_THROW(c.imu.validate());
}

TEST(YamlConfig, SectionsQuotesAndInfinity) {
  const std::string path = bagtest::scratchDir() + "/sections.yaml";
  std::ofstream(path) << "# comment\npose_aware_depth:\n  pose_source: 'tf'   # trailing\n  gravity_frame: \"map #1\"\n"
                         "  imu_accel_gate_sigma: .inf\n  ceiling_height: 2.5\n";
  const auto values = readSimpleYaml(path);
  FramePipelineConfig c;
  applyPipelineParameters(values, path, &c, nullptr);
  EXPECT_EQ(c.pose.source, PoseSourceKind::kTf);
  EXPECT_EQ(c.pose.gravity_frame, "map #1");
  EXPECT_TRUE(std::isinf(c.imu.accel_gate_sigma));
  EXPECT_DOUBLE_EQ(c.ceiling_m, 2.5);
}

TEST(YamlConfig, BadFilesNameTheLine) {
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {{"pose_source: imu\n- a\n", ":2: only 'key: value'"},
                        {"a: 1\na: 2\n", ":2: 'a' is given twice (first on line 1)"},
                        {"max_pose_age: soon\n", ":1: max_pose_age: expected a number"},
                        {"pose_source: gps\n", ":1: pose_source: "},
                        {"imu_use_orientation: maybe\n", "expected true or false"},
                        {"list: [1, 2]\n", "only scalar values"},
                        {"just a line\n", "expected 'key: value'"},
                        {"x: 'open\n", "unterminated"}};
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = bagtest::scratchDir() + "/bad" + std::to_string(i++) + ".yaml";
    std::ofstream(path) << c.text;
    try {
      FramePipelineConfig cfg;
      applyPipelineParameters(readSimpleYaml(path), path, &cfg, nullptr);
      ADD_FAILURE() << "no error for: " << c.text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(readSimpleYaml("/nonexistent/x.yaml"), InputError);
}

}  // namespace
}  // namespace pose_aware_depth
