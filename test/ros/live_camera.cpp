// rostest: synthetic_camera (live SensorSequence) + DepthNodelet through launch/synthetic_camera.launch.
// The camera's streams must be what a driver would send (increasing stamps, camera_info with the
// image's header, IMU without orientation, tf at the image stamps), and the nodelet's IMU pose must
// agree with the pose tf gives at the same stamp: the two come from one trajectory and one mounting.
#include <cmath>
#include <mutex>

#include <gtest/gtest.h>
#include <sensor_msgs/Imu.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;
constexpr double kDeg = M_PI / 180.0;

struct Streams {
  std::mutex m;
  std::vector<std::pair<sensor_msgs::ImageConstPtr, sensor_msgs::CameraInfoConstPtr>> frames;
  std::vector<sensor_msgs::Imu> imu;
  void onFrame(const sensor_msgs::ImageConstPtr& i, const sensor_msgs::CameraInfoConstPtr& c) {
    std::lock_guard<std::mutex> l(m);
    frames.emplace_back(i, c);
  }
  void onImu(const sensor_msgs::Imu& i) {
    std::lock_guard<std::mutex> l(m);
    imu.push_back(i);
  }
};

TEST(LiveCamera, StreamsAreConsistentAndTheNodeletPoseAgreesWithTf) {
  ros::NodeHandle nh;
  tf2_ros::Buffer buffer(ros::Duration(30.0));
  tf2_ros::TransformListener listener(buffer);
  Streams s;
  image_transport::ImageTransport it(nh);
  image_transport::CameraSubscriber cam = it.subscribeCamera("/camera/color/image_raw", 20, &Streams::onFrame, &s);
  ros::Subscriber imu = nh.subscribe("/imu/data_raw", 1000, &Streams::onImu, &s);
  OutputCollector out(nh, "/camera");

  // The filter settles over the first seconds; wait for 15 priors 3 s after the first frame we saw
  // (at 15 Hz about 4 s; counts, not rates).
  ASSERT_TRUE(waitUntil([&] { return out.priors().size() >= 1; }, 60.0)) << "no pose_prior at all";
  ros::Time first;
  {
    std::lock_guard<std::mutex> l(s.m);
    ASSERT_FALSE(s.frames.empty());
    first = s.frames.front().first->header.stamp;
  }
  const ros::Time settled = first + ros::Duration(3.0);
  const auto settledPriors = [&] {
    int n = 0;
    for (const PosePrior& p : out.priors()) n += p.header.stamp >= settled ? 1 : 0;
    return n;
  };
  ASSERT_TRUE(waitUntil([&] { return settledPriors() >= 15; }, 60.0)) << "priors after settling: " << settledPriors();
  std::lock_guard<std::mutex> l(s.m);
  ASSERT_GE(s.frames.size(), 30u);  // >= 3 s at 15 Hz
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto& f = s.frames[i];
    EXPECT_EQ(f.first->encoding, "rgb8");
    EXPECT_EQ(f.first->width, 64u);
    EXPECT_EQ(f.first->height, 48u);
    EXPECT_EQ(f.first->header.frame_id, "camera_color_optical_frame");
    EXPECT_EQ(f.second->header.stamp, f.first->header.stamp);
    EXPECT_EQ(f.second->width, 64u);
    EXPECT_GT(f.second->K[0], 0.0);
    if (i > 0) EXPECT_GT(f.first->header.stamp, s.frames[i - 1].first->header.stamp);
  }
  // The stamps follow the wall clock (a live camera): the newest is within a few seconds of now.
  EXPECT_LT(std::fabs((ros::Time::now() - s.frames.back().first->header.stamp).toSec()), 5.0);
  ASSERT_GE(s.imu.size(), 5 * s.frames.size());  // 200 Hz against 15 Hz
  for (std::size_t i = 1; i < s.imu.size(); ++i) ASSERT_GT(s.imu[i].header.stamp, s.imu[i - 1].header.stamp);
  EXPECT_EQ(s.imu.front().header.frame_id, "imu_link");
  EXPECT_EQ(s.imu.front().orientation_covariance[0], -1.0);

  // The nodelet's IMU pose against tf's at the same stamps, after the filter settled. tf has a
  // transform at every image stamp, so the lookup is exact.
  int compared = 0;
  double worst = 0.0;
  for (const PosePrior& p : out.priors()) {
    if (p.header.stamp < settled) continue;
    geometry_msgs::TransformStamped g, f;
    try {
      g = buffer.lookupTransform("odom", "camera_color_optical_frame", p.header.stamp, ros::Duration(1.0));
      f = buffer.lookupTransform("base_footprint", "camera_color_optical_frame", p.header.stamp, ros::Duration(1.0));
    } catch (const tf2::TransformException& e) {
      ADD_FAILURE() << "tf at an image stamp: " << e.what();
      continue;
    }
    const CameraPose truth =
        poseFromGravityAlignedTransforms(tf2::transformToEigen(g).rotation(), tf2::transformToEigen(f));
    EXPECT_EQ(p.source, PosePrior::SOURCE_IMU);
    EXPECT_NEAR(p.height, truth.height, 1e-6);  // height_source tf
    worst = std::max({worst, std::fabs(p.pitch - truth.pitch), std::fabs(std::remainder(p.roll - truth.roll, 2 * M_PI))});
    ++compared;
  }
  // The filter on this scannet-like hand-held walk: same order as the offline IMU tests (3.67 deg on a
  // stronger sway); bound 5 deg. Measured: 1.65 deg over 15 frames (imu_vs_tf_max_deg property).
  RecordProperty("imu_vs_tf_max_deg", std::to_string(worst / kDeg));
  RecordProperty("compared", compared);
  EXPECT_GE(compared, 15);
  EXPECT_LT(worst, 5.0 * kDeg) << worst / kDeg << " deg";
  // And depth came out for those frames.
  EXPECT_GE(out.depthCount(), 10u);
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "test_live_camera"); }
