// rostest: the DepthNodelet's outputs for people and obstacle avoidance (nodelet_outputs.test).
// /camera: tiny CPP model, pose_source fixed (pitch 80 deg, roll 10 deg, height 1.2 m), no tf at all,
// point_cloud_xyzrgb in the manager. Input 80x48 (5:3) for a 4:3 model: the columns outside the centre
// crop are NaN, so NaN handling is exercised on every frame. /rgbonly: RGB-only model. /badband: a band
// with min == max.
#include <cmath>
#include <cstring>
#include <mutex>

#include <gtest/gtest.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "pose_aware_depth/core/outputs/depth_colormap.h"
#include "pose_aware_depth/core/outputs/obstacle_band.h"
#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;

/// Every message of one topic, by stamp.
template <typename M>
class Collector {
 public:
  Collector(ros::NodeHandle& nh, const std::string& topic) { sub_ = nh.subscribe(topic, 20, &Collector::cb, this); }
  boost::shared_ptr<const M> at(const ros::Time& stamp) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& m : msgs_) {
      if (m->header.stamp == stamp) return m;
    }
    return nullptr;
  }
  std::size_t count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return msgs_.size();
  }
  void shutdown() { sub_.shutdown(); }

 private:
  void cb(const boost::shared_ptr<const M>& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    msgs_.push_back(m);
  }
  ros::Subscriber sub_;
  mutable std::mutex mutex_;
  std::vector<boost::shared_ptr<const M>> msgs_;
};

cv::Mat depthMat(const sensor_msgs::Image& m) {
  cv::Mat d(static_cast<int>(m.height), static_cast<int>(m.width), CV_32FC1);
  for (int v = 0; v < d.rows; ++v) std::memcpy(d.ptr(v), &m.data[static_cast<std::size_t>(v) * m.step], d.cols * 4);
  return d;
}

TEST(NodeletOutputs, ColorizedRgbCloudObstaclesScanAndLevelFrame) {
  ros::NodeHandle nh;
  DiagnosticsWatcher diag(nh);
  RosoutWatcher rosout(nh);
  tf2_ros::Buffer tf_buffer;
  tf2_ros::TransformListener tf_listener(tf_buffer, nh);
  CameraStream pub(nh, "/camera/color/image_raw", 10);
  CameraStream pub_rgbonly(nh, "/rgbonly/color/image_raw", 10);

  for (const char* node : {"camera/pose_aware_depth", "rgbonly/pose_aware_depth", "badband/pose_aware_depth"}) {
    ASSERT_TRUE(waitUntil([&] { return diag.get(node).count > 0; }, 40.0)) << "no diagnostics from " << node;
  }
  // min >= max: a parameter error at start that names the parameters; the nodelet stays loaded.
  const DiagStatus bad = diag.next("badband/pose_aware_depth");
  EXPECT_EQ(bad.level, 2) << bad.message;
  EXPECT_NE(bad.str("model_error").find("obstacle_min_height_m"), std::string::npos) << bad.str("model_error");
  EXPECT_NE(bad.str("model_error").find("parameter error"), std::string::npos) << bad.str("model_error");

  // Subscribing only the new outputs is enough to start the nodelet (each output counts as a subscriber).
  OutputCollector depth(nh, "/camera", true, false);
  Collector<sensor_msgs::Image> colorized(nh, "/camera/depth/colorized");
  Collector<sensor_msgs::Image> rgb(nh, "/camera/depth/rgb");
  Collector<sensor_msgs::PointCloud2> color_points(nh, "/camera/depth/color_points");
  Collector<sensor_msgs::PointCloud2> obstacles(nh, "/camera/depth/obstacles");
  Collector<sensor_msgs::LaserScan> scan(nh, "/camera/scan");
  OutputCollector depth_rgbonly(nh, "/rgbonly", true, false);
  Collector<sensor_msgs::PointCloud2> obstacles_rgbonly(nh, "/rgbonly/depth/obstacles");
  Collector<sensor_msgs::LaserScan> scan_rgbonly(nh, "/rgbonly/scan");
  ASSERT_TRUE(waitUntil([&] { return pub.connected() && pub_rgbonly.connected(); }, 10.0)) << "inputs never subscribed";
  // point_cloud_xyzrgb subscribes depth/image and depth/rgb only once its cloud has a subscriber.
  ASSERT_TRUE(waitUntil([&] {
    const auto a = topicSubscribers("/camera/depth/rgb");
    return std::find(a.begin(), a.end(), "/camera/depth_manager") != a.end();
  }, 10.0)) << "point_cloud_xyzrgb never subscribed /camera/depth/rgb";
  ros::WallDuration(0.3).sleep();

  const SyntheticCamera cam("interiornet", false, 80, 48, 12.0);
  const CameraIntrinsics& k = cam.intrinsics();
  const CameraPose fixed{80 * kDeg, 10 * kDeg, 1.2};
  const Eigen::Matrix3d R_level_cam = levelFromCameraRotation(fixed);
  const std::string level = std::string(kOptical) + "_level";
  const ros::Time t0 = ros::Time::now();
  ObstacleBand band;  // the defaults: 0.1 - 1.8 m
  int frames = 0, nan_pixels = 0, band_points = 0;
  for (int i = 0; i < 5; ++i) {
    const double t = 0.5 + 1.7 * i;
    const SyntheticFrame f = cam.frame(t);
    const ros::Time stamp = t0 + ros::Duration(t);
    const std_msgs::Header h = header(stamp);
    const sensor_msgs::ImagePtr img = imageMsg(f.rgb, h);
    pub.publish(img, infoMsg(k, h));
    pub_rgbonly.publish(img, infoMsg(k, h));
    OutputCollector::Depth d;
    ASSERT_TRUE(waitUntil([&] {
      return depth.depthAt(stamp, &d) && colorized.at(stamp) && rgb.at(stamp) && color_points.at(stamp) &&
             obstacles.at(stamp) && scan.at(stamp);
    }, 10.0)) << "frame " << i << " incomplete; rosout:\n" << rosout.dump();
    ++frames;
    const cv::Mat z = depthMat(*d.image);
    const std_msgs::Header& dh = d.image->header;

    // depth/colorized: bgr8, depth/image's header and size, turbo over [1, 6] m, NaN black.
    const auto c = colorized.at(stamp);
    EXPECT_EQ(c->header.frame_id, dh.frame_id);
    EXPECT_EQ(c->header.seq, dh.seq);
    EXPECT_EQ(c->encoding, "bgr8");
    ASSERT_EQ(c->width, d.image->width);
    ASSERT_EQ(c->height, d.image->height);
    ASSERT_EQ(c->step, c->width * 3);
    const cv::Mat expected = colorizeDepth(z, 1.0, 6.0);
    int mismatched = 0, black_nan = 0, nan_here = 0;
    for (int v = 0; v < z.rows; ++v) {
      for (int u = 0; u < z.cols; ++u) {
        const std::uint8_t* px = &c->data[static_cast<std::size_t>(v) * c->step + 3 * u];
        const cv::Vec3b e = expected.at<cv::Vec3b>(v, u);
        if (px[0] != e[0] || px[1] != e[1] || px[2] != e[2]) ++mismatched;
        if (std::isnan(z.at<float>(v, u))) {
          ++nan_here;
          black_nan += px[0] == 0 && px[1] == 0 && px[2] == 0;
        }
      }
    }
    EXPECT_EQ(mismatched, 0);
    EXPECT_EQ(nan_here, 2 * 8 * 48);  // 80 wide, crop to 64: 8 NaN columns on each side
    EXPECT_EQ(black_nan, nan_here);
    nan_pixels += nan_here;

    // depth/rgb: depth/image's header, the input's colour at the same size.
    const auto r = rgb.at(stamp);
    EXPECT_EQ(r->header.frame_id, dh.frame_id);
    EXPECT_EQ(r->width, d.image->width);
    EXPECT_EQ(r->height, d.image->height);
    EXPECT_EQ(r->encoding, "rgb8");
    EXPECT_EQ(r->data, img->data);

    // point_cloud_xyzrgb: organised, each finite point carries its pixel's colour from depth/rgb.
    const auto pc = color_points.at(stamp);
    ASSERT_EQ(pc->width, d.image->width);
    ASSERT_EQ(pc->height, d.image->height);
    sensor_msgs::PointCloud2ConstIterator<float> px(*pc, "x");
    sensor_msgs::PointCloud2ConstIterator<std::uint8_t> prgb(*pc, "rgb");
    int coloured = 0, wrong_colour = 0;
    for (int p = 0; p < z.rows * z.cols; ++p, ++px, ++prgb) {
      if (!std::isfinite(px[0])) continue;
      const std::uint8_t* in = &img->data[3 * p];  // R, G, B; the cloud stores B, G, R
      ++coloured;
      if (prgb[2] != in[0] || prgb[1] != in[1] || prgb[0] != in[2]) ++wrong_colour;
    }
    EXPECT_EQ(coloured, 64 * 48);
    EXPECT_EQ(wrong_colour, 0);

    // depth/obstacles and scan: in the level frame, the core's band of the published depth.
    std::vector<Eigen::Vector3f> pts;
    VirtualScan vs;
    band.compute(z, k, fixed, &pts, &vs);
    const auto ob = obstacles.at(stamp);
    EXPECT_EQ(ob->header.frame_id, level);
    ASSERT_EQ(ob->width * ob->height, pts.size());
    sensor_msgs::PointCloud2ConstIterator<float> ox(*ob, "x");
    double worst = 0.0;
    for (std::size_t p = 0; p < pts.size(); ++p, ++ox) {
      worst = std::max(worst, static_cast<double>((Eigen::Vector3f(ox[0], ox[1], ox[2]) - pts[p]).norm()));
      // Height above the floor from the optical-frame geometry alone: h - g . p_cam.
      const Eigen::Vector3d p_cam = R_level_cam.transpose() * Eigen::Vector3d(ox[0], ox[1], ox[2]);
      const double height = fixed.height - gravityFromPitchRoll(fixed.pitch, fixed.roll).dot(p_cam);
      EXPECT_GE(height, 0.1 - 1e-4);
      EXPECT_LE(height, 1.8 + 1e-4);
    }
    EXPECT_LT(worst, 1e-6);
    band_points += static_cast<int>(pts.size());
    const auto sc = scan.at(stamp);
    EXPECT_EQ(sc->header.frame_id, level);
    EXPECT_FLOAT_EQ(sc->angle_min, vs.angle_min);
    EXPECT_FLOAT_EQ(sc->angle_increment, vs.angle_increment);
    EXPECT_FLOAT_EQ(sc->range_max, 10.0f);
    EXPECT_EQ(sc->ranges, vs.ranges);
    // floor(field of view * fx) = floor(2 atan(40 / 72) * 72) = 73 bins.
    EXPECT_EQ(sc->ranges.size(), 73u);

    // The level frame on tf at the stamp, from the prior alone (no tf was published by anyone else).
    geometry_msgs::TransformStamped t_cl;
    ASSERT_TRUE(waitUntil([&] { return tf_buffer.canTransform(kOptical, level, stamp); }, 5.0));
    t_cl = tf_buffer.lookupTransform(kOptical, level, stamp);
    const Eigen::Quaterniond q(t_cl.transform.rotation.w, t_cl.transform.rotation.x, t_cl.transform.rotation.y,
                               t_cl.transform.rotation.z);
    EXPECT_LT((q.toRotationMatrix() - R_level_cam.transpose()).norm(), 1e-9);
    EXPECT_EQ(t_cl.transform.translation.x, 0.0);
    EXPECT_EQ(t_cl.transform.translation.z, 0.0);
  }
  EXPECT_EQ(frames, 5);
  EXPECT_GT(nan_pixels, 0);
  EXPECT_GT(band_points, 0);  // the tiny model's depth (1-10 m) crosses the band at pitch 80 deg

  // RGB-only: depth is published, obstacles and scan are not, and the diagnostics say why.
  // Its frames were published at the pace of the first nodelet: under load the one-slot hand-off may
  // drop some (newest kept), so depth is required, not all five.
  ASSERT_TRUE(waitUntil([&] { return depth_rgbonly.depthCount() >= 1; }, 10.0)) << rosout.dump();
  ros::WallDuration(0.5).sleep();
  EXPECT_EQ(obstacles_rgbonly.count(), 0u);
  EXPECT_EQ(scan_rgbonly.count(), 0u);
  const DiagStatus ro = diag.next("rgbonly/pose_aware_depth");
  EXPECT_NE(ro.str("obstacles_scan_status").find("RGB-only"), std::string::npos) << ro.str("obstacles_scan_status");
  EXPECT_EQ(ro.num("obstacles_published"), 0.0);
  const DiagStatus cs = diag.next("camera/pose_aware_depth");
  EXPECT_GE(cs.num("obstacles_published"), 5.0);
  EXPECT_GE(cs.num("colorized_published"), 5.0);
  EXPECT_EQ(cs.str("level_frame"), level);
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "nodelet_outputs"); }
