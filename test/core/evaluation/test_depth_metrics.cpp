#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/evaluation/depth_metrics.h"
#include "pose_aware_depth/core/base/error.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr float kInff = std::numeric_limits<float>::infinity();

cv::Mat image(int rows, int cols, std::initializer_list<float> values) {
  cv::Mat m(rows, cols, CV_32FC1);
  auto it = values.begin();
  for (int v = 0; v < rows; ++v) {
    for (int u = 0; u < cols; ++u) m.at<float>(v, u) = *it++;
  }
  return m;
}

pad::CameraPose pose(double pitch_deg, double roll_deg, double height_m) {
  return pad::CameraPose{pitch_deg * kDeg, roll_deg * kDeg, height_m};
}

const pad::CameraPose kUpright = pose(92.0, 1.0, 1.52);

// The 2x2 hand fixture used by several tests.
//   g = [2 4; 5 10], d = [2.5 4; 4 9] (all exact in float)
//   pixel     |d-g|/g  (d-g)^2  (d-g)^2/g  max(d/g,g/d)          ln(d/g)^2
//   (2, 2.5)   0.25     0.25     0.125      1.25 (not < 1.25)    ln(1.25)^2
//   (4, 4)     0        0        0          1                    0
//   (5, 4)     0.2      1        0.2        1.25 (not < 1.25)    ln(0.8)^2 = ln(1.25)^2
//   (10, 9)    0.1      1        0.1        1.111...             ln(0.9)^2
//   AbsRel = 0.55 / 4 = 0.1375, SqRel = 0.425 / 4 = 0.10625, RMSE = sqrt(2.25 / 4) = 0.75,
//   RMSlog = sqrt((2 ln(1.25)^2 + ln(0.9)^2) / 4) = sqrt((0.0995861 + 0.0111008) / 4) = 0.1663482,
//   delta1 = 2 / 4 = 0.5 (strict '<' leaves the two exact 1.25 ratios out), delta2 = delta3 = 1.
cv::Mat handGt() { return image(2, 2, {2.f, 4.f, 5.f, 10.f}); }
cv::Mat handPred() { return image(2, 2, {2.5f, 4.f, 4.f, 9.f}); }
const double kHandRmsLog =
    std::sqrt((2.0 * std::log(1.25) * std::log(1.25) + std::log(0.9) * std::log(0.9)) / 4.0);

void expectHandMetrics(const pad::DepthErrorMetrics& m) {
  EXPECT_DOUBLE_EQ(m.abs_rel, 0.1375);
  EXPECT_DOUBLE_EQ(m.sq_rel, 0.10625);
  EXPECT_DOUBLE_EQ(m.rmse, 0.75);
  EXPECT_NEAR(m.rms_log, 0.1663482, 1e-7);  // hand value, 7 digits
  EXPECT_DOUBLE_EQ(m.rms_log, kHandRmsLog);
  EXPECT_DOUBLE_EQ(m.delta1, 0.5);
  EXPECT_DOUBLE_EQ(m.delta2, 1.0);
  EXPECT_DOUBLE_EQ(m.delta3, 1.0);
}

}  // namespace

TEST(DepthMetrics, HandComputedTwoByTwo) {
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(handPred(), handGt(), kUpright);
  const pad::DepthMetricsResult r = acc.result();
  expectHandMetrics(r.overall.pooled);
  expectHandMetrics(r.overall.per_image_mean);  // one frame: both the same
  EXPECT_EQ(r.overall.valid_pixels, 4);
  EXPECT_EQ(r.overall.covered_pixels, 4);
  EXPECT_DOUBLE_EQ(r.overall.coverage, 1.0);
  EXPECT_EQ(r.overall.frames_used, 1);
  EXPECT_EQ(r.overall.frames_skipped, 0);
  EXPECT_EQ(r.overall.frames_in_per_image_mean, 1);
  EXPECT_EQ(acc.frameCount(), 1);
}

TEST(DepthMetrics, DeltaThresholdsAreStrictPowersOf125) {
  // Ratios exactly 1.25, 1.5625 and 1.953125 (all exact in float): each misses its own threshold
  // and hits the next one. g = 4, d = 5, 6.25, 7.8125.
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(image(1, 3, {5.f, 6.25f, 7.8125f}), image(1, 3, {4.f, 4.f, 4.f}), kUpright);
  const auto m = acc.result().overall.pooled;
  EXPECT_DOUBLE_EQ(m.delta1, 0.0);
  EXPECT_DOUBLE_EQ(m.delta2, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.delta3, 2.0 / 3.0);
}

TEST(DepthMetrics, InvalidGroundTruthAndCoverage) {
  // g = [NaN 0.5 12 inf;  1 10 3 6;  2 2 2 2],  d = [1 1 1 1;  1 NaN -2 7.5;  0 inf 2 -inf]
  // valid (finite g in [1, 10], edges included): 1, 10, 3, 6, 2, 2, 2, 2 -> 8 pixels.
  // covered (finite d > 0): (1,1), (6,7.5), (2,2) -> 3; uncovered: NaN, -2, 0, +inf, -inf -> 5.
  // The first row's predictions are never looked at (ground truth out of range or invalid).
  // Over the covered pixels: |d-g|/g = 0, 0.25, 0 -> AbsRel = 0.25 / 3;
  // (d-g)^2 = 0, 2.25, 0 -> RMSE = sqrt(0.75); (d-g)^2/g = 0.375 -> SqRel = 0.125;
  // ratios 1, 1.25, 1 -> delta1 = 2/3, delta2 = 1; RMSlog = sqrt(ln(1.25)^2 / 3).
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(image(3, 4, {1.f, 1.f, 1.f, 1.f, 1.f, kNaNf, -2.f, 7.5f, 0.f, kInff, 2.f, -kInff}),
               image(3, 4, {kNaNf, 0.5f, 12.f, kInff, 1.f, 10.f, 3.f, 6.f, 2.f, 2.f, 2.f, 2.f}),
               kUpright);
  const auto r = acc.result().overall;
  EXPECT_EQ(r.valid_pixels, 8);
  EXPECT_EQ(r.covered_pixels, 3);
  EXPECT_DOUBLE_EQ(r.coverage, 3.0 / 8.0);
  EXPECT_DOUBLE_EQ(r.pooled.abs_rel, 0.25 / 3.0);
  EXPECT_DOUBLE_EQ(r.pooled.sq_rel, 0.125);
  EXPECT_DOUBLE_EQ(r.pooled.rmse, std::sqrt(0.75));
  EXPECT_DOUBLE_EQ(r.pooled.rms_log, std::sqrt(std::log(1.25) * std::log(1.25) / 3.0));
  EXPECT_DOUBLE_EQ(r.pooled.delta1, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.pooled.delta2, 1.0);
  EXPECT_EQ(r.frames_used, 1);
}

TEST(DepthMetrics, PixelsOutsideTheRangeAreIgnored) {
  // The hand fixture plus pixels whose ground truth lies just outside [1, 10] m with absurd
  // predictions: the metrics must not move.
  cv::Mat g(2, 4, CV_32FC1), d(2, 4, CV_32FC1);
  handGt().copyTo(g(cv::Rect(0, 0, 2, 2)));
  handPred().copyTo(d(cv::Rect(0, 0, 2, 2)));
  g.at<float>(0, 2) = std::nextafter(1.f, 0.f);
  g.at<float>(0, 3) = std::nextafter(10.f, 11.f);
  g.at<float>(1, 2) = 0.f;
  g.at<float>(1, 3) = 50.f;
  d(cv::Rect(2, 0, 2, 2)).setTo(1000.f);
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(d, g, kUpright);
  const auto r = acc.result().overall;
  expectHandMetrics(r.pooled);
  EXPECT_EQ(r.valid_pixels, 4);
  EXPECT_DOUBLE_EQ(r.coverage, 1.0);
}

TEST(DepthMetrics, FramesWithoutValidPixelsAreSkippedAndCounted) {
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(handPred(), handGt(), kUpright);
  // All-NaN ground truth and an all-out-of-range one: skipped.
  acc.addFrame(image(2, 2, {1.f, 2.f, 3.f, 4.f}), image(2, 2, {kNaNf, kNaNf, kNaNf, kNaNf}),
               kUpright);
  acc.addFrame(image(1, 2, {1.f, 2.f}), image(1, 2, {0.2f, 11.f}), pose(45, 0, 0.8));
  const auto r = acc.result();
  EXPECT_EQ(r.overall.frames_used, 1);
  EXPECT_EQ(r.overall.frames_skipped, 2);
  EXPECT_EQ(acc.frameCount(), 3);
  expectHandMetrics(r.overall.pooled);
  expectHandMetrics(r.overall.per_image_mean);
  EXPECT_EQ(r.overall.valid_pixels, 4);
  // The skipped frame still appears in its pose bin (pitch 45 deg -> bin 4), with no metrics.
  ASSERT_EQ(r.pitch_bins.size(), 2u);
  EXPECT_EQ(r.pitch_bins[0].bin, 4);
  EXPECT_EQ(r.pitch_bins[0].stats.frames_skipped, 1);
  EXPECT_EQ(r.pitch_bins[0].stats.frames_used, 0);
  EXPECT_TRUE(std::isnan(r.pitch_bins[0].stats.pooled.abs_rel));
  EXPECT_TRUE(std::isnan(r.pitch_bins[0].stats.coverage));
}

TEST(DepthMetrics, UsedFrameWithoutCoverage) {
  // Valid ground truth, all predictions NaN: counts in coverage and frames_used, not in the
  // per-image means (whose frame count says so).
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(handPred(), handGt(), kUpright);
  acc.addFrame(image(1, 4, {kNaNf, kNaNf, kNaNf, kNaNf}), image(1, 4, {2.f, 3.f, 4.f, 5.f}),
               kUpright);
  const auto r = acc.result().overall;
  EXPECT_EQ(r.frames_used, 2);
  EXPECT_EQ(r.frames_without_coverage, 1);
  EXPECT_EQ(r.frames_in_per_image_mean, 1);
  EXPECT_EQ(r.valid_pixels, 8);
  EXPECT_EQ(r.covered_pixels, 4);
  EXPECT_DOUBLE_EQ(r.coverage, 0.5);
  expectHandMetrics(r.pooled);
  expectHandMetrics(r.per_image_mean);
}

TEST(DepthMetrics, PooledAndPerImageMeansDiffer) {
  // Frame A: one pixel g = 2, d = 3: AbsRel 0.5, SqRel 0.5, RMSE 1, delta1 0 (ratio 1.5).
  // Frame B: four pixels g = d = 4: every error 0, delta1 1.
  // Pooled over 5 pixels: AbsRel 0.5 / 5 = 0.1, SqRel 0.1, RMSE sqrt(1 / 5), delta1 4 / 5.
  // Per-image: AbsRel (0.5 + 0) / 2 = 0.25, SqRel 0.25, RMSE (1 + 0) / 2 = 0.5, delta1 0.5.
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(image(1, 1, {3.f}), image(1, 1, {2.f}), kUpright);
  acc.addFrame(image(2, 2, {4.f, 4.f, 4.f, 4.f}), image(2, 2, {4.f, 4.f, 4.f, 4.f}), kUpright);
  const auto r = acc.result().overall;
  EXPECT_DOUBLE_EQ(r.pooled.abs_rel, 0.1);
  EXPECT_DOUBLE_EQ(r.pooled.sq_rel, 0.1);
  EXPECT_DOUBLE_EQ(r.pooled.rmse, std::sqrt(0.2));
  EXPECT_DOUBLE_EQ(r.pooled.delta1, 0.8);
  EXPECT_DOUBLE_EQ(r.pooled.rms_log, std::sqrt(std::log(1.5) * std::log(1.5) / 5.0));
  EXPECT_DOUBLE_EQ(r.per_image_mean.abs_rel, 0.25);
  EXPECT_DOUBLE_EQ(r.per_image_mean.sq_rel, 0.25);
  EXPECT_DOUBLE_EQ(r.per_image_mean.rmse, 0.5);
  EXPECT_DOUBLE_EQ(r.per_image_mean.delta1, 0.5);
  EXPECT_DOUBLE_EQ(r.per_image_mean.rms_log, std::log(1.5) / 2.0);
}

TEST(DepthMetrics, BreakdownBinsByTruePose) {
  // Frame A (hand fixture) at pitch 92, roll -2 deg, 1.52 m; frame B (one pixel g = 2, d = 3) at
  // pitch 45, roll 3 deg, 1.55 m. Both share height bin 15; pitch and roll bins hold one each.
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(handPred(), handGt(), pose(92, -2, 1.52));
  acc.addFrame(image(1, 1, {3.f}), image(1, 1, {2.f}), pose(45, 3, 1.55));
  const auto r = acc.result();
  ASSERT_EQ(r.pitch_bins.size(), 2u);
  EXPECT_EQ(r.pitch_bins[0].bin, 4);
  EXPECT_EQ(r.pitch_bins[0].label, "[40, 50) deg");
  EXPECT_DOUBLE_EQ(r.pitch_bins[0].stats.pooled.abs_rel, 0.5);
  EXPECT_EQ(r.pitch_bins[1].bin, 9);
  EXPECT_EQ(r.pitch_bins[1].label, "[90, 100) deg");
  expectHandMetrics(r.pitch_bins[1].stats.pooled);
  EXPECT_EQ(r.pitch_bins[1].stats.frames_used, 1);

  ASSERT_EQ(r.roll_bins.size(), 2u);
  EXPECT_EQ(r.roll_bins[0].bin, -1);
  EXPECT_EQ(r.roll_bins[0].label, "[-5, 0) deg");
  expectHandMetrics(r.roll_bins[0].stats.pooled);
  EXPECT_EQ(r.roll_bins[1].bin, 0);
  EXPECT_DOUBLE_EQ(r.roll_bins[1].stats.pooled.abs_rel, 0.5);

  ASSERT_EQ(r.height_bins.size(), 1u);
  EXPECT_EQ(r.height_bins[0].bin, 15);
  EXPECT_EQ(r.height_bins[0].label, "[1.5, 1.6) m");
  EXPECT_EQ(r.height_bins[0].stats.frames_used, 2);
  EXPECT_EQ(r.height_bins[0].stats.valid_pixels, 5);
  // Pooled over 5 pixels: AbsRel (0.55 + 0.5) / 5; per image (0.1375 + 0.5) / 2.
  EXPECT_DOUBLE_EQ(r.height_bins[0].stats.pooled.abs_rel, 1.05 / 5.0);
  EXPECT_DOUBLE_EQ(r.height_bins[0].stats.per_image_mean.abs_rel, 0.6375 / 2.0);
  EXPECT_EQ(&r.bins(pad::PoseAxis::kRoll), &r.roll_bins);
}

namespace {

// Random frames: ground truth in [0.5, 12) m with some NaN, predictions noisy with some NaN and
// some non-positive, random sizes and poses.
struct Frame {
  cv::Mat pred, gt;
  pad::CameraPose pose;
};

std::vector<Frame> randomFrames(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
  };
  std::vector<Frame> frames;
  for (int i = 0; i < n; ++i) {
    Frame f;
    const int rows = 8 + static_cast<int>(rng() % 24), cols = 8 + static_cast<int>(rng() % 40);
    f.gt.create(rows, cols, CV_32FC1);
    f.pred.create(rows, cols, CV_32FC1);
    for (int v = 0; v < rows; ++v) {
      for (int u = 0; u < cols; ++u) {
        const double g = uniform(0.5, 12.0);
        const double p = uniform(0.0, 1.0);
        f.gt.at<float>(v, u) = p < 0.05 ? kNaNf : static_cast<float>(g);
        const double d = g * uniform(0.6, 1.5);
        f.pred.at<float>(v, u) =
            p > 0.97 ? kNaNf : (p > 0.96 ? -1.f : static_cast<float>(d));
      }
    }
    if (i % 7 == 3) f.gt.setTo(kNaNf);  // a skipped frame now and then
    f.pose = pose(uniform(60, 120), uniform(-12, 12), uniform(0.9, 1.9));
    frames.push_back(f);
  }
  return frames;
}

double relDiff(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return 0.0;
  return std::abs(a - b) / std::max(std::abs(b), 1e-300);
}

double maxRelDiff(const pad::DepthErrorMetrics& a, const pad::DepthErrorMetrics& b) {
  double m = 0.0;
  m = std::max(m, relDiff(a.abs_rel, b.abs_rel));
  m = std::max(m, relDiff(a.sq_rel, b.sq_rel));
  m = std::max(m, relDiff(a.rmse, b.rmse));
  m = std::max(m, relDiff(a.rms_log, b.rms_log));
  m = std::max(m, relDiff(a.delta1, b.delta1));
  m = std::max(m, relDiff(a.delta2, b.delta2));
  m = std::max(m, relDiff(a.delta3, b.delta3));
  return m;
}

// Largest relative difference over every metric of every group; counts must match exactly.
double compareResults(const pad::DepthMetricsResult& a, const pad::DepthMetricsResult& b) {
  auto group = [](const pad::DepthMetricsGroup& x, const pad::DepthMetricsGroup& y) {
    EXPECT_EQ(x.valid_pixels, y.valid_pixels);
    EXPECT_EQ(x.covered_pixels, y.covered_pixels);
    EXPECT_EQ(x.frames_used, y.frames_used);
    EXPECT_EQ(x.frames_skipped, y.frames_skipped);
    EXPECT_EQ(x.frames_without_coverage, y.frames_without_coverage);
    EXPECT_EQ(x.frames_in_per_image_mean, y.frames_in_per_image_mean);
    return std::max({maxRelDiff(x.pooled, y.pooled), maxRelDiff(x.per_image_mean, y.per_image_mean),
                     relDiff(x.coverage, y.coverage)});
  };
  double m = group(a.overall, b.overall);
  for (pad::PoseAxis axis : {pad::PoseAxis::kPitch, pad::PoseAxis::kRoll, pad::PoseAxis::kHeight}) {
    const auto &ba = a.bins(axis), &bb = b.bins(axis);
    EXPECT_EQ(ba.size(), bb.size());
    if (ba.size() != bb.size()) return 1.0;
    for (std::size_t i = 0; i < ba.size(); ++i) {
      EXPECT_EQ(ba[i].bin, bb[i].bin);
      EXPECT_EQ(ba[i].label, bb[i].label);
      m = std::max(m, group(ba[i].stats, bb[i].stats));
    }
  }
  return m;
}

}  // namespace

TEST(DepthMetrics, MergeEqualsSingleAccumulator) {
  const std::vector<Frame> frames = randomFrames(60, 2021);
  pad::DepthMetricsAccumulator single;
  for (const Frame& f : frames) single.addFrame(f.pred, f.gt, f.pose);
  const auto expected = single.result();
  ASSERT_EQ(expected.overall.frames_skipped, 9);  // i % 7 == 3 for i < 60
  ASSERT_GT(expected.pitch_bins.size(), 3u);
  ASSERT_GT(expected.roll_bins.size(), 3u);

  // Four "threads", frames dealt round-robin, merged in two different trees.
  std::vector<pad::DepthMetricsAccumulator> parts(4);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    parts[i % 4].addFrame(frames[i].pred, frames[i].gt, frames[i].pose);
  }
  pad::DepthMetricsAccumulator left_fold;
  for (const auto& p : parts) left_fold.merge(p);
  pad::DepthMetricsAccumulator ab = parts[3], cd = parts[1];
  ab.merge(parts[2]);
  cd.merge(parts[0]);
  cd.merge(ab);
  // Frames in reverse order into one accumulator.
  pad::DepthMetricsAccumulator reversed;
  for (auto it = frames.rbegin(); it != frames.rend(); ++it) reversed.addFrame(it->pred, it->gt, it->pose);

  // Measured: the largest relative difference over all metrics of all groups was exactly 0 for all
  // three (Neumaier summation of the frame sums). Bound 1e-14, leaving room for 1-ulp differences
  // on another compiler or with other frames.
  EXPECT_EQ(left_fold.frameCount(), 60);
  EXPECT_LE(compareResults(left_fold.result(), expected), 1e-14);
  EXPECT_LE(compareResults(cd.result(), expected), 1e-14);
  EXPECT_LE(compareResults(reversed.result(), expected), 1e-14);
}

TEST(DepthMetrics, MergeWithItselfDoublesTheCounts) {
  const std::vector<Frame> frames = randomFrames(10, 7);
  pad::DepthMetricsAccumulator acc, twice;
  for (const Frame& f : frames) {
    acc.addFrame(f.pred, f.gt, f.pose);
    twice.addFrame(f.pred, f.gt, f.pose);
    twice.addFrame(f.pred, f.gt, f.pose);
  }
  acc.merge(acc);
  EXPECT_EQ(acc.frameCount(), 20);
  EXPECT_LE(compareResults(acc.result(), twice.result()), 1e-14);
}

TEST(DepthMetrics, EmptyAccumulatorIsAllUndefined) {
  const pad::DepthMetricsResult r = pad::DepthMetricsAccumulator().result();
  EXPECT_TRUE(std::isnan(r.overall.pooled.abs_rel));
  EXPECT_TRUE(std::isnan(r.overall.per_image_mean.delta1));
  EXPECT_TRUE(std::isnan(r.overall.coverage));
  EXPECT_EQ(r.overall.frames_used, 0);
  EXPECT_TRUE(r.pitch_bins.empty());
  const nlohmann::json j = r.toJson();
  EXPECT_TRUE(j["pooled"]["abs_rel"].is_null());
  EXPECT_TRUE(j["coverage"].is_null());
  EXPECT_TRUE(j["breakdown"]["pitch"].is_array());
  EXPECT_TRUE(j["breakdown"]["pitch"].empty());
}

TEST(DepthMetrics, JsonHasLabelledKeys) {
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(handPred(), handGt(), pose(92, -2, 1.52));
  acc.addFrame(image(1, 1, {1.f}), image(1, 1, {kNaNf}), pose(92, -2, 1.52));
  const nlohmann::json j = acc.result().toJson();
  for (const char* key : {"pooled", "per_image_mean", "coverage", "valid_pixels", "covered_pixels",
                          "frames_used", "frames_skipped", "frames_without_coverage",
                          "frames_in_per_image_mean", "breakdown", "depth_range_m", "headline"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"abs_rel", "sq_rel", "rmse", "rms_log", "delta1", "delta2", "delta3"}) {
    EXPECT_TRUE(j["pooled"].contains(key)) << key;
    EXPECT_TRUE(j["per_image_mean"].contains(key)) << key;
  }
  EXPECT_EQ(j["headline"], "pooled");
  EXPECT_DOUBLE_EQ(j["pooled"]["abs_rel"].get<double>(), 0.1375);
  EXPECT_DOUBLE_EQ(j["pooled"]["rmse"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(j["coverage"].get<double>(), 1.0);
  EXPECT_EQ(j["frames_used"], 1);
  EXPECT_EQ(j["frames_skipped"], 1);
  EXPECT_EQ(j["depth_range_m"], nlohmann::json({1.0, 10.0}));
  EXPECT_EQ(j["breakdown"]["binned_by"], "true pose");

  const nlohmann::json& pitch = j["breakdown"]["pitch"];
  ASSERT_EQ(pitch.size(), 1u);
  EXPECT_EQ(pitch[0]["bin"], 9);
  EXPECT_EQ(pitch[0]["label"], "[90, 100) deg");
  EXPECT_DOUBLE_EQ(pitch[0]["lower"].get<double>(), 90.0);
  EXPECT_DOUBLE_EQ(pitch[0]["upper"].get<double>(), 100.0);
  EXPECT_EQ(pitch[0]["unit"], "deg");
  EXPECT_EQ(pitch[0]["frames_used"], 1);
  EXPECT_EQ(pitch[0]["frames_skipped"], 1);
  EXPECT_DOUBLE_EQ(pitch[0]["pooled"]["abs_rel"].get<double>(), 0.1375);
  EXPECT_DOUBLE_EQ(pitch[0]["per_image_mean"]["delta1"].get<double>(), 0.5);
  EXPECT_EQ(j["breakdown"]["roll"][0]["label"], "[-5, 0) deg");
  EXPECT_EQ(j["breakdown"]["height"][0]["label"], "[1.5, 1.6) m");
  EXPECT_EQ(j["breakdown"]["height"][0]["unit"], "m");
  // It serialises (NaN would have to become null; none here) and parses back to the same.
  EXPECT_EQ(nlohmann::json::parse(j.dump()), j);
}

TEST(DepthMetrics, BadInputThrowsAndLeavesTheAccumulatorUnchanged) {
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(handPred(), handGt(), kUpright);
  const auto before = acc.result();

  const cv::Mat small(240, 320, CV_32FC1, cv::Scalar(2.0)), big(480, 640, CV_32FC1, cv::Scalar(2.0));
  try {
    acc.addFrame(small, big, kUpright);
    FAIL() << "size mismatch accepted";
  } catch (const pad::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("320x240"), std::string::npos) << msg;
    EXPECT_NE(msg.find("640x480"), std::string::npos) << msg;
    EXPECT_NE(msg.find("resize"), std::string::npos) << msg;
  }
  try {
    acc.addFrame(cv::Mat(2, 2, CV_64FC1, cv::Scalar(2.0)), handGt(), kUpright);
    FAIL() << "CV_64F prediction accepted";
  } catch (const pad::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("prediction"), std::string::npos) << msg;
    EXPECT_NE(msg.find("CV_32FC1"), std::string::npos) << msg;
  }
  EXPECT_THROW(acc.addFrame(handPred(), cv::Mat(2, 2, CV_16UC1, cv::Scalar(2000)), kUpright),
               pad::InputError);
  EXPECT_THROW(acc.addFrame(cv::Mat(2, 2, CV_32FC3), cv::Mat(2, 2, CV_32FC3), kUpright),
               pad::InputError);
  EXPECT_THROW(acc.addFrame(cv::Mat(), cv::Mat(), kUpright), pad::InputError);
  EXPECT_THROW(acc.addFrame(handPred(), cv::Mat(), kUpright), pad::InputError);
  for (int field = 0; field < 3; ++field) {
    pad::CameraPose bad = kUpright;
    (field == 0 ? bad.pitch : field == 1 ? bad.roll : bad.height) =
        std::numeric_limits<double>::quiet_NaN();
    try {
      acc.addFrame(handPred(), handGt(), bad);
      FAIL() << "non-finite pose accepted";
    } catch (const pad::InputError& e) {
      const char* name = field == 0 ? "pitch" : field == 1 ? "roll" : "height";
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  pad::CameraPose inf_height = kUpright;
  inf_height.height = std::numeric_limits<double>::infinity();
  EXPECT_THROW(acc.addFrame(handPred(), handGt(), inf_height), pad::InputError);

  EXPECT_EQ(acc.frameCount(), 1);
  EXPECT_EQ(compareResults(acc.result(), before), 0.0);
}

TEST(DepthMetrics, NonContinuousRoiImagesWork) {
  // A view into a larger image (row stride != width) gives the same numbers as the compact copy.
  cv::Mat g(4, 5, CV_32FC1, cv::Scalar(kNaNf)), d(4, 5, CV_32FC1, cv::Scalar(7.f));
  handGt().copyTo(g(cv::Rect(1, 1, 2, 2)));
  handPred().copyTo(d(cv::Rect(1, 1, 2, 2)));
  pad::DepthMetricsAccumulator acc;
  acc.addFrame(d(cv::Rect(1, 1, 2, 2)), g(cv::Rect(1, 1, 2, 2)), kUpright);
  expectHandMetrics(acc.result().overall.pooled);
}
