// rostest: every kind of bad camera input reaches DepthNodelet once; each is counted in the
// diagnostics (input_problem.<kind>), warned on /rosout naming the topic, the problem and the fix,
// publishes no depth for that frame, and the nodelet goes on with the next good frame.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;
namespace enc = sensor_msgs::image_encodings;
const char* const kNs = "/camera";
const char* const kNode = "camera/pose_aware_depth";
const char* const kImageTopic = "/camera/color/image_raw";
const char* const kInfoTopic = "/camera/color/camera_info";

class NodeletBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    diag_.reset(new DiagnosticsWatcher(nh_));
    rosout_.reset(new RosoutWatcher(nh_));
    pub_.reset(new CameraStream(nh_, kImageTopic, 10));
    ASSERT_TRUE(waitUntil([&] { return diag_->get(kNode).count > 0; }, 30.0));
    out_.reset(new OutputCollector(nh_, kNs));
    ASSERT_TRUE(waitUntil([&] { return pub_->connected(); }, 10.0));
    frame_ = cam_.frame(2.0);
    stamp_ = ros::Time::now();
  }

  ros::Time nextStamp() { return stamp_ += ros::Duration(0.05); }

  /// Publishes a good frame of the given size and encoding and waits for its depth.
  bool good(const std::string& encoding = enc::RGB8, const cv::Mat& rgb = cv::Mat()) {
    const ros::Time s = nextStamp();
    const cv::Mat img = rgb.empty() ? frame_.rgb : rgb;
    const CameraIntrinsics k = CameraIntrinsics::centred(img.cols, img.rows, 0.9 * img.cols);
    pub_->publish(imageMsg(img, header(s), encoding), infoMsg(k, header(s)));
    OutputCollector::Depth d;
    return waitUntil([&] { return out_->depthAt(s, &d) != nullptr; }, 10.0);
  }

  /// Publishes a bad frame and waits until input_problem.<kind> has grown by one; checks no depth
  /// came for it and that a warning naming `topic` and every needle reached /rosout.
  void bad(const sensor_msgs::ImagePtr& img, const sensor_msgs::CameraInfoPtr& info, const std::string& kind,
           const std::string& topic, const std::vector<std::string>& needles) {
    SCOPED_TRACE(kind);
    const double before = std::max(0.0, diag_->get(kNode).num("input_problem." + kind));
    pub_->publish(img, info);
    ASSERT_TRUE(waitUntil([&] { return diag_->get(kNode).num("input_problem." + kind) >= before + 1; }, 10.0))
        << rosout_->dump();
    std::vector<std::string> all = needles;
    all.push_back(topic + ":");
    all.push_back("Fix:");
    EXPECT_TRUE(waitUntil([&] { return rosout_->count(all, rosgraph_msgs::Log::WARN) >= 1; }, 5.0)) << rosout_->dump();
    if (kind != "distortion") {
      OutputCollector::Depth d;
      EXPECT_EQ(out_->depthAt(img->header.stamp, &d), nullptr);
    }
  }

  ros::NodeHandle nh_;
  std::unique_ptr<DiagnosticsWatcher> diag_;
  std::unique_ptr<RosoutWatcher> rosout_;
  std::unique_ptr<CameraStream> pub_;
  std::unique_ptr<OutputCollector> out_;
  SyntheticCamera cam_{"interiornet", false, 64, 48, 5.0};
  SyntheticFrame frame_;
  ros::Time stamp_;
};

TEST_F(NodeletBadInput, EachBadInputIsWarnedCountedAndSurvived) {
  const CameraIntrinsics& k = cam_.intrinsics();
  ASSERT_TRUE(good());

  ros::Time s = nextStamp();
  bad(imageMsg(frame_.rgb, header(s), "16UC1"), infoMsg(k, header(s)), "bad_image", kImageTopic,
      {"unsupported encoding '16UC1'", "rgb8"});
  s = nextStamp();
  bad(imageMsg(frame_.rgb, header(s), enc::BAYER_RGGB8), infoMsg(k, header(s)), "bad_image", kImageTopic,
      {"unsupported encoding 'bayer_rggb8'", "image_proc"});
  ASSERT_TRUE(good());

  s = nextStamp();
  sensor_msgs::CameraInfoPtr zero_k = infoMsg(k, header(s));
  zero_k->K.fill(0.0);
  bad(imageMsg(frame_.rgb, header(s)), zero_k, "bad_camera_info", kInfoTopic,
      {"zero or negative focal length", "camera_calibration"});
  s = nextStamp();
  sensor_msgs::CameraInfoPtr nan_k = infoMsg(k, header(s));
  nan_k->K[4] = std::numeric_limits<double>::quiet_NaN();
  bad(imageMsg(frame_.rgb, header(s)), nan_k, "bad_camera_info", kInfoTopic, {"non-finite"});
  s = nextStamp();
  bad(imageMsg(frame_.rgb, header(s)), infoMsg(CameraIntrinsics::centred(80, 60, 72.0), header(s)), "camera_info_size",
      kInfoTopic, {"camera_info size 80x60 differs from the image's 64x48"});
  ASSERT_TRUE(good());

  // Non-zero distortion: warned (pointing at image_proc) but the frame is still processed.
  s = nextStamp();
  sensor_msgs::CameraInfoPtr dist = infoMsg(k, header(s));
  dist->D = {0.12, -0.05, 0.001, 0.0, 0.0};
  bad(imageMsg(frame_.rgb, header(s)), dist, "distortion", kInfoTopic, {"non-zero distortion", "image_proc"});
  OutputCollector::Depth dd;
  EXPECT_TRUE(waitUntil([&] { return out_->depthAt(s, &dd) != nullptr; }, 10.0));

  // Other encodings are converted.
  EXPECT_TRUE(good(enc::MONO8));
  EXPECT_TRUE(good(enc::BGRA8));
  EXPECT_TRUE(good(enc::BGR8));

  // The image size changes mid-stream: caches rebuilt, depth at the new size, said once.
  const SyntheticCamera bigger("interiornet", false, 80, 60, 5.0);
  const SyntheticFrame f80 = bigger.frame(2.0);
  ASSERT_TRUE(good(enc::RGB8, f80.rgb));
  const auto depths = out_->depths();
  EXPECT_EQ(depths.back().image->width, 80u);
  EXPECT_EQ(depths.back().image->height, 60u);
  EXPECT_EQ(depths.back().info->width, 80u);
  EXPECT_DOUBLE_EQ(depths.back().info->K[0], 72.0);
  EXPECT_TRUE(waitUntil([&] { return rosout_->count({"image size changed from 64x48 to 80x60", "caches rebuilt"}) >= 1; }, 5.0))
      << rosout_->dump();
  ASSERT_TRUE(good(enc::RGB8, f80.rgb));

  // Still alive and counting.
  ASSERT_TRUE(good());
  const DiagStatus d = diag_->next(kNode);
  EXPECT_EQ(d.num("input_problem.bad_image"), 2);
  EXPECT_EQ(d.num("input_problem.bad_camera_info"), 2);
  EXPECT_EQ(d.num("input_problem.camera_info_size"), 1);
  EXPECT_EQ(d.num("input_problem.distortion"), 1);
  EXPECT_EQ(d.num("size_changes"), 2);  // 64x48 -> 80x60 -> 64x48
  EXPECT_EQ(d.num("processing_errors"), 0);
  EXPECT_EQ(d.num("frames_published"), 10);
  EXPECT_EQ(d.num("frames_received"), 15);
  EXPECT_LT(d.level, 2) << d.message;  // not ERROR; WARN "no depth recently" is timing-dependent
}

// Issue 32, item 10: with every frame rejected the summary said "no depth published recently: ok".
// Now it names the most frequent recent cause in words, with its counter and the last message.
TEST_F(NodeletBadInput, EveryFrameRejectedIsNamedInTheSummary) {
  const CameraIntrinsics& k = cam_.intrinsics();
  ASSERT_TRUE(good());
  // Bad frames at 20 Hz until a summary names them (the diagnostics come every 0.2 s here).
  DiagStatus d;
  bool named = false;
  for (int i = 0; i < 200 && !named && ros::ok(); ++i) {
    const ros::Time s = nextStamp();
    pub_->publish(imageMsg(frame_.rgb, header(s), "16UC1"), infoMsg(k, header(s)));
    ros::WallDuration(0.05).sleep();
    d = diag_->get(kNode);
    named = d.message.find("no depth published recently: input rejected (") != std::string::npos;
  }
  EXPECT_TRUE(named) << d.message;
  EXPECT_EQ(d.level, 1) << d.message;  // WARN: the nodelet runs, its input is wrong
  EXPECT_NE(d.message.find("since the last update: unsupported encoding '16UC1'"), std::string::npos) << d.message;
  EXPECT_EQ(d.str("dominant_problem").rfind("input rejected (", 0), 0u) << d.str("dominant_problem");
  ASSERT_TRUE(good());  // and it recovers with the next good frame
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) {
  return pose_aware_depth::test::runRostest(argc, argv, "test_nodelet_bad_input");
}
