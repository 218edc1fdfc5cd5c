// padepth floor: pitch, roll and height of one RGB-D frame from its depth (floor_estimator.h).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/floor_estimator.h"

namespace pose_aware_depth {
namespace {

constexpr double kDeg = 180.0 / M_PI;
/// How many times more floor inliers the upside-down reading must find before the image is called
/// upside down (an upright view: the ceiling, if in view, is found as a weaker plane the other way).
constexpr double kUpsideDownSupportFactor = 2.0;

cv::Mat readDepthFile(const std::string& path, double scale) {
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".npy") {
    const std::vector<cv::Mat> planes = readNpy(path);
    if (planes.size() != 1) throw InputError(path + ": expected one H x W plane of depth in metres");
    return planes[0];
  }
  if (ext != ".png") throw InputError(path + ": depth must be a 16-bit .png or a float32 .npy (metres)");
  cv::Mat raw;
  try {
    raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": cannot decode (" + e.what() + ")");
  }
  if (raw.empty()) throw InputError(path + ": missing or not an image");
  if (raw.type() != CV_16UC1) throw InputError(path + ": expected a 16-bit single-channel depth PNG");
  cv::Mat m(raw.size(), CV_32FC1);
  for (int r = 0; r < raw.rows; ++r)
    for (int c = 0; c < raw.cols; ++c) {
      const std::uint16_t v = raw.at<std::uint16_t>(r, c);
      m.at<float>(r, c) = v == 0 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(v * scale);
    }
  return m;
}

int runFloor(const std::vector<std::string>& args) {
  cli::ArgParser p("floor",
                   "Estimate the camera's pitch, roll and height above the floor from one depth image (the floor "
                   "estimator: lowest well-supported horizontal plane, robust to tables and counters).");
  p.option("depth", "FILE", "depth image: 16-bit PNG (see --depth-scale; 0 = invalid) or float32 .npy in metres "
           "(NaN = invalid)", "", true);
  p.option("depth-scale", "S", "metres per PNG unit: 0.001 for millimetres (7-Scenes, ScanNet, dataset folders), "
           "0.0002 for TUM", "0.001");
  p.option("fx", "F", "focal length along u, pixels", "", true);
  p.option("fy", "F", "focal length along v, pixels (default: --fx)");
  p.option("cx", "X", "principal point column, pixels (default: (W - 1) / 2)");
  p.option("cy", "Y", "principal point row, pixels (default: (H - 1) / 2)");
  p.option("seed", "N", "seed of the estimator's sampling", "1");
  p.epilog(
      "Prints pitch (deg, 90 = level), roll (deg, + = right side down) and height (m) with 1-sigma\n"
      "uncertainties from the fit, the floor's inliers and residual. The camera's image 'up' (-y) must be\n"
      "within 75 deg of true up; a view without floor is refused.\n\n"
      "example:\n"
      "  padepth floor --depth frame-000000.depth.png --fx 585 --cx 320 --cy 240");
  if (!p.parse(args)) return 0;
  const double scale = p.num("depth-scale");
  if (!(scale > 0)) throw cli::UsageError("--depth-scale must be positive");
  const cv::Mat depth = readDepthFile(p.str("depth"), scale);
  CameraIntrinsics k;
  k.width = depth.cols;
  k.height = depth.rows;
  k.fx = p.num("fx");
  k.fy = p.isSet("fy") ? p.num("fy") : k.fx;
  if (!(k.fx > 0) || !(k.fy > 0)) throw cli::UsageError("--fx and --fy must be positive");
  k.cx = p.isSet("cx") ? p.num("cx") : (k.width - 1) / 2.0;
  k.cy = p.isSet("cy") ? p.num("cy") : (k.height - 1) / 2.0;
  // A principal point more than an image side away from the image is not a camera's: mixed-up units
  // or another image's intrinsics.
  if (k.cx < -k.width || k.cx > 2.0 * k.width) {
    throw cli::UsageError("--cx " + std::to_string(k.cx) + " lies far outside the " + std::to_string(k.width) +
                          "-pixel-wide image (allowed -W .. 2W); give the principal point column in pixels of "
                          "this depth image");
  }
  if (k.cy < -k.height || k.cy > 2.0 * k.height) {
    throw cli::UsageError("--cy " + std::to_string(k.cy) + " lies far outside the " + std::to_string(k.height) +
                          "-pixel-high image (allowed -H .. 2H); give the principal point row in pixels of "
                          "this depth image");
  }
  FloorEstimatorOptions o;
  o.seed = static_cast<std::uint64_t>(p.integer64("seed"));
  o.manual_fix = "this view shows no usable floor; use a frame where the floor is in view";
  FloorEstimate e;
  std::string upright_error;
  try {
    e = estimateFloorSingleFrame(depth, k, o);
  } catch (const InputError& err) {
    upright_error = err.what();
  }
  // The estimator trusts the image's up (-y) to within 75 deg. An upside-down image breaks that and
  // would give a confident wrong pose (a ceiling taken for the floor): look with the image's down as
  // the hint too, and refuse when that finds a floor with far more support.
  FloorEstimatorOptions flipped = o;
  flipped.up_hint = Eigen::Vector3d(0.0, 1.0, 0.0);
  int flipped_inliers = 0;
  try {
    flipped_inliers = estimateFloorSingleFrame(depth, k, flipped).inliers;
  } catch (const InputError&) {
    flipped_inliers = 0;
  }
  const int upright_inliers = upright_error.empty() ? e.inliers : 0;
  if (flipped_inliers > kUpsideDownSupportFactor * std::max(1, upright_inliers)) {
    throw InputError(p.str("depth") + ": the image looks upside down (or shows far more ceiling than floor): taking "
                     "its bottom edge as up finds a floor with " +
                     std::to_string(flipped_inliers) + " inliers, its top edge " + std::to_string(upright_inliers) +
                     " (the estimator needs the image's up within 75 deg of true up); rotate the image by 180 deg "
                     "(and the principal point with it: cx' = W - 1 - cx, cy' = H - 1 - cy)");
  }
  if (!upright_error.empty()) throw InputError(p.str("depth") + ": " + upright_error);
  const CameraPose pose = poseFromFloor(e, Eigen::Isometry3d::Identity());
  const CameraPose sigma = poseSigmaFromFloor(e, Eigen::Isometry3d::Identity());
  std::cout << std::fixed << std::setprecision(2) << "pitch " << pose.pitch * kDeg << " +- " << sigma.pitch * kDeg
            << " deg\nroll " << pose.roll * kDeg << " +- " << sigma.roll * kDeg << " deg\n"
            << std::setprecision(3) << "height " << pose.height << " +- " << sigma.height << " m\n"
            << "floor: " << e.inliers << " inliers, residual " << e.residual_m * 1000.0 << " mm, "
            << e.planes.size() << " horizontal plane(s); up in the camera frame (" << std::setprecision(4)
            << e.up.x() << ", " << e.up.y() << ", " << e.up.z() << ")\n";
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("floor", "pitch, roll and height of one depth frame from its floor", runFloor);

}  // namespace pose_aware_depth
