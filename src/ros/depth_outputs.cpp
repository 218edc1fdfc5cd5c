#include "pose_aware_depth/ros/depth_outputs.h"

#include <chrono>
#include <cmath>
#include <cstring>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_ros/transform_broadcaster.h>

#include "pose_aware_depth/core/outputs/depth_colormap.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {

namespace {

sensor_msgs::ImagePtr matToMsg(const cv::Mat& m, const std::string& encoding, const std_msgs::Header& header) {
  sensor_msgs::ImagePtr msg(new sensor_msgs::Image);
  msg->header = header;
  msg->height = static_cast<std::uint32_t>(m.rows);
  msg->width = static_cast<std::uint32_t>(m.cols);
  msg->encoding = encoding;
  msg->is_bigendian = 0;
  msg->step = static_cast<std::uint32_t>(m.cols * m.elemSize());
  msg->data.resize(static_cast<std::size_t>(msg->step) * m.rows);
  for (int v = 0; v < m.rows; ++v) {
    std::memcpy(&msg->data[static_cast<std::size_t>(v) * msg->step], m.ptr(v), msg->step);
  }
  return msg;
}

}  // namespace

DepthOutputs::DepthOutputs() = default;
DepthOutputs::~DepthOutputs() = default;

std::string DepthOutputs::readParameters(ros::NodeHandle& pnh) {
  DepthOutputsConfig& c = config_;
  pnh.param("colorized_min_m", c.colorized_min_m, 1.0);
  pnh.param("colorized_max_m", c.colorized_max_m, 6.0);
  pnh.param("obstacle_min_height_m", c.band.min_height_m, 0.1);
  pnh.param("obstacle_max_height_m", c.band.max_height_m, 1.8);
  pnh.param("scan_range_max_m", c.band.range_max_m, 10.0);
  pnh.param<std::string>("level_frame", c.level_frame, "");
  c.level_frame = ros_conv::tfFrameId(c.level_frame);
  std::string p = colorizeRangeProblem(c.colorized_min_m, c.colorized_max_m);
  if (p.empty()) p = c.band.problem();
  if (!p.empty()) return p;
  band_ = std::make_shared<ObstacleBand>(c.band);
  return "";
}

std::string DepthOutputs::setTunables(double colorized_min_m, double colorized_max_m, double obstacle_min_height_m,
                                      double obstacle_max_height_m) {
  std::string p = colorizeRangeProblem(colorized_min_m, colorized_max_m);
  ObstacleBandParams band;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    band = config_.band;
  }
  band.min_height_m = obstacle_min_height_m;
  band.max_height_m = obstacle_max_height_m;
  if (p.empty()) p = band.problem();
  if (!p.empty()) return p;
  auto next = std::make_shared<ObstacleBand>(band);
  std::lock_guard<std::mutex> lock(mutex_);
  config_.colorized_min_m = colorized_min_m;
  config_.colorized_max_m = colorized_max_m;
  config_.band = band;
  band_ = next;
  return "";
}

DepthOutputsConfig DepthOutputs::config() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return config_;
}

void DepthOutputs::advertise(ros::NodeHandle& nh, image_transport::ImageTransport& it,
                             const image_transport::SubscriberStatusCallback& it_cb,
                             const ros::SubscriberStatusCallback& ros_cb) {
  pub_colorized_ = it.advertise("depth/colorized", 1, it_cb, it_cb);
  pub_rgb_ = it.advertise("depth/rgb", 1, it_cb, it_cb);
  pub_obstacles_ = nh.advertise<sensor_msgs::PointCloud2>("depth/obstacles", 1, ros_cb, ros_cb);
  pub_scan_ = nh.advertise<sensor_msgs::LaserScan>("scan", 1, ros_cb, ros_cb);
  tf_broadcaster_.reset(new tf2_ros::TransformBroadcaster());
  advertised_ = true;
}

bool DepthOutputs::anySubscribed() const {
  if (!advertised_) return false;
  return pub_colorized_.getNumSubscribers() > 0 || pub_rgb_.getNumSubscribers() > 0 ||
         pub_obstacles_.getNumSubscribers() > 0 || pub_scan_.getNumSubscribers() > 0;
}

std::string DepthOutputs::levelFrameFor(const std::string& optical_frame) const {
  return config_.level_frame.empty() ? optical_frame + "_level" : config_.level_frame;
}

void DepthOutputs::publish(const sensor_msgs::ImageConstPtr& image, const FrameInput& in, const FrameResult& r,
                           const std_msgs::Header& header) {
  if (!advertised_ || r.depth.empty()) return;
  const CameraIntrinsics& k = r.intrinsics;

  if (pub_colorized_.getNumSubscribers() > 0) {
    double lo = 0.0, hi = 0.0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      lo = config_.colorized_min_m;
      hi = config_.colorized_max_m;
    }
    pub_colorized_.publish(matToMsg(colorizeDepth(r.depth, lo, hi),
                                    sensor_msgs::image_encodings::BGR8, header));
    std::lock_guard<std::mutex> lock(mutex_);
    ++colorized_published_;
  }

  if (pub_rgb_.getNumSubscribers() > 0) {
    const bool same_size = k.width == in.rgb.cols && k.height == in.rgb.rows;
    if (same_size && (image->encoding == sensor_msgs::image_encodings::RGB8 ||
                      image->encoding == sensor_msgs::image_encodings::BGR8) &&
        image->header.stamp == header.stamp && image->header.frame_id == header.frame_id) {
      pub_rgb_.publish(image);  // the input itself: no copy inside a nodelet manager
    } else if (same_size) {
      pub_rgb_.publish(matToMsg(in.rgb, sensor_msgs::image_encodings::RGB8, header));
    } else {
      // output_resolution model: the model's centre crop, resized as the depth was (pixel-centre aligned).
      ModelInputSpec spec;
      spec.width = k.width;
      spec.height = k.height;
      const ModelGeometry g = modelGeometry(in.intrinsics, spec);
      cv::Mat small;
      cv::resize(in.rgb(cv::Rect(g.crop.x, g.crop.y, g.crop.width, g.crop.height)), small,
                 cv::Size(k.width, k.height), 0, 0, cv::INTER_AREA);
      pub_rgb_.publish(matToMsg(small, sensor_msgs::image_encodings::RGB8, header));
    }
    std::lock_guard<std::mutex> lock(mutex_);
    ++rgb_published_;
  }

  const PosePriorInfo& p = r.prior;
  if (!std::isfinite(p.pitch) || !std::isfinite(p.roll) || !std::isfinite(p.height)) return;  // no pose
  const CameraPose pose{p.pitch, p.roll, p.height};
  const std::string optical = ros_conv::tfFrameId(header.frame_id);  // tf2 rejects a leading '/'
  const std::string level = levelFrameFor(optical);

  // optical -> level: rotation only (the level frame sits at the camera centre).
  const Eigen::Quaterniond q_cam_level(levelFromCameraRotation(pose).transpose());
  geometry_msgs::TransformStamped t;
  t.header.stamp = header.stamp;
  t.header.frame_id = optical;
  t.child_frame_id = level;
  t.transform.rotation.x = q_cam_level.x();
  t.transform.rotation.y = q_cam_level.y();
  t.transform.rotation.z = q_cam_level.z();
  t.transform.rotation.w = q_cam_level.w();
  if (!optical.empty()) tf_broadcaster_->sendTransform(t);

  const bool want_cloud = pub_obstacles_.getNumSubscribers() > 0;
  const bool want_scan = pub_scan_.getNumSubscribers() > 0;
  if (!want_cloud && !want_scan) return;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Eigen::Vector3f> pts;
  VirtualScan scan;
  std::shared_ptr<ObstacleBand> band;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    band = band_;
  }
  band->compute(r.depth, k, pose, want_cloud ? &pts : nullptr, want_scan ? &scan : nullptr);
  const double band_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std_msgs::Header lh = header;
  lh.frame_id = level;
  if (want_cloud) {
    sensor_msgs::PointCloud2Ptr cloud(new sensor_msgs::PointCloud2);
    cloud->header = lh;
    sensor_msgs::PointCloud2Modifier mod(*cloud);
    mod.setPointCloud2FieldsByString(1, "xyz");
    mod.resize(pts.size());
    cloud->height = 1;
    cloud->width = static_cast<std::uint32_t>(pts.size());
    cloud->is_dense = true;
    sensor_msgs::PointCloud2Iterator<float> x(*cloud, "x"), y(*cloud, "y"), z(*cloud, "z");
    for (const Eigen::Vector3f& q : pts) {
      *x = q.x();
      *y = q.y();
      *z = q.z();
      ++x;
      ++y;
      ++z;
    }
    pub_obstacles_.publish(cloud);
  }
  if (want_scan) {
    sensor_msgs::LaserScanPtr s(new sensor_msgs::LaserScan);
    s->header = lh;
    s->angle_min = scan.angle_min;
    s->angle_max = scan.angle_max;
    s->angle_increment = scan.angle_increment;
    s->time_increment = 0.0f;  // all bearings from one exposure
    s->scan_time = 0.0f;
    s->range_min = scan.range_min;
    s->range_max = scan.range_max;
    s->ranges = std::move(scan.ranges);
    pub_scan_.publish(s);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (want_cloud) ++obstacles_published_;
  if (want_scan) ++scans_published_;
  obstacle_points_last_ = pts.size();
  band_ms_last_ = band_ms;
  level_frame_last_ = level;
}

void DepthOutputs::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat, bool uses_pose) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!uses_pose) {
    stat.add("obstacles_scan_status",
             "not published: the model takes no pose (RGB-only), so heights above the floor are unknown; "
             "use a pose-aware model (CPP or naive) with an IMU, tf, fixed or predicted pose");
  } else {
    stat.add("obstacles_scan_status", "published while subscribed, in the level frame");
  }
  stat.add("level_frame", level_frame_last_.empty() ? levelFrameFor("<image frame_id>") : level_frame_last_);
  stat.add("obstacle_band_m", std::to_string(config_.band.min_height_m) + " - " +
                                  std::to_string(config_.band.max_height_m));
  stat.add("colorized_published", colorized_published_);
  stat.add("rgb_published", rgb_published_);
  stat.add("obstacles_published", obstacles_published_);
  stat.add("scans_published", scans_published_);
  stat.add("obstacle_points", obstacle_points_last_);
  stat.add("obstacle_band_ms", band_ms_last_);
}

}  // namespace pose_aware_depth
