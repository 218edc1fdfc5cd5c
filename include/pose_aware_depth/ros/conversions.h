#pragma once
// Conversions between ROS messages and the core / inference types, with the input checks the nodelet
// and `padepth bag-eval` share. No formula lives here: pose, CPP and resize maths are the core's.
//
// Every check that can fail returns an InputProblem instead of throwing, because a bad message must
// cost one frame and a throttled warning, never the node: `what` says what is wrong with the message,
// `fix` what the user can do about it. The caller adds the topic name.
#include <cstddef>
#include <cstdint>
#include <string>

#include <Eigen/Geometry>
#include <geometry_msgs/TransformStamped.h>
#include <opencv2/core.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <std_msgs/Header.h>

#include "pose_aware_depth/PosePrior.h"
#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"
#include "pose_aware_depth/core/synth/imu_simulation.h"
#include "pose_aware_depth/ros/frame_pipeline.h"

namespace pose_aware_depth {
namespace ros_conv {

/// Why an input message could not be used. Empty `what` means no problem.
struct InputProblem {
  std::string what;  ///< e.g. "unsupported encoding '16UC1'"
  std::string fix;   ///< e.g. "publish rgb8, bgr8, rgba8, bgra8 or mono8 (image_proc debayers raw images)"
  bool ok() const { return what.empty(); }
};

/// sensor_msgs/Imu -> the core's ImuMeasurement (no checks: the estimator rejects and counts bad
/// samples). has_orientation = orientation_covariance[0] != -1 (REP 145: -1 marks "no orientation");
/// geometry_msgs stores quaternions (x, y, z, w), Eigen's constructor takes (w, x, y, z).
ImuMeasurement imuFromMsg(const sensor_msgs::Imu& msg);

/// The rectified colour image as CV_8UC3 in R, G, B order (the predictor's input). Accepts rgb8, bgr8,
/// rgba8, bgra8 and mono8. For rgb8 the result shares the message's buffer (read only: keep `msg`
/// alive while `rgb` is used); the others are converted into a new buffer.
InputProblem rgbFromImage(const sensor_msgs::ImageConstPtr& msg, cv::Mat* rgb);

/// What a camera_info says about the image it belongs to.
struct CameraInfoResult {
  InputProblem problem;         ///< not ok: the frame cannot be used
  CameraIntrinsics intrinsics;  ///< valid when problem.ok()
  bool distortion_nonzero = false;  ///< D has a non-zero entry: warn (the image may be unrectified)
  bool used_projection = false;     ///< intrinsics taken from P (rectified), not K
};

/// Checks a camera_info against the image size it came with and extracts the pinhole intrinsics.
/// Rejected: a size unlike the image's, binning or an ROI (not supported), a zero or non-finite fx,
/// fy or non-finite cx, cy in K (or in P where P is set). Intrinsics: those of P when P is set (its
/// fx, fy non-zero; the intrinsics of a rectified image, as image_geometry uses them), else K's.
/// Non-zero distortion is not an error (image_proc's image_rect comes with the raw camera's D) but is
/// reported so the caller can warn that unrectified images give wrong depth.
CameraInfoResult intrinsicsFromCameraInfo(const sensor_msgs::CameraInfo& info, int image_width,
                                          int image_height);

/// Depth (CV_32FC1, metres, NaN invalid) as a 32FC1 image with the given header (REP 118). Copies.
sensor_msgs::ImagePtr depthToMsg(const cv::Mat& depth_m, const std_msgs::Header& header);

/// A CameraInfo for a rectified image with these intrinsics: K and P from them, D all zero
/// (plumb_bob), R identity, width and height from the intrinsics, no binning or ROI.
sensor_msgs::CameraInfoPtr cameraInfoFor(const CameraIntrinsics& intrinsics, const std_msgs::Header& header);

/// The PosePrior message for a prior (same field meanings; the source enums share their numbers).
PosePrior posePriorToMsg(const PosePriorInfo& prior, const std_msgs::Header& header);

/// A simulated IMU sample as sensor_msgs/Imu at `stamp` in `frame_id`: angular velocity (rad/s) and
/// specific force (m/s^2); with_orientation: its world <- imu orientation (covariance 1e-4), else
/// none (orientation_covariance[0] = -1, REP 145). Other covariances zero (unknown).
sensor_msgs::Imu imuToMsg(const ImuSample& sample, const ros::Time& stamp, const std::string& frame_id,
                          bool with_orientation);

/// T_parent_child as the tf message parent -> child at `stamp`.
geometry_msgs::TransformStamped transformMsg(const Eigen::Isometry3d& T_parent_child, const std::string& parent,
                                             const std::string& child, const ros::Time& stamp);

/// The message types read from bags (bag-eval) in serialized form.
enum class WireType { kImage, kCameraInfo, kImu, kTfMessage };

/// Checks that a serialized message of this type is well-formed enough to decode: every length
/// prefix (strings, arrays) fits in the bytes that follow, and the message ends where the type does.
/// ROS's deserializer resizes each array to its declared length before it checks that the bytes are
/// there, so a corrupt or hostile 20-byte message could otherwise allocate 4 GB per field. Empty when
/// fine, else what is wrong ("data: length 4000000000 but 12 bytes left").
std::string wireProblem(WireType type, const std::uint8_t* data, std::size_t size);

/// wireProblem, then ros::serialization's decoding of `data` into *msg (Image, CameraInfo, Imu or
/// tf2_msgs/TFMessage). False with a reason for a message that does not decode.
template <class M>
bool decodeMessage(WireType type, const std::uint8_t* data, std::size_t size, M* msg, std::string* why);

/// Frame id without a leading '/' (tf2 rejects those; old drivers still send them).
std::string tfFrameId(const std::string& frame_id);

}  // namespace ros_conv

/// Ground-truth depth message to CV_32FC1 metres, NaN invalid: 32FC1 (metres; copied, byte order
/// fixed) or 16UC1 / mono16 (millimetres, 0 invalid, REP 118; via the core's depthFromMillimetres).
/// False with a reason (`why`) for another encoding or an inconsistent step / data size.
bool depthGroundTruthFromMsg(const sensor_msgs::Image& msg, cv::Mat* depth_m, std::string* why);

}  // namespace pose_aware_depth
