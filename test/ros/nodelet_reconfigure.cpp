// rostest: dynamic_reconfigure of a running DepthNodelet (pose_source fixed) through its
// set_parameters service, as rqt_reconfigure calls it:
// - fixed_pitch_deg / fixed_roll_deg / fixed_height_m reach pose_prior: every prior before the first
//   changed one has the old pose, every one after it the new pose (no frame mixes the two);
// - a bad on_stale_pose is refused: the service answers with the value in use, a warning names it;
// - max_output_rate bounds the depth count: frames whose processing starts at least 1 / rate apart,
//   so over a publishing span of T s at most (T + 1 / rate) * rate + 1 depths; unlimited gives more.
// Counters and orderings only; the one wall-time figure is the span the test itself measured.
#include <chrono>
#include <cmath>

#include <dynamic_reconfigure/Reconfigure.h>
#include <gtest/gtest.h>

#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;
const char* const kNs = "/camera";
const char* const kNode = "camera/pose_aware_depth";
const char* const kService = "/camera/pose_aware_depth/set_parameters";

struct Change {
  std::vector<std::pair<std::string, double>> doubles;
  std::vector<std::pair<std::string, std::string>> strs;
};

bool reconfigure(const Change& c, dynamic_reconfigure::Config* out) {
  dynamic_reconfigure::Reconfigure srv;
  for (const auto& d : c.doubles) {
    dynamic_reconfigure::DoubleParameter p;
    p.name = d.first;
    p.value = d.second;
    srv.request.config.doubles.push_back(p);
  }
  for (const auto& s : c.strs) {
    dynamic_reconfigure::StrParameter p;
    p.name = s.first;
    p.value = s.second;
    srv.request.config.strs.push_back(p);
  }
  if (!ros::service::call(kService, srv)) return false;
  *out = srv.response.config;
  return true;
}

double doubleIn(const dynamic_reconfigure::Config& c, const std::string& name) {
  for (const auto& d : c.doubles) {
    if (d.name == name) return d.value;
  }
  return std::nan("");
}
std::string strIn(const dynamic_reconfigure::Config& c, const std::string& name) {
  for (const auto& s : c.strs) {
    if (s.name == name) return s.value;
  }
  return "<missing>";
}

class NodeletReconfigure : public ::testing::Test {
 protected:
  NodeletReconfigure() : cam_("interiornet", false, 64, 48, 5.0), frame_(cam_.frame(1.0)) {}

  void SetUp() override {
    pub_.reset(new CameraStream(nh_, "/camera/color/image_raw", 50));
    out_.reset(new OutputCollector(nh_, kNs));
    ASSERT_TRUE(ros::service::waitForService(kService, ros::Duration(60.0))) << kService << " never advertised";
    ASSERT_TRUE(waitUntil([&] { return pub_->connected(); }, 20.0));
  }

  /// Publishes one frame with a new, increasing stamp; returns the stamp.
  ros::Time publishOne() {
    const ros::Time t = ros::Time(1000.0) + ros::Duration(0.05 * ++sent_) + ros::Duration(1000.0 * run_);
    pub_->publish(imageMsg(frame_.rgb, header(t)), infoMsg(cam_.intrinsics(), header(t)));
    return t;
  }
  /// Publishes at ~20 Hz until `pred` holds (checked after each frame) or `timeout_s` passed.
  bool publishUntil(const std::function<bool()>& pred, double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    ros::WallRate rate(20.0);
    while (std::chrono::steady_clock::now() < deadline && ros::ok()) {
      publishOne();
      rate.sleep();
      if (pred()) return true;
    }
    return pred();
  }

  ros::NodeHandle nh_;
  SyntheticCamera cam_;
  SyntheticFrame frame_;
  std::unique_ptr<CameraStream> pub_;
  std::unique_ptr<OutputCollector> out_;
  int sent_ = 0;
  static int run_;
};
int NodeletReconfigure::run_ = 0;

TEST_F(NodeletReconfigure, FixedPoseChangesReachPosePriorInOrder) {
  ++run_;
  auto priorCount = [&] { return out_->priors().size(); };
  ASSERT_TRUE(publishUntil([&] { return priorCount() >= 3; }, 30.0)) << "no pose_prior before the change";
  const PosePrior before = out_->priors().back();
  EXPECT_NEAR(before.pitch, 90.0 * kDeg, 1e-9);  // the launch's defaults (config/default.yaml)
  EXPECT_NEAR(before.roll, 0.0, 1e-9);
  EXPECT_NEAR(before.height, 1.5, 1e-9);

  dynamic_reconfigure::Config now;
  ASSERT_TRUE(reconfigure({{{"fixed_pitch_deg", 70.0}, {"fixed_roll_deg", -5.0}, {"fixed_height_m", 1.2}}, {}}, &now));
  EXPECT_DOUBLE_EQ(doubleIn(now, "fixed_pitch_deg"), 70.0);
  EXPECT_DOUBLE_EQ(doubleIn(now, "fixed_roll_deg"), -5.0);
  EXPECT_DOUBLE_EQ(doubleIn(now, "fixed_height_m"), 1.2);
  double pitch;
  ASSERT_TRUE(nh_.getParam("/camera/pose_aware_depth/fixed_pitch_deg", pitch));
  EXPECT_DOUBLE_EQ(pitch, 70.0);  // the server mirrors the value onto the parameter server

  auto changed = [&](const PosePrior& p) { return std::abs(p.pitch - 70.0 * kDeg) < 1e-9; };
  std::size_t first_new = 0;
  ASSERT_TRUE(publishUntil([&] {
    const auto pr = out_->priors();
    for (std::size_t i = 0; i < pr.size(); ++i) {
      if (changed(pr[i])) {
        first_new = i;
        return pr.size() >= i + 4;  // and three more after it
      }
    }
    return false;
  }, 30.0)) << "pose_prior never showed fixed_pitch_deg 70";
  const auto pr = out_->priors();
  for (std::size_t i = 0; i < pr.size(); ++i) {
    if (i < first_new) {
      EXPECT_NEAR(pr[i].pitch, 90.0 * kDeg, 1e-9) << "prior " << i;
      EXPECT_NEAR(pr[i].height, 1.5, 1e-9) << "prior " << i;
    } else {
      EXPECT_NEAR(pr[i].pitch, 70.0 * kDeg, 1e-9) << "prior " << i;
      EXPECT_NEAR(pr[i].roll, -5.0 * kDeg, 1e-9) << "prior " << i;
      EXPECT_NEAR(pr[i].height, 1.2, 1e-9) << "prior " << i;
    }
    if (i > 0) EXPECT_LT(pr[i - 1].header.stamp, pr[i].header.stamp);
  }
}

TEST_F(NodeletReconfigure, BadStalePolicyIsRefusedAndNamed) {
  ++run_;
  RosoutWatcher rosout(nh_);
  dynamic_reconfigure::Config now;
  // The nodelet logs every accepted change: once that line arrives here, /rosout is connected
  // (repeated, since the first lines may go before the subscription is).
  ASSERT_TRUE(waitUntil([&] {
    EXPECT_TRUE(reconfigure({{}, {{"on_stale_pose", "last"}}}, &now));
    return waitUntil([&] { return rosout.count({"on_stale_pose last"}) > 0; }, 1.0);
  }, 30.0)) << rosout.dump();
  EXPECT_EQ(strIn(now, "on_stale_pose"), "last");
  ASSERT_TRUE(reconfigure({{{"fixed_pitch_deg", 80.0}}, {{"on_stale_pose", "sometimes"}}}, &now));
  // Refused as a whole: the answer is what is in use.
  EXPECT_EQ(strIn(now, "on_stale_pose"), "last");
  EXPECT_NE(doubleIn(now, "fixed_pitch_deg"), 80.0);
  EXPECT_TRUE(waitUntil([&] { return rosout.count({"on_stale_pose 'sometimes'", "skip, last, fixed"}, rosgraph_msgs::Log::WARN) > 0; }, 10.0))
      << rosout.dump();
  // The nodelet keeps publishing with the pose in use.
  const std::size_t n = out_->priors().size();
  ASSERT_TRUE(publishUntil([&] { return out_->priors().size() >= n + 2; }, 30.0));
  EXPECT_NE(std::abs(out_->priors().back().pitch - 80.0 * kDeg) < 1e-9, true);
}

TEST_F(NodeletReconfigure, ObstacleBandAndColourRangeChangeAndBadBandIsRefused) {
  ++run_;
  dynamic_reconfigure::Config now;
  ASSERT_TRUE(reconfigure({{{"obstacle_min_height_m", 0.3}, {"obstacle_max_height_m", 1.2},
                            {"colorized_min_m", 0.5}, {"colorized_max_m", 4.0}}, {}}, &now));
  EXPECT_DOUBLE_EQ(doubleIn(now, "obstacle_min_height_m"), 0.3);
  EXPECT_DOUBLE_EQ(doubleIn(now, "obstacle_max_height_m"), 1.2);
  EXPECT_DOUBLE_EQ(doubleIn(now, "colorized_max_m"), 4.0);
  // A band whose lower end is not below its upper end: refused, the answer is what is in use.
  ASSERT_TRUE(reconfigure({{{"obstacle_min_height_m", 1.5}, {"obstacle_max_height_m", 1.0}}, {}}, &now));
  EXPECT_DOUBLE_EQ(doubleIn(now, "obstacle_min_height_m"), 0.3);
  EXPECT_DOUBLE_EQ(doubleIn(now, "obstacle_max_height_m"), 1.2);
  // Back to the defaults for the other tests.
  ASSERT_TRUE(reconfigure({{{"obstacle_min_height_m", 0.1}, {"obstacle_max_height_m", 1.8},
                            {"colorized_min_m", 1.0}, {"colorized_max_m", 6.0}}, {}}, &now));
  const std::size_t n = out_->priors().size();
  ASSERT_TRUE(publishUntil([&] { return out_->priors().size() >= n + 2; }, 30.0));
}

TEST_F(NodeletReconfigure, OutputRateLimitBoundsTheDepthCount) {
  ++run_;
  DiagnosticsWatcher diag(nh_);
  dynamic_reconfigure::Config now;
  // Counts the depths of the frames published in one window of kFrames at ~20 Hz.
  constexpr int kFrames = 40;
  auto window = [&](double* span_s) {
    const std::size_t before = out_->depthCount();
    const auto t0 = std::chrono::steady_clock::now();
    ros::WallRate rate(20.0);
    ros::Time last;
    for (int i = 0; i < kFrames; ++i) {
      last = publishOne();
      rate.sleep();
    }
    *span_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Settled: the newest frame is always processed in the end (drop test), rate limit or not.
    OutputCollector::Depth d;
    EXPECT_TRUE(waitUntil([&] { return out_->depthAt(last, &d) != nullptr; }, 10.0)) << "newest frame never published";
    return out_->depthCount() - before;
  };
  ASSERT_TRUE(reconfigure({{{"max_output_rate", 0.0}}, {}}, &now));
  double span_free = 0.0, span_limited = 0.0;
  const std::size_t free_count = window(&span_free);
  constexpr double kRate = 2.0;
  ASSERT_TRUE(reconfigure({{{"max_output_rate", kRate}}, {}}, &now));
  EXPECT_DOUBLE_EQ(doubleIn(now, "max_output_rate"), kRate);
  const std::size_t limited_count = window(&span_limited);
  RecordProperty("depths_unlimited", std::to_string(free_count));
  RecordProperty("depths_limited", std::to_string(limited_count));
  RecordProperty("span_limited_s", std::to_string(span_limited));
  // Starts >= 1 / rate apart, the last one up to 1 / rate after the window: (T + 1/rate) * rate + 1.
  EXPECT_LE(static_cast<double>(limited_count), (span_limited + 1.0 / kRate) * kRate + 1.0);
  EXPECT_GE(limited_count, 1u);
  EXPECT_GT(free_count, limited_count);
  const DiagStatus d = diag.next(kNode);
  EXPECT_DOUBLE_EQ(d.num("max_output_rate_hz"), kRate);
  EXPECT_GT(d.num("frames_dropped"), 0.0);  // the limit keeps the newest frame, the slot drops the rest
  ASSERT_TRUE(reconfigure({{{"max_output_rate", 0.0}}, {}}, &now));
  double span_again = 0.0;
  EXPECT_GT(window(&span_again), limited_count);  // and lifting it restores the rate
}

// min_confidence blanks depth/image pixels to NaN (never 0) and lifting it restores them; align and
// align_smoothing_s reach the pipeline (the diagnostics show them), a bad align is refused.
TEST_F(NodeletReconfigure, MinConfidenceAndAlignmentChange) {
  ++run_;
  DiagnosticsWatcher diag(nh_);
  auto nanCount = [](const sensor_msgs::ImageConstPtr& m, int* zeros) {
    const float* d = reinterpret_cast<const float*>(m->data.data());
    int n = 0;
    for (std::size_t i = 0; i < m->width * m->height; ++i) {
      n += std::isnan(d[i]) ? 1 : 0;
      *zeros += d[i] == 0.0f ? 1 : 0;
    }
    return n;
  };
  // The newest depth of a frame stamped at or after t (the slot may drop t itself for a newer one).
  auto depthSince = [&](const ros::Time& t, OutputCollector::Depth* out) {
    for (const auto& x : out_->depths()) {
      if (x.image->header.stamp >= t) *out = x;
    }
    return out->image && out->image->header.stamp >= t;
  };
  dynamic_reconfigure::Config now;
  ASSERT_TRUE(reconfigure({{{"min_confidence", 0.95}}, {}}, &now));
  EXPECT_DOUBLE_EQ(doubleIn(now, "min_confidence"), 0.95);
  // The first depth of a frame sent after the answer is blanked where confident less than 0.95.
  ros::Time t = publishOne();
  OutputCollector::Depth d;
  ASSERT_TRUE(publishUntil([&] { return depthSince(t, &d); }, 30.0));
  int zeros = 0;
  const int blanked = nanCount(d.image, &zeros);
  EXPECT_GT(blanked, 0) << "min_confidence 0.95 blanked nothing";
  EXPECT_LT(blanked, static_cast<int>(d.image->width * d.image->height));
  EXPECT_EQ(zeros, 0);
  const DiagStatus s = diag.next(kNode);
  EXPECT_DOUBLE_EQ(s.num("min_confidence"), 0.95);
  EXPECT_GT(s.num("confidence_blanked_px"), 0.0);

  ASSERT_TRUE(reconfigure({{{"min_confidence", 0.0}}, {}}, &now));
  t = publishOne();
  d = OutputCollector::Depth();
  ASSERT_TRUE(publishUntil([&] { return depthSince(t, &d); }, 30.0));
  zeros = 0;
  EXPECT_EQ(nanCount(d.image, &zeros), 0);  // same aspect as the model: every pixel valid again

  // align floor on this metric pose model (its prior is looked up anyway) with a new time constant.
  ASSERT_TRUE(reconfigure({{{"align_smoothing_s", 2.5}}, {{"align", "floor"}}}, &now));
  EXPECT_EQ(strIn(now, "align"), "floor");
  EXPECT_DOUBLE_EQ(doubleIn(now, "align_smoothing_s"), 2.5);
  ASSERT_TRUE(publishUntil([&] {
    const DiagStatus q = diag.get(kNode);
    return q.str("align") == "floor" && q.num("align_smoothing_s") == 2.5;
  }, 30.0)) << diag.get(kNode).message;
  // floor_scale (the guarded scale correction of a metric model): taken from the next frame on, and
  // the diagnostics give the guard's verdict.
  ASSERT_TRUE(reconfigure({{}, {{"align", "floor_scale"}}}, &now));
  EXPECT_EQ(strIn(now, "align"), "floor_scale");
  ASSERT_TRUE(publishUntil([&] {
    const DiagStatus q = diag.get(kNode);
    return q.str("align") == "floor_scale" && !q.str("align_floor_scale").empty();
  }, 30.0)) << diag.get(kNode).message;
  // The guard's share is live too (its effect on a frame: FramePipelineAlign.FloorScaleMinSupportSetsTheGuard);
  // outside [0, 1] the server clamps it.
  ASSERT_TRUE(reconfigure({{{"floor_scale_min_support", 0.5}}, {}}, &now));
  EXPECT_DOUBLE_EQ(doubleIn(now, "floor_scale_min_support"), 0.5);
  ASSERT_TRUE(publishUntil([&] { return diag.get(kNode).num("floor_scale_min_support") == 0.5; }, 30.0))
      << diag.get(kNode).num("floor_scale_min_support");
  ASSERT_TRUE(reconfigure({{{"floor_scale_min_support", 1.5}}, {}}, &now));
  EXPECT_DOUBLE_EQ(doubleIn(now, "floor_scale_min_support"), 1.0);
  ASSERT_TRUE(reconfigure({{{"floor_scale_min_support", 0.08}}, {}}, &now));
  // An unknown mode is refused: the answer is what is in use.
  ASSERT_TRUE(reconfigure({{}, {{"align", "sometimes"}}}, &now));
  EXPECT_EQ(strIn(now, "align"), "floor_scale");
  ASSERT_TRUE(reconfigure({{{"align_smoothing_s", 1.0}}, {{"align", "auto"}}}, &now));
  EXPECT_EQ(strIn(now, "align"), "auto");
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "test_nodelet_reconfigure"); }
