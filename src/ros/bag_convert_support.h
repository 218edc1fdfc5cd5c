#pragma once
// Private to bag_to_dataset.cpp: the small pieces of a bag conversion (topic names, stamps, warnings
// counted by kind, stamp pairing, camera motion between frames).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <ros/time.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {
namespace bag_convert {

inline std::string slashed(const std::string& topic) { return topic.empty() || topic[0] == '/' ? topic : "/" + topic; }

inline std::string fixedText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

inline std::string stampText(const ros::Time& t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", t.toSec());
  return buf;
}

/// Each kind of warning once (the sink sees the first), with a count.
class Warnings {
 public:
  explicit Warnings(std::function<void(const std::string&)> sink) : sink_(std::move(sink)) {}
  void add(const std::string& kind, const std::string& text) {
    auto it = seen_.find(kind);
    if (it != seen_.end()) {
      ++it->second.second;
      return;
    }
    order_.push_back(kind);
    seen_[kind] = {text, 1};
    if (sink_) sink_(text);
  }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    for (const std::string& k : order_) {
      const auto& e = seen_.at(k);
      out.push_back(e.second > 1 ? e.first + " [" + std::to_string(e.second) + " times]" : e.first);
    }
    return out;
  }

 private:
  std::function<void(const std::string&)> sink_;
  std::map<std::string, std::pair<std::string, std::int64_t>> seen_;
  std::vector<std::string> order_;
};

/// The entry with the stamp nearest to t within tol, or end().
template <class Map>
typename Map::iterator nearestStamp(Map& m, const ros::Time& t, double tol) {
  auto best = m.end();
  double best_dt = tol;
  const ros::Time lo = t.toSec() > tol ? t - ros::Duration(tol) : ros::Time(0, 0);
  for (auto it = m.lower_bound(lo); it != m.end() && it->first <= t + ros::Duration(tol); ++it) {
    const double dt = std::abs((it->first - t).toSec());
    if (dt <= best_dt) {
      best_dt = dt;
      best = it;
    }
  }
  return best;
}

/// A colour or depth message of either type (one of the pointers is set).
struct ImageMsg {
  sensor_msgs::ImageConstPtr raw;
  sensor_msgs::CompressedImageConstPtr compressed;
  const std_msgs::Header& header() const { return raw ? raw->header : compressed->header; }
};

/// Angle (deg) and distance (m) between two camera poses.
struct Motion {
  bool from_tf = false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // gravity_frame <- camera (from_tf)
  CameraPose prior;
};

inline void motionBetween(const Motion& a, const Motion& b, double* deg, double* m) {
  if (a.from_tf && b.from_tf) {
    const Eigen::AngleAxisd d(a.T.linear().transpose() * b.T.linear());
    *deg = std::abs(d.angle()) * 180.0 / M_PI;
    *m = (a.T.translation() - b.T.translation()).norm();
    return;
  }
  const Eigen::Vector3d ga = gravityFromPitchRoll(a.prior.pitch, a.prior.roll);
  const Eigen::Vector3d gb = gravityFromPitchRoll(b.prior.pitch, b.prior.roll);
  *deg = std::acos(std::max(-1.0, std::min(1.0, ga.dot(gb)))) * 180.0 / M_PI;
  *m = std::abs(a.prior.height - b.prior.height);
}

inline bool hasBagMagic(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char buf[13] = {0};
  f.read(buf, 13);
  return f.gcount() == 13 && std::memcmp(buf, "#ROSBAG V2.0\n", 13) == 0;
}

}  // namespace bag_convert
}  // namespace pose_aware_depth
