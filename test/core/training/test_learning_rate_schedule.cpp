// Learning-rate schedules: hand values of each kind, warm-up, and the error paths.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/training/learning_rate_schedule.h"

namespace pad = pose_aware_depth;

TEST(LrSchedule, ConstantIsOneEverywhere) {
  pad::LrSchedule s;
  EXPECT_TRUE(s.isConstant());
  for (std::int64_t k : {0, 1, 100, 100000}) EXPECT_EQ(s.factor(k), 1.0);
  s.warmup_steps = 4;
  EXPECT_FALSE(s.isConstant());
  EXPECT_DOUBLE_EQ(s.factor(0), 0.25);
  EXPECT_DOUBLE_EQ(s.factor(3), 1.0);
  EXPECT_DOUBLE_EQ(s.factor(50), 1.0);
  EXPECT_EQ(s.toJson().dump(), R"({"kind":"constant","warmup_steps":4})");
}

TEST(LrSchedule, CosineHandValues) {
  pad::LrSchedule s;
  s.kind = pad::LrScheduleKind::kCosine;
  s.min_factor = 0.1;
  s = s.resolved(1000);  // horizon from the planned steps
  EXPECT_EQ(s.total_steps, 1000);
  s.check();
  EXPECT_DOUBLE_EQ(s.factor(0), 1.0);
  EXPECT_NEAR(s.factor(500), 0.1 + 0.9 * 0.5, 1e-15);           // cos(pi / 2) = 0
  EXPECT_NEAR(s.factor(250), 0.1 + 0.9 * 0.5 * (1 + std::sqrt(0.5)), 1e-15);
  EXPECT_DOUBLE_EQ(s.factor(1000), 0.1);
  EXPECT_DOUBLE_EQ(s.factor(5000), 0.1);
  for (std::int64_t k = 1; k < 1000; ++k) EXPECT_LE(s.factor(k), s.factor(k - 1));  // monotone
  // With warm-up the decay starts after it.
  s.warmup_steps = 100;
  EXPECT_DOUBLE_EQ(s.factor(49), 0.5);
  EXPECT_DOUBLE_EQ(s.factor(100), 1.0);
  EXPECT_NEAR(s.factor(550), 0.55, 1e-15);
  // An explicit horizon is kept by resolved().
  EXPECT_EQ(s.resolved(77).total_steps, 1000);
}

TEST(LrSchedule, StepHandValues) {
  pad::LrSchedule s;
  s.kind = pad::LrScheduleKind::kStep;
  s.step_every = 300;
  s.gamma = 0.5;
  s.check();
  EXPECT_EQ(s.factor(0), 1.0);
  EXPECT_EQ(s.factor(299), 1.0);
  EXPECT_EQ(s.factor(300), 0.5);
  EXPECT_EQ(s.factor(899), 0.25);
  EXPECT_EQ(s.factor(900), 0.125);
  EXPECT_EQ(s.toJson()["step_every"], 300);
}

TEST(LrSchedule, Errors) {
  auto message = [](const pad::LrSchedule& s) {
    try {
      s.check();
    } catch (const pad::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  pad::LrSchedule c;
  c.kind = pad::LrScheduleKind::kCosine;
  c.warmup_steps = 10;
  c.total_steps = 10;
  EXPECT_NE(message(c).find("must exceed the warm-up"), std::string::npos);
  c.total_steps = 20;
  c.min_factor = 1.5;
  EXPECT_NE(message(c).find("final factor"), std::string::npos);
  pad::LrSchedule st;
  st.kind = pad::LrScheduleKind::kStep;
  EXPECT_NE(message(st).find("--lr-step-every"), std::string::npos);
  st.step_every = 5;
  st.gamma = 0;
  EXPECT_NE(message(st).find("gamma"), std::string::npos);
  pad::LrSchedule w;
  w.warmup_steps = -1;
  EXPECT_NE(message(w).find("warm-up"), std::string::npos);
  EXPECT_EQ(pad::parseLrScheduleKind("cosine"), pad::LrScheduleKind::kCosine);
  EXPECT_THROW(pad::parseLrScheduleKind("linear"), pad::InputError);
}
