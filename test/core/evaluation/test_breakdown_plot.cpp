// The pose-breakdown figure (breakdown_plot.h): it is written, has the requested size, shows bars,
// series colours and text where they belong, and rejects bad input with messages naming the field.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../../common/scratch_dir.h"
#include "pose_aware_depth/core/evaluation/breakdown_plot.h"
#include "pose_aware_depth/core/evaluation/depth_metrics.h"
#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

BreakdownPlotData pitchFixture() {
  BreakdownPlotData d;
  d.title = "AbsRel per pitch bin";
  d.x_label = "camera pitch (deg)";
  d.y_label = "AbsRel";
  BreakdownSeries a{"model_a.pt", {}}, b{"model_b.pt", {}};
  for (int bin = 5; bin < 14; ++bin) {
    d.bin_labels.push_back("[" + std::to_string(bin * 10) + ", " + std::to_string(bin * 10 + 10) + ")");
    d.counts.push_back(100.0 * std::exp(-0.5 * (bin - 9) * (bin - 9)));
    a.values.push_back(0.10 + 0.02 * std::abs(bin - 9));
    b.values.push_back(bin == 6 ? kNaN : 0.08 + 0.01 * std::abs(bin - 9));
  }
  d.series = {a, b};
  return d;
}

std::string tempPath(const std::string& name) {
  static const fs::path dir = test_scratch::scratchDir("plot_test");
  return (dir / name).string();
}

// Pixels within `tol` of a BGR colour.
int countColour(const cv::Mat& img, const cv::Scalar& bgr, int tol) {
  cv::Mat mask;
  cv::inRange(img, bgr - cv::Scalar::all(tol), bgr + cv::Scalar::all(tol), mask);
  return cv::countNonZero(mask);
}

// The series palette's first two colours and the bar fill (see breakdown_plot.cpp).
const cv::Scalar kFirstSeries(178, 114, 0);
const cv::Scalar kSecondSeries(0, 94, 213);
const cv::Scalar kBarFill(205, 205, 205);

TEST(BreakdownPlot, WritesPngOfRequestedSizeWithBarsSeriesAndText) {
  const std::string path = tempPath("pitch.png");
  fs::remove(path);
  writeBreakdownPlot(path, pitchFixture());
  ASSERT_TRUE(fs::exists(path));
  // A 1000x600 figure with text and antialiased lines compresses to tens of kB; an empty white
  // image compresses to a few kB. Measured: 88 kB; bound 10 kB.
  EXPECT_GT(fs::file_size(path), 10000u);
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  std::cout << "measured: " << fs::file_size(path) << " bytes, bar pixels " << countColour(img, kBarFill, 2)
            << ", series pixels " << countColour(img, kFirstSeries, 10) << " / " << countColour(img, kSecondSeries, 10)
            << "\n";
  EXPECT_EQ(img.cols, 1000);
  EXPECT_EQ(img.rows, 600);
  // Bars: 9 bins with counts down to 100 * e^-8 ~ 0.03 frames (too thin to see), the tallest filling
  // most of the plot height. Measured 66k bar pixels; bound 20k.
  EXPECT_GT(countColour(img, kBarFill, 2), 20000);
  // Both series drawn (lines, markers, legend swatches): measured 2.3k and 1.9k pixels; bound 1k.
  EXPECT_GT(countColour(img, kFirstSeries, 10), 1000);
  EXPECT_GT(countColour(img, kSecondSeries, 10), 1000);
  // Text (dark pixels) in the title band, under the x axis (bin labels) and left of the plot (ticks).
  cv::Mat dark;
  cv::inRange(img, cv::Scalar::all(0), cv::Scalar::all(60), dark);
  EXPECT_GT(cv::countNonZero(dark(cv::Rect(0, 0, 1000, 40))), 100) << "title";
  EXPECT_GT(cv::countNonZero(dark(cv::Rect(60, 480, 880, 120))), 300) << "bin labels and x label";
  EXPECT_GT(cv::countNonZero(dark(cv::Rect(0, 80, 60, 380))), 100) << "y ticks and label";
  EXPECT_GT(cv::countNonZero(dark(cv::Rect(940, 80, 60, 380))), 100) << "count ticks and label";
}

TEST(BreakdownPlot, HigherSeriesIsDrawnHigher) {
  // Series a is above b in every bin: a's pixels must lie above b's on average (image rows grow down).
  const cv::Mat img = renderBreakdownPlot(pitchFixture());
  auto meanRow = [&](const cv::Scalar& c) {
    cv::Mat mask;
    cv::inRange(img, c - cv::Scalar::all(10), c + cv::Scalar::all(10), mask);
    // Leave out the legend band at the top.
    mask(cv::Rect(0, 0, img.cols, 70)).setTo(0);
    const cv::Moments m = cv::moments(mask, true);
    return m.m01 / m.m00;
  };
  EXPECT_LT(meanRow(kFirstSeries), meanRow(kSecondSeries) - 20);
}

TEST(BreakdownPlot, ManyBinsAndLargeSizeAndNoSeries) {
  BreakdownPlotData d;
  d.title = "roll histogram";
  d.x_label = "camera roll (deg)";
  d.y_label = "RMSE (m)";
  BreakdownSeries s{"m", {}};
  for (int b = -36; b < 36; ++b) {
    d.bin_labels.push_back("[" + std::to_string(b * 5) + ", " + std::to_string(b * 5 + 5) + ")");
    d.counts.push_back(b * b);
    s.values.push_back(b % 7 == 0 ? kNaN : 0.5 + 0.01 * b);
  }
  d.series = {s};
  const cv::Mat big = renderBreakdownPlot(d, {2000, 1200});
  EXPECT_EQ(big.size(), cv::Size(2000, 1200));
  EXPECT_GT(countColour(big, kFirstSeries, 10), 2000);
  // Histogram only (zero series) is allowed, e.g. a test set's pose distribution.
  d.series.clear();
  const cv::Mat bars = renderBreakdownPlot(d);
  EXPECT_EQ(countColour(bars, kFirstSeries, 10), 0);
  EXPECT_GT(countColour(bars, kBarFill, 2), 5000);
  // The smallest allowed size still renders.
  EXPECT_EQ(renderBreakdownPlot(pitchFixture(), {400, 300}).size(), cv::Size(400, 300));
}

TEST(BreakdownPlot, AllNaNSeriesAndZeroCountsRender) {
  BreakdownPlotData d = pitchFixture();
  for (double& v : d.series[0].values) v = kNaN;
  for (double& c : d.counts) c = 0;
  const cv::Mat img = renderBreakdownPlot(d);
  EXPECT_EQ(countColour(img, kBarFill, 2) < 2000, true);  // only the legend swatch
}

template <typename F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BreakdownPlot, BadInputErrorsNameTheProblem) {
  BreakdownPlotData d = pitchFixture();
  d.bin_labels.clear();
  d.counts.clear();
  d.series.clear();
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d); }).find("no bins"), std::string::npos);

  d = pitchFixture();
  d.counts.pop_back();
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d); }).find("8 counts for 9 bins"), std::string::npos);

  d = pitchFixture();
  d.counts[2] = -1;
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d); }).find("count of bin '[70, 80)'"), std::string::npos);
  d.counts[2] = kNaN;
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d); }).find("finite and >= 0"), std::string::npos);

  d = pitchFixture();
  d.series[1].values.push_back(0.1);
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d); }).find("series 'model_b.pt' has 10 values for 9 bins"),
            std::string::npos);

  d = pitchFixture();
  d.series[0].values[3] = std::numeric_limits<double>::infinity();
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d); }).find("use NaN"), std::string::npos);

  d = pitchFixture();
  d.series.resize(kMaxBreakdownSeries + 1, d.series[0]);
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d); }).find("at most 8"), std::string::npos);

  d = pitchFixture();
  EXPECT_NE(errorOf([&] { renderBreakdownPlot(d, {300, 300}); }).find("too small"), std::string::npos);

  EXPECT_NE(errorOf([&] { writeBreakdownPlot(tempPath("plot.jpg"), d); }).find("must end in .png"),
            std::string::npos);
  const std::string missing_dir = tempPath("no_such_folder/plot.png");
  const std::string msg = errorOf([&] { writeBreakdownPlot(missing_dir, d); });
  EXPECT_NE(msg.find(missing_dir), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot be written"), std::string::npos) << msg;
}

// breakdownPlotData() from metrics results: union of bins, counts from the first result, NaN gaps.
TEST(BreakdownPlot, DataFromMetricsResults) {
  const double deg = M_PI / 180.0;
  cv::Mat gt(4, 4, CV_32FC1, cv::Scalar(2.0f));
  cv::Mat pred_a(4, 4, CV_32FC1, cv::Scalar(2.2f));  // AbsRel 0.1
  cv::Mat pred_b(4, 4, CV_32FC1, cv::Scalar(2.4f));  // AbsRel 0.2
  DepthMetricsAccumulator a, b;
  CameraPose p85{85 * deg, 0, 1.5}, p95{95 * deg, 0, 1.5}, p125{125 * deg, 0, 1.5};
  a.addFrame(pred_a, gt, p85);
  a.addFrame(pred_a, gt, p95);
  a.addFrame(pred_a, gt, p95);
  b.addFrame(pred_b, gt, p95);
  b.addFrame(pred_b, gt, p125);
  const DepthMetricsResult ra = a.result(), rb = b.result();
  const BreakdownPlotData d =
      breakdownPlotData(PoseAxis::kPitch, BreakdownMetric::kAbsRel, {"a", "b"}, {&ra, &rb});
  // Bins 8..12 contiguously (10 and 11 empty).
  ASSERT_EQ(d.bin_labels.size(), 5u);
  EXPECT_EQ(d.bin_labels[0], "[80, 90)");
  EXPECT_EQ(d.bin_labels[2], "[100, 110)");
  EXPECT_EQ(d.bin_labels[4], "[120, 130)");
  EXPECT_EQ(d.counts, (std::vector<double>{1, 2, 0, 0, 0}));
  ASSERT_EQ(d.series.size(), 2u);
  EXPECT_NEAR(d.series[0].values[0], 0.1, 1e-6);  // float inputs: 2.2f / 2 is 0.1 to ~5e-8
  EXPECT_NEAR(d.series[0].values[1], 0.1, 1e-6);
  for (int i : {2, 3, 4}) EXPECT_TRUE(std::isnan(d.series[0].values[i])) << i;
  EXPECT_TRUE(std::isnan(d.series[1].values[0]));
  EXPECT_NEAR(d.series[1].values[1], 0.2, 1e-6);
  EXPECT_TRUE(std::isnan(d.series[1].values[2]));
  EXPECT_NEAR(d.series[1].values[4], 0.2, 1e-6);
  EXPECT_EQ(d.y_label, "AbsRel");
  EXPECT_NE(d.x_label.find("pitch (deg)"), std::string::npos);
  EXPECT_EQ(renderBreakdownPlot(d).cols, 1000);

  const BreakdownPlotData h = breakdownPlotData(PoseAxis::kHeight, BreakdownMetric::kRmse, {"a"}, {&ra});
  ASSERT_EQ(h.bin_labels.size(), 1u);
  EXPECT_EQ(h.bin_labels[0], "[1.5, 1.6)");
  EXPECT_NEAR(h.series[0].values[0], 0.2, 1e-6);
  EXPECT_EQ(h.y_label, "RMSE (m)");

  EXPECT_NE(errorOf([&] { breakdownPlotData(PoseAxis::kPitch, BreakdownMetric::kAbsRel, {"a"}, {&ra, &rb}); })
                .find("1 names for 2 results"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { breakdownPlotData(PoseAxis::kPitch, BreakdownMetric::kAbsRel, {}, {}); }).find("no evaluation"),
            std::string::npos);
  EXPECT_EQ(parseBreakdownMetric("rmse"), BreakdownMetric::kRmse);
  EXPECT_NE(errorOf([] { parseBreakdownMetric("mae"); }).find("abs_rel"), std::string::npos);
}

}  // namespace
}  // namespace pose_aware_depth
