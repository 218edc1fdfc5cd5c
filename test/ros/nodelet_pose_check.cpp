// rostest: the pose self-check of a running DepthNodelet (pose_source fixed). The model is the
// floor_metric.pt stand-in (make_test_models.py): its output is a room seen from pitch 70 deg, roll 0,
// height 1.20 m, so a fixed prior can be right or wrong by a known amount. (The shipped demonstrator
// models' floors are too far from planar for this: see test/ros/unit/test_pose_check.cpp.) Phases,
// each changing the prior through dynamic_reconfigure (which restarts the check's window):
//  1. the right prior: ~pose_check becomes ready and never reports a disagreement;
//  2. fixed_height_m 1.50 (+0.3 m): a report that is not ok, naming the height, within 2 s of image
//     stamps after the change; the diagnostics turn WARN with it;
//  3. fixed_height_m back, fixed_pitch_deg 80 (+10 deg): the same, naming the pitch.
// Counts and stamps only (stamps are the images' own, 0.1 s apart).
#include <string>
#include <vector>

#include <dynamic_reconfigure/Reconfigure.h>
#include <gtest/gtest.h>

#include "pose_aware_depth/PoseCheck.h"
#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;
const char* const kNode = "camera/pose_aware_depth";

bool reconfigure(const std::vector<std::pair<std::string, double>>& doubles) {
  dynamic_reconfigure::Reconfigure srv;
  for (const auto& d : doubles) {
    dynamic_reconfigure::DoubleParameter p;
    p.name = d.first;
    p.value = d.second;
    srv.request.config.doubles.push_back(p);
  }
  return ros::service::call("/camera/pose_aware_depth/set_parameters", srv);
}

class NodeletPoseCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    k_ = CameraIntrinsics::centred(32, 24, 25.0);
    rgb_.push_back(cv::Mat(24, 32, CV_8UC3, cv::Scalar(90, 90, 90)));  // the stand-in ignores it
    pub_.reset(new CameraStream(nh_, "/camera/color/image_raw", 10));
    out_.reset(new OutputCollector(nh_, "/camera", true, false));
    check_sub_ = nh_.subscribe("/camera/pose_aware_depth/pose_check", 100, &NodeletPoseCheck::checkCb, this);
    ASSERT_TRUE(ros::service::waitForService("/camera/pose_aware_depth/set_parameters", ros::Duration(60.0)));
    ASSERT_TRUE(waitUntil([&] { return pub_->connected(); }, 20.0));
  }

  ros::Time publishOne() {
    const ros::Time t = ros::Time(2000.0) + ros::Duration(0.1 * sent_);
    const cv::Mat& rgb = rgb_[static_cast<std::size_t>(sent_) % rgb_.size()];
    ++sent_;
    pub_->publish(imageMsg(rgb, header(t)), infoMsg(k_, header(t)));
    return t;
  }

  /// Publishes `frames` frames at ~10 Hz (wall), then waits for the nodelet to catch up.
  ros::Time publish(int frames) {
    ros::WallRate rate(10.0);
    ros::Time first;
    for (int i = 0; i < frames && ros::ok(); ++i) {
      const ros::Time t = publishOne();
      if (i == 0) first = t;
      rate.sleep();
    }
    ros::WallDuration(0.5).sleep();
    return first;
  }

  std::vector<PoseCheck> checksSince(const ros::Time& t) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<PoseCheck> v;
    for (const auto& c : checks_) {
      if (c.header.stamp >= t) v.push_back(c);
    }
    return v;
  }

  void checkCb(const PoseCheckConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    checks_.push_back(*m);
  }

  /// After a change of the prior at `t0`: the first report that is not ok comes within 2 s of
  /// stamps and names `quantity`; returns it.
  PoseCheck expectWarnWithin2s(const ros::Time& t0, const std::string& quantity) {
    PoseCheck first;
    bool found = false;
    for (const auto& c : checksSince(t0)) {
      if (c.ready && !c.ok) {
        first = c;
        found = true;
        break;
      }
    }
    EXPECT_TRUE(found) << "no disagreement reported after the change (" << checksSince(t0).size() << " reports)";
    if (!found) return first;
    EXPECT_LE((first.header.stamp - t0).toSec(), 2.0 + 1e-6) << first.text;
    EXPECT_NE(first.text.find(quantity), std::string::npos) << first.text;
    return first;
  }

  ros::NodeHandle nh_;
  CameraIntrinsics k_;
  std::vector<cv::Mat> rgb_;
  std::unique_ptr<CameraStream> pub_;
  std::unique_ptr<OutputCollector> out_;
  ros::Subscriber check_sub_;
  mutable std::mutex mutex_;
  std::vector<PoseCheck> checks_;
  int sent_ = 0;
};

TEST_F(NodeletPoseCheck, RightPriorAgreesWrongHeightAndPitchAreNamed) {
  DiagnosticsWatcher diag(nh_);
  // 1. The right prior (the launch file's fixed pose).
  const ros::Time t1 = publish(25);
  const std::vector<PoseCheck> right = checksSince(t1);
  ASSERT_GE(right.size(), 10u) << "too few reports: is the nodelet processing frames?";
  int ready = 0;
  for (const auto& c : right) {
    ready += c.ready ? 1 : 0;
    EXPECT_TRUE(c.ok) << c.text;
    EXPECT_EQ(c.header.frame_id, kOptical);
  }
  EXPECT_GE(ready, 5);
  EXPECT_TRUE(right.back().height_checked);  // a metric model without alignment
  EXPECT_NEAR(right.back().prior_height, 1.2, 1e-9);
  // The floor through the table top and the noise: measured within 0.3 deg and 0.01 m.
  EXPECT_NEAR(right.back().image_height, 1.2, 0.05);
  EXPECT_NEAR(right.back().pitch_offset_deg, 0.0, 1.5);
  std::cout << "right prior: " << right.back().text << " (image height " << right.back().image_height << " m)\n";
  EXPECT_TRUE(waitUntil([&] {
    publishOne();
    ros::WallDuration(0.1).sleep();
    return diag.get(kNode).str("pose_check") == "ok";
  }, 10.0)) << diag.get(kNode).message;

  // 2. Height 0.3 m too high.
  ASSERT_TRUE(reconfigure({{"fixed_height_m", 1.5}}));
  const ros::Time t2 = publish(25);
  const PoseCheck h = expectWarnWithin2s(t2, "height");
  std::cout << "height +0.3 m: " << h.text << "\n";
  // While frames keep coming (without them the summary says "no depth published recently" instead).
  ros::WallRate rate(10.0);
  EXPECT_TRUE(waitUntil([&] {
    publishOne();
    rate.sleep();
    const DiagStatus s = diag.get(kNode);
    return s.level == diagnostic_msgs::DiagnosticStatus::WARN && s.message.find("fixed_height_m") != std::string::npos;
  }, 10.0)) << diag.get(kNode).message;

  // 3. Height right again, pitch 10 deg too far up.
  ASSERT_TRUE(reconfigure({{"fixed_height_m", 1.2}, {"fixed_pitch_deg", 80.0}}));
  const ros::Time t3 = publish(25);
  const PoseCheck p = expectWarnWithin2s(t3, "pitch");
  std::cout << "pitch +10 deg: " << p.text << "\n";
  EXPECT_GT(p.pitch_offset_deg, 5.0);
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "nodelet_pose_check"); }
