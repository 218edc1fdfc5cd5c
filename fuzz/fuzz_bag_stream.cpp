// libFuzzer target: the message stream bag-eval reads from a bag. The input is a sequence of records
// (1 byte type: image, camera_info, imu, tf; 4 bytes little-endian length; that many bytes of the
// serialized message), each decoded as bag-eval decodes bag messages (ros_conv::decodeMessage, which
// checks every length before ROS's deserializer allocates) and fed to the same conversions and to a
// tf2 buffer. A corrupt bag may cost messages, never the process.
#include <cstring>

#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"
#include "pose_aware_depth/ros/conversions.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pose_aware_depth;
  using ros_conv::WireType;
  tf2::BufferCore buffer(ros::Duration(10.0));
  ImuGravityEstimator imu;
  sensor_msgs::ImageConstPtr last_image;
  std::size_t at = 0;
  while (at + 5 <= size) {
    const std::uint8_t kind = data[at] % 4;
    std::uint32_t len = 0;
    std::memcpy(&len, data + at + 1, 4);
    at += 5;
    const std::size_t n = std::min<std::size_t>(len, size - at);
    const std::uint8_t* msg = data + at;
    at += n;
    std::string why;
    if (kind == 0) {
      sensor_msgs::ImagePtr img(new sensor_msgs::Image);
      if (!ros_conv::decodeMessage(WireType::kImage, msg, n, img.get(), &why)) continue;
      cv::Mat rgb, depth;
      ros_conv::rgbFromImage(img, &rgb);
      depthGroundTruthFromMsg(*img, &depth, &why);
      last_image = img;
    } else if (kind == 1) {
      sensor_msgs::CameraInfo info;
      if (!ros_conv::decodeMessage(WireType::kCameraInfo, msg, n, &info, &why)) continue;
      if (last_image) {
        ros_conv::intrinsicsFromCameraInfo(info, static_cast<int>(last_image->width), static_cast<int>(last_image->height));
      }
    } else if (kind == 2) {
      sensor_msgs::Imu m;
      if (!ros_conv::decodeMessage(WireType::kImu, msg, n, &m, &why)) continue;
      imu.add(ros_conv::imuFromMsg(m));
    } else {
      tf2_msgs::TFMessage tf;
      if (!ros_conv::decodeMessage(WireType::kTfMessage, msg, n, &tf, &why)) continue;
      for (geometry_msgs::TransformStamped x : tf.transforms) {
        x.header.frame_id = ros_conv::tfFrameId(x.header.frame_id);
        x.child_frame_id = ros_conv::tfFrameId(x.child_frame_id);
        // As bag-eval's feedTf: tf2 throws std::runtime_error for a stamp near the end of ros::Time's
        // range (cache pruning overflows); bag-eval counts it as a rejected transform.
        try {
          buffer.setTransform(x, "bag", false);
          buffer.lookupTransform(x.header.frame_id, x.child_frame_id, ros::Time(0));
        } catch (const tf2::TransformException&) {
        } catch (const std::runtime_error&) {
        }
      }
    }
  }
  return 0;
}
