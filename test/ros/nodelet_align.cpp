// rostest: floor alignment parameters of the DepthNodelet (see nodelet_align.test). The stand-in
// outputs 3 x the floor disparity of a camera at pitch 70 deg, height 1.2 m (model intrinsics f 25
// at 32x24), plus 0.1, with 2 % noise: aligned, 1 / z = (raw - 0.1) / 3, so the floor comes out at
// h / s and the scale is 1/3.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>

#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;

TEST(NodeletAlign, RelativeModelIsMetricAndAlignNoneIsRefused) {
  ros::NodeHandle nh;
  DiagnosticsWatcher diag(nh);
  CameraStream pub(nh, "/camera/color/image_raw", 10);
  OutputCollector out(nh, "/camera", true, false);
  OutputCollector out2(nh, "/camera2", true, false);
  ASSERT_TRUE(waitUntil([&] { return pub.connected(); }, 30.0)) << "the aligned nodelet never subscribed";
  const CameraIntrinsics k = CameraIntrinsics::centred(32, 24, 25.0);
  const cv::Mat rgb(24, 32, CV_8UC3, cv::Scalar(90, 90, 90));
  int sent = 0;
  auto publishUntil = [&](const std::function<bool()>& pred, double timeout_s) {
    return waitUntil([&] {
      const ros::Time t = ros::Time(100.0) + ros::Duration(0.1 * ++sent);
      pub.publish(imageMsg(rgb, header(t)), infoMsg(k, header(t)));
      ros::WallDuration(0.05).sleep();
      return pred();
    }, timeout_s);
  };
  ASSERT_TRUE(publishUntil([&] { return out.depthCount() >= 15; }, 40.0)) << "no depth from the relative model";

  // Metric depth: the floor at h / s (bottom row, centre column: the model's own pixel grid).
  const auto d = out.depths().back();
  ASSERT_EQ(d.image->encoding, "32FC1");
  const float* z = reinterpret_cast<const float*>(d.image->data.data());
  const double pitch = 70.0 * kDeg;
  std::vector<double> ratios;
  for (int v = 16; v < 24; ++v) {
    const double s = std::sin(pitch) * (v - 11.5) / 25.0 + std::cos(pitch);
    const double floor = 1.2 / s;
    if (floor > 9.0) continue;
    for (int u = 0; u < 32; u += 5) {
      // Each pixel carries the stand-in's own noise (Gaussian, 2 % of its disparity): 15 % is 7 sigma.
      EXPECT_NEAR(z[v * 32 + u] / floor, 1.0, 0.15) << "pixel " << u << "," << v;
      ratios.push_back(z[v * 32 + u] / floor);
    }
  }
  ASSERT_GT(ratios.size(), 20u);
  // The scale itself shows in the median over the pixels: measured 0.993-1.009 in 9 runs; bound 4 %.
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  const double median = ratios[ratios.size() / 2];
  std::cout << "aligned floor / true floor, median of " << ratios.size() << " pixels: " << median << "\n";
  EXPECT_NEAR(median, 1.0, 0.04);
  DiagStatus s;
  ASSERT_TRUE(publishUntil([&] {
    s = diag.get("camera/pose_aware_depth");
    return s.has("align_scale") && s.num("frames_published") > 0;
  }, 20.0)) << s.message;
  EXPECT_EQ(s.str("align"), "auto");
  EXPECT_NEAR(s.num("align_scale") * 3.0, 1.0, 0.05) << s.str("align_scale");
  EXPECT_GT(s.num("align_support_px"), 0.0);
  EXPECT_NE(s.level, diagnostic_msgs::DiagnosticStatus::ERROR) << s.message;

  // align none with a relative model: refused at start, named, nothing published; the manager runs.
  DiagStatus r;
  ASSERT_TRUE(waitUntil([&] {
    r = diag.get("camera2/refused");
    return r.count > 0;
  }, 20.0)) << "the refused nodelet reports no diagnostics";
  EXPECT_EQ(r.level, diagnostic_msgs::DiagnosticStatus::ERROR);
  EXPECT_NE(r.message.find("align none"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("relative_inverse_depth"), std::string::npos) << r.message;
  EXPECT_EQ(r.str("model_loaded"), "false");
  const std::size_t n = out.depthCount();
  ASSERT_TRUE(publishUntil([&] { return out.depthCount() >= n + 5; }, 20.0)) << "the manager stopped";
  EXPECT_EQ(out2.depthCount(), 0u);
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "nodelet_align"); }
