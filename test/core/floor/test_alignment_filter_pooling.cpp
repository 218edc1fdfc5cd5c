// The alignment over time with median pooling (alignment_filter.h): steady on a static camera, blind
// to a minority of outlier frames that move the low-pass, a step followed once it holds half the
// window; and the guard of the metric models' floor scale (floor_scale_guard.h).
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/alignment_filter.h"
#include "pose_aware_depth/core/floor/floor_scale_guard.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;
using pad::test_support::gauss;

TEST(AlignmentFilter, MedianPoolingIgnoresOutliersAndFollowsSteps) {
  std::mt19937_64 rng(12);
  pad::AlignmentFilter median(1.0, 5.0, pad::AlignmentPooling::kMedian), lowpass(1.0);
  const double dt = 0.1;  // 10 Hz, window 3 s = 30 fits
  double t = 0;
  double worst_median = 0, worst_lowpass = 0;
  for (int i = 0; i < 100; ++i, t += dt) {
    // 3 % scatter, and every 10th frame an outlier (a wall taken for the floor: scale x 2.5).
    const double fit = (i % 10 == 9 ? 2.5 : 1.0) * 2.0 * std::exp(0.03 * gauss(rng));
    const double m = median.update({fit, 0.1}, t, 1000).scale;
    const double l = lowpass.update({fit, 0.1}, t).scale;
    if (i >= 30) {
      worst_median = std::max(worst_median, std::abs(std::log(m / 2.0)));
      worst_lowpass = std::max(worst_lowpass, std::abs(std::log(l / 2.0)));
    }
  }
  // Measured (seed 12): median pooling stays within 0.9 % of the true scale, the low-pass strays up
  // to 14 % after an outlier. Bounds 2 % and 8 %.
  EXPECT_LT(worst_median, 0.02);
  EXPECT_GT(worst_lowpass, 0.08);
  EXPECT_NEAR(median.current().shift, 0.1, 1e-12);
  // A step (x 1.3): not followed while it holds less than half the window's weight, then followed.
  const double before = median.current().scale;
  for (int i = 0; i < 10; ++i, t += dt) median.update({2.6, 0.1}, t, 1000);
  // 10 of 30 fits: measured 3.6 % (the median moves to the window's upper old fits), bound 6 %.
  EXPECT_NEAR(median.current().scale, before, 0.06 * before);
  for (int i = 0; i < 10; ++i, t += dt) median.update({2.6, 0.1}, t, 1000);
  EXPECT_NEAR(median.current().scale, 2.6, 1e-9);  // 20 of 30
  // Weights: one fit with more evidence than the rest together decides.
  pad::AlignmentFilter w(1.0, 5.0, pad::AlignmentPooling::kMedian);
  w.update({1.0, 0.0}, 0.0, 10);
  w.update({1.0, 0.0}, 0.1, 10);
  EXPECT_DOUBLE_EQ(w.update({3.0, 0.0}, 0.2, 100).scale, 3.0);
  // Time going back resets; no smoothing passes fits through; names round-trip.
  EXPECT_DOUBLE_EQ(w.update({5.0, 0.0}, 0.0, 1).scale, 5.0);
  pad::AlignmentFilter none(0.0, 5.0, pad::AlignmentPooling::kMedian);
  none.update({1.0, 0.0}, 0.0);
  EXPECT_DOUBLE_EQ(none.update({3.0, 0.0}, 0.1).scale, 3.0);
  EXPECT_THROW(none.update({1.0, 0.0}, 0.2, 0.0), pad::InputError);
  EXPECT_EQ(pad::parseAlignmentPooling(pad::alignmentPoolingName(pad::AlignmentPooling::kMedian)),
            pad::AlignmentPooling::kMedian);
  EXPECT_THROW(pad::parseAlignmentPooling("mean"), pad::InputError);
}

TEST(FloorScaleGuard, AppliesOnlyStrongFitsAndSaysWhy) {
  pad::FloorAlignmentResult fit;
  fit.ok = true;
  fit.support = 2000;
  fit.residual_rel = 0.03;
  fit.alignment.scale = 1.3;
  const int pixels = 160 * 120;  // 5 % = 960
  pad::FloorScaleDecision d = pad::decideFloorScale(fit, pixels);
  EXPECT_TRUE(d.applied);
  EXPECT_DOUBLE_EQ(d.alignment.scale, 1.3);
  EXPECT_TRUE(d.reason.empty());
  fit.support = 900;
  d = pad::decideFloorScale(fit, pixels);
  EXPECT_FALSE(d.applied);
  EXPECT_EQ(d.verdict, pad::FloorScaleVerdict::kWeakSupport);
  EXPECT_DOUBLE_EQ(d.alignment.scale, 1.0);  // the model's own scale
  EXPECT_NE(d.reason.find("model's own scale"), std::string::npos) << d.reason;
  fit.support = 2000;
  fit.residual_rel = 0.07;
  EXPECT_EQ(pad::decideFloorScale(fit, pixels).verdict, pad::FloorScaleVerdict::kResidual);
  fit.residual_rel = 0.03;
  fit.alignment.scale = 2.2;
  d = pad::decideFloorScale(fit, pixels);
  EXPECT_EQ(d.verdict, pad::FloorScaleVerdict::kOutOfRange);
  EXPECT_NE(d.reason.find("[0.5, 2]"), std::string::npos) << d.reason;
  fit.alignment.scale = 0.45;
  EXPECT_EQ(pad::decideFloorScale(fit, pixels).verdict, pad::FloorScaleVerdict::kOutOfRange);
  fit.ok = false;
  fit.reason = "only 3 pixels support a floor plane";
  d = pad::decideFloorScale(fit, pixels);
  EXPECT_EQ(d.verdict, pad::FloorScaleVerdict::kFitRefused);
  EXPECT_NE(d.reason.find("only 3 pixels"), std::string::npos) << d.reason;
  EXPECT_STREQ(pad::floorScaleVerdictName(pad::FloorScaleVerdict::kWeakSupport), "weak_support");
  pad::FloorScaleGuard bad;
  bad.min_scale = 2.0;
  bad.max_scale = 1.0;
  EXPECT_THROW(pad::decideFloorScale(fit, pixels, bad), pad::InputError);
  bad = pad::FloorScaleGuard{};
  bad.min_support_fraction = 1.5;
  EXPECT_THROW(pad::decideFloorScale(fit, pixels, bad), pad::InputError);
  // The user's knob (nodelet floor_scale_min_support, --floor-scale-min-support): [0, 1], named when wrong.
  EXPECT_NO_THROW(pad::validateFloorScaleMinSupport(0.0, "floor_scale_min_support"));
  EXPECT_NO_THROW(pad::validateFloorScaleMinSupport(1.0, "floor_scale_min_support"));
  for (const double v : {-0.01, 1.01, std::numeric_limits<double>::quiet_NaN()}) {
    try {
      pad::validateFloorScaleMinSupport(v, "--floor-scale-min-support");
      ADD_FAILURE() << v << " accepted";
    } catch (const pad::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--floor-scale-min-support"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("[0, 1]"), std::string::npos) << e.what();
    }
  }
}
