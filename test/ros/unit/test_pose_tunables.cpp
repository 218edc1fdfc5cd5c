// FramePipeline::setPoseTunables, the path of the nodelet's dynamic_reconfigure pose parameters:
// values take effect from the next frame, bad values are refused by name and change nothing, and
// updates from another thread while frames run never give a frame half of an update.
#include <atomic>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "ros_test_support.h"

namespace pose_aware_depth {
namespace {

using test::kDeg;

FramePipelineConfig fixedConfig() {
  FramePipelineConfig c;
  c.model_path = test::modelPath("tiny_cpp.pt");
  c.pose.source = PoseSourceKind::kFixed;
  c.pose.height_source = HeightSourceKind::kFixed;
  c.pose.fixed.pitch = 90.0 * kDeg;
  c.pose.fixed.roll = 0.0;
  c.pose.fixed.height = 1.5;
  return c;
}

class PoseTunablesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { camera_ = new test::SyntheticCamera("interiornet", false, 64, 48, 5.0); }
  static void TearDownTestSuite() {
    delete camera_;
    camera_ = nullptr;
  }
  FrameInput input(int i) const {
    FrameInput in;
    in.rgb = frame_.rgb;
    in.intrinsics = camera_->intrinsics();
    in.stamp = ros::Time(1000.0 + 0.1 * i);
    in.frame_id = test::kOptical;
    return in;
  }
  static test::SyntheticCamera* camera_;
  test::SyntheticFrame frame_ = camera_->frame(1.0);
};
test::SyntheticCamera* PoseTunablesTest::camera_ = nullptr;

PoseTunables tunables(double pitch_deg, double roll_deg, double height_m) {
  PoseTunables t;
  t.fixed.pitch = pitch_deg * kDeg;
  t.fixed.roll = roll_deg * kDeg;
  t.fixed.height = height_m;
  t.on_stale = StalePolicy::kFixed;
  t.max_pose_age_s = 0.5;
  return t;
}

TEST_F(PoseTunablesTest, TakeEffectFromTheNextFrame) {
  FramePipeline pipe(fixedConfig());
  FrameResult r = pipe.process(input(0), nullptr, false);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_DOUBLE_EQ(r.prior.pitch, 90.0 * kDeg);
  EXPECT_DOUBLE_EQ(r.prior.height, 1.5);

  pipe.setPoseTunables(tunables(60.0, 5.0, 1.1));
  const PoseTunables now = pipe.poseTunables();  // pending counts as in use
  EXPECT_DOUBLE_EQ(now.fixed.pitch, 60.0 * kDeg);
  EXPECT_EQ(now.on_stale, StalePolicy::kFixed);
  r = pipe.process(input(1), nullptr, false);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_DOUBLE_EQ(r.prior.pitch, 60.0 * kDeg);
  EXPECT_DOUBLE_EQ(r.prior.roll, 5.0 * kDeg);
  EXPECT_DOUBLE_EQ(r.prior.height, 1.1);
  EXPECT_EQ(pipe.config().pose.on_stale, StalePolicy::kFixed);
  EXPECT_DOUBLE_EQ(pipe.config().pose.max_pose_age_s, 0.5);
  EXPECT_DOUBLE_EQ(pipe.poseTunables().fixed.height, 1.1);
}

TEST_F(PoseTunablesTest, BadValuesAreRefusedByNameAndChangeNothing) {
  FramePipeline pipe(fixedConfig());
  auto refused = [&](const PoseTunables& t, const std::string& name) {
    try {
      pipe.setPoseTunables(t);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      return true;
    }
    return false;
  };
  EXPECT_TRUE(refused(tunables(200.0, 0.0, 1.5), "fixed_pitch_deg"));
  EXPECT_TRUE(refused(tunables(-1.0, 0.0, 1.5), "fixed_pitch_deg"));
  EXPECT_TRUE(refused(tunables(90.0, 190.0, 1.5), "fixed_roll_deg"));
  EXPECT_TRUE(refused(tunables(90.0, 0.0, std::nan("")), "fixed_height_m"));
  PoseTunables age = tunables(90.0, 0.0, 1.5);
  age.max_pose_age_s = 0.0;
  EXPECT_TRUE(refused(age, "max_pose_age"));
  const FrameResult r = pipe.process(input(0), nullptr, false);
  ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
  EXPECT_DOUBLE_EQ(r.prior.pitch, 90.0 * kDeg);
  EXPECT_DOUBLE_EQ(r.prior.height, 1.5);
  EXPECT_EQ(pipe.config().pose.on_stale, StalePolicy::kSkip);
}

// One thread flips between two complete updates while frames run: every frame's prior is one of
// them as a whole (pitch and height never from different updates), and both are seen.
TEST_F(PoseTunablesTest, UpdatesFromAnotherThreadNeverMixInOneFrame) {
  FramePipeline pipe(fixedConfig());
  std::atomic<bool> stop{false};
  std::thread flipper([&] {
    for (int i = 0; !stop; ++i) {
      pipe.setPoseTunables(i % 2 ? tunables(60.0, 5.0, 1.0) : tunables(100.0, -5.0, 2.0));
      std::this_thread::yield();
    }
  });
  int a = 0, b = 0, other = 0;
  for (int i = 0; i < 40 || (a == 0 || b == 0); ++i) {
    const FrameResult r = pipe.process(input(i), nullptr, false);
    ASSERT_EQ(r.outcome, FrameOutcome::kDepth);
    if (r.prior.pitch == 60.0 * kDeg && r.prior.roll == 5.0 * kDeg && r.prior.height == 1.0) ++a;
    else if (r.prior.pitch == 100.0 * kDeg && r.prior.roll == -5.0 * kDeg && r.prior.height == 2.0) ++b;
    else if (!(r.prior.pitch == 90.0 * kDeg && r.prior.height == 1.5 && a + b == 0)) ++other;  // initial pose: only before the first update
    if (i > 2000) break;
  }
  stop = true;
  flipper.join();
  EXPECT_EQ(other, 0);
  EXPECT_GT(a, 0);
  EXPECT_GT(b, 0);
}

}  // namespace
}  // namespace pose_aware_depth
