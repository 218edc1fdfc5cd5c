// rostest: DepthNodelet with pose_source tf, loaded by launch/depth.launch with points:=true.
// Generator frames along a walking trajectory, the tf chain odom -> base_footprint -> camera_link ->
// camera_color_optical_frame at every image stamp; checks every output against the input and the
// trajectory's true pose, the lazy subscription, missing and stale tf, and point_cloud_xyz.
#include <algorithm>
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;
const char* const kNs = "/camera";
const char* const kNode = "camera/pose_aware_depth";

TEST(NodeletTf, OutputsMatchInputAndTruePose) {
  ros::NodeHandle nh;
  DiagnosticsWatcher diag(nh);
  RosoutWatcher rosout(nh);
  CameraStream pub(nh, "/camera/color/image_raw", 10);
  tf2_ros::StaticTransformBroadcaster static_tf;
  static_tf.sendTransform(staticTf());
  tf2_ros::TransformBroadcaster tf;

  // Loaded, idle, and lazy: with no output subscriber the input is not subscribed.
  ASSERT_TRUE(waitUntil([&] { return diag.get(kNode).count > 0; }, 30.0)) << "no diagnostics from " << kNode;
  DiagStatus d = diag.next(kNode);
  EXPECT_EQ(d.level, 0) << d.message;
  EXPECT_EQ(d.str("model_loaded"), "true");
  EXPECT_EQ(d.str("inputs_subscribed"), "false");
  ros::WallDuration(0.5).sleep();
  EXPECT_TRUE(pub.disconnected());

  OutputCollector out(nh, kNs, true, true, true, true);
  ASSERT_TRUE(waitUntil([&] { return pub.connected(); }, 10.0)) << "inputs never subscribed";
  // point_cloud_xyz (in the manager) subscribes our depth only once its points have a subscriber
  // (ours): wait until the manager is among depth/image's subscribers.
  ASSERT_TRUE(waitUntil([&] {
    const auto subs = topicSubscribers("/camera/depth/image");
    return std::find(subs.begin(), subs.end(), "/camera/depth_manager") != subs.end();
  }, 10.0)) << "point_cloud_xyz never subscribed /camera/depth/image";

  const SyntheticCamera cam("interiornet", false, 64, 48, 12.0);
  const CameraIntrinsics& k = cam.intrinsics();
  const ros::Time t0 = ros::Time::now();
  int frames = 0;
  double worst_angle = 0.0, worst_height = 0.0;
  for (int i = 0; i < 8; ++i) {
    const double t = 0.5 + 1.3 * i;
    const SyntheticFrame f = cam.frame(t);
    const ros::Time stamp = t0 + ros::Duration(t);
    tf.sendTransform(dynamicTf(f, stamp));
    const std_msgs::Header h = header(stamp);
    pub.publish(imageMsg(f.rgb, h), infoMsg(k, h));
    OutputCollector::Depth depth;
    PosePrior prior;
    ASSERT_TRUE(waitUntil([&] {
      if (!out.depthAt(stamp, &depth) || !out.priorAt(stamp, &prior)) return false;
      bool cpp = false, cloud = false;
      for (const auto& c : out.cpps()) cpp = cpp || c->header.stamp == stamp;
      for (const auto& c : out.clouds()) cloud = cloud || c->header.stamp == stamp;
      return cpp && cloud;
    }, 10.0)) << "frame " << i << " incomplete; rosout:\n" << rosout.dump();
    ++frames;

    // Depth: input header, 32FC1 metres at the input size, NaN (never 0) where invalid.
    const sensor_msgs::Image& di = *depth.image;
    EXPECT_EQ(di.header.frame_id, kOptical);
    EXPECT_EQ(di.encoding, "32FC1");
    EXPECT_EQ(di.width, 64u);
    EXPECT_EQ(di.height, 48u);
    EXPECT_EQ(di.step, 64u * 4u);
    EXPECT_EQ(di.is_bigendian, 0);
    const float* z = reinterpret_cast<const float*>(di.data.data());
    int finite = 0, zeros = 0, out_of_range = 0;
    for (int p = 0; p < 64 * 48; ++p) {
      if (std::isfinite(z[p])) {
        ++finite;
        if (z[p] < 1.0f - 1e-4f || z[p] > 10.0f + 1e-4f) ++out_of_range;
      }
      if (z[p] == 0.0f) ++zeros;
    }
    EXPECT_EQ(finite, 64 * 48);  // same aspect as the model: no crop, every pixel predicted
    EXPECT_EQ(zeros, 0);
    EXPECT_EQ(out_of_range, 0);
    // CameraInfo: same header, K and P of the published (= input) resolution.
    const sensor_msgs::CameraInfo& ci = *depth.info;
    EXPECT_EQ(ci.header.stamp, stamp);
    EXPECT_EQ(ci.header.frame_id, kOptical);
    EXPECT_EQ(ci.width, 64u);
    EXPECT_EQ(ci.height, 48u);
    EXPECT_DOUBLE_EQ(ci.K[0], k.fx);
    EXPECT_DOUBLE_EQ(ci.K[2], k.cx);
    EXPECT_DOUBLE_EQ(ci.K[4], k.fy);
    EXPECT_DOUBLE_EQ(ci.K[5], k.cy);
    EXPECT_DOUBLE_EQ(ci.P[0], k.fx);
    EXPECT_DOUBLE_EQ(ci.P[6], k.cy);
    // Pose prior from tf: the trajectory's true pose (1e-4 rad / m; measured ~1e-15).
    EXPECT_EQ(prior.header.frame_id, kOptical);
    EXPECT_EQ(prior.source, PosePrior::SOURCE_TF);
    EXPECT_EQ(prior.height_source, PosePrior::SOURCE_TF);
    EXPECT_FALSE(prior.stale);
    EXPECT_EQ(prior.age, 0.0);
    worst_angle = std::max({worst_angle, std::abs(prior.pitch - f.truth.pitch), angleDiff(prior.roll, f.truth.roll)});
    worst_height = std::max(worst_height, std::abs(prior.height - f.truth.height));
    // CPP map at the published resolution: the core's definition for that prior.
    for (const auto& c : out.cpps()) {
      if (c->header.stamp != stamp) continue;
      EXPECT_EQ(c->encoding, "32FC1");
      ASSERT_EQ(c->width, 64u);
      const float* m = reinterpret_cast<const float*>(c->data.data());
      const CameraPose used{prior.pitch, prior.roll, prior.height};
      for (int v : {0, 23, 47})
        for (int u : {0, 31, 63})
          EXPECT_NEAR(m[v * 64 + u], cppReferenceValue(k, CppEncoderOptions(), used, u, v), 1e-5);
    }
    // point_cloud_xyz on our depth: organised, one point per finite depth pixel, z = depth,
    // x = (u - cx) z / fx.
    for (const auto& c : out.clouds()) {
      if (c->header.stamp != stamp) continue;
      EXPECT_EQ(c->header.frame_id, kOptical);
      ASSERT_EQ(c->width, 64u);
      ASSERT_EQ(c->height, 48u);
      int off[3] = {-1, -1, -1};
      for (const auto& field : c->fields) {
        if (field.datatype != sensor_msgs::PointField::FLOAT32) continue;
        if (field.name == "x") off[0] = static_cast<int>(field.offset);
        if (field.name == "y") off[1] = static_cast<int>(field.offset);
        if (field.name == "z") off[2] = static_cast<int>(field.offset);
      }
      ASSERT_TRUE(off[0] >= 0 && off[1] >= 0 && off[2] >= 0) << "cloud without float x, y, z";
      auto at = [&](int p, int axis) {
        float value;
        std::memcpy(&value, c->data.data() + static_cast<std::size_t>(p) * c->point_step + off[axis], 4);
        return value;
      };
      int finite_points = 0;
      for (int p = 0; p < 64 * 48; ++p) finite_points += std::isfinite(at(p, 2)) ? 1 : 0;
      EXPECT_EQ(finite_points, finite);
      const int u = 50, v = 10, p = v * 64 + u;
      EXPECT_NEAR(at(p, 2), z[p], 1e-6);
      EXPECT_NEAR(at(p, 0), (u - k.cx) * z[p] / k.fx, 1e-5);
      EXPECT_NEAR(at(p, 1), (v - k.cy) * z[p] / k.fy, 1e-5);
    }
  }
  RecordProperty("tf_worst_angle_rad", std::to_string(worst_angle));
  EXPECT_LT(worst_angle, 1e-4);
  EXPECT_LT(worst_height, 1e-4);

  // Stale tf: an image 1.3 s after the newest transform: the pose found is 1.3 s old > max_pose_age,
  // on_stale_pose skip drops the frame.
  const ros::Time stale_stamp = t0 + ros::Duration(0.5 + 1.3 * 8);
  const SyntheticFrame f = cam.frame(0.5 + 1.3 * 8);
  pub.publish(imageMsg(f.rgb, header(stale_stamp)), infoMsg(k, header(stale_stamp)));
  ASSERT_TRUE(waitUntil([&] { return diag.get(kNode).num("frames_skipped_stale") >= 1; }, 10.0));
  // Unknown optical frame: tf cannot place the camera; warned naming /tf and the frame.
  const ros::Time odd_stamp = stale_stamp + ros::Duration(0.1);
  pub.publish(imageMsg(f.rgb, header(odd_stamp, "mystery_frame")), infoMsg(k, header(odd_stamp, "mystery_frame")));
  ASSERT_TRUE(waitUntil([&] { return diag.get(kNode).num("input_problem.missing_tf_gravity") >= 1; }, 10.0));
  EXPECT_TRUE(waitUntil([&] { return rosout.count({"/tf", "mystery_frame", "Fix:"}, rosgraph_msgs::Log::WARN) >= 1; }, 5.0))
      << rosout.dump();
  OutputCollector::Depth none;
  EXPECT_EQ(out.depthAt(stale_stamp, &none), nullptr);
  EXPECT_EQ(out.depthAt(odd_stamp, &none), nullptr);

  d = diag.next(kNode);
  EXPECT_EQ(d.num("frames_received"), frames + 2);
  EXPECT_EQ(d.num("frames_published"), frames);
  EXPECT_EQ(d.num("frames_dropped"), 0);
  EXPECT_EQ(d.num("frames_skipped_stale"), 2);  // the stale one and the unknown frame (after a success)
  EXPECT_EQ(d.num("processing_errors"), 0);
  EXPECT_LE(d.num("slot_max_held"), 1);

  // Lazy again: all outputs unsubscribed (ours and, through point_cloud_xyz, its) -> inputs dropped.
  out.shutdown();
  EXPECT_TRUE(waitUntil([&] { return pub.disconnected(); }, 10.0));
  EXPECT_TRUE(waitUntil([&] { return diag.get(kNode).str("inputs_subscribed") == "false"; }, 5.0));
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "test_nodelet_tf"); }
