// rostest: compressed colour input. The nodelet under test (image_transport: compressed) subscribes
// <image>/compressed (sensor_msgs/CompressedImage) + camera_info itself, pairs them by exact stamp and
// decodes with OpenCV; a second nodelet takes the same frames raw. Checks:
// - a PNG frame gives the same depth as the raw frame, bit for bit (lossless; same model and pose);
// - a JPEG frame (quality 95) gives depth close to the raw frame's (measured 0.002 m, bound 0.02 m);
// - a compressed image without a camera_info of its stamp gives no depth, the next paired one does;
// - undecodable bytes are counted and warned about (input_problem.bad_compressed_image), the
//   nodelet goes on with the next frame.
#include <cmath>

#include <gtest/gtest.h>
#include <sensor_msgs/CompressedImage.h>

#include "pose_aware_depth/ros/compressed_image.h"
#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;
const char* const kNode = "camera/pose_aware_depth";

/// Largest |a - b| over pixels finite in both; -1 if the finite masks differ.
double maxAbsDiff(const sensor_msgs::Image& a, const sensor_msgs::Image& b) {
  if (a.width != b.width || a.height != b.height || a.encoding != b.encoding) return -1.0;
  const float* pa = reinterpret_cast<const float*>(a.data.data());
  const float* pb = reinterpret_cast<const float*>(b.data.data());
  double m = 0.0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(a.width) * a.height; ++i) {
    if (std::isfinite(pa[i]) != std::isfinite(pb[i])) return -1.0;
    if (std::isfinite(pa[i])) m = std::max(m, std::abs(static_cast<double>(pa[i]) - pb[i]));
  }
  return m;
}

class NodeletCompressed : public ::testing::Test {
 protected:
  NodeletCompressed() : cam_("interiornet", false, 64, 48, 5.0), frame_(cam_.frame(1.5)), it_(nh_) {}

  void SetUp() override {
    raw_ = it_.advertise("/camera/color/image_raw", 10);
    compressed_ = nh_.advertise<sensor_msgs::CompressedImage>("/camera/color/image_raw/compressed", 10);
    info_ = nh_.advertise<sensor_msgs::CameraInfo>("/camera/color/camera_info", 10);
    out_.reset(new OutputCollector(nh_, "/camera"));
    out_raw_.reset(new OutputCollector(nh_, "/camera_raw"));
    ASSERT_TRUE(waitUntil([&] {
      return raw_.getNumSubscribers() > 0 && compressed_.getNumSubscribers() > 0 && info_.getNumSubscribers() >= 2;
    }, 60.0)) << "the nodelets never subscribed (raw " << raw_.getNumSubscribers() << ", compressed "
              << compressed_.getNumSubscribers() << ", camera_info " << info_.getNumSubscribers() << ")";
  }

  ros::Time nextStamp() { return ros::Time(2000.0) + ros::Duration(0.1 * ++sent_); }

  /// Sends the frame raw and compressed with one stamp, and the camera_info of `info_stamp`.
  void send(const ros::Time& stamp, const sensor_msgs::CompressedImagePtr& c, const ros::Time& info_stamp) {
    raw_.publish(imageMsg(frame_.rgb, header(stamp)));
    compressed_.publish(c);
    info_.publish(infoMsg(cam_.intrinsics(), header(info_stamp)));
  }

  /// Publishes (frame, raw + compressed) at `stamp` every 0.2 s until both depths arrived.
  bool sendUntilBoth(const ros::Time& stamp, const sensor_msgs::CompressedImagePtr& c, OutputCollector::Depth* dc,
                     OutputCollector::Depth* dr) {
    // The same stamp again is harmless: the second copy only reaches a synchroniser that already
    // paired the first (or has not yet, if the first was lost during connection).
    for (int i = 0; i < 50; ++i) {
      send(stamp, c, stamp);
      if (waitUntil([&] { return out_->depthAt(stamp, dc) && out_raw_->depthAt(stamp, dr); }, 0.2)) return true;
    }
    return false;
  }

  ros::NodeHandle nh_;
  SyntheticCamera cam_;
  SyntheticFrame frame_;
  image_transport::ImageTransport it_;
  image_transport::Publisher raw_;
  ros::Publisher compressed_, info_;
  std::unique_ptr<OutputCollector> out_, out_raw_;
  int sent_ = 0;
};

TEST_F(NodeletCompressed, PngEqualsRawAndJpegIsClose) {
  const ros::Time tp = nextStamp();
  OutputCollector::Depth dc, dr;
  ASSERT_TRUE(sendUntilBoth(tp, ros_conv::compressRgb(frame_.rgb, header(tp), ros_conv::ColourCodec::kPng), &dc, &dr))
      << "no depth for the PNG frame";
  EXPECT_EQ(dc.image->encoding, "32FC1");
  EXPECT_EQ(dc.image->width, 64u);
  EXPECT_EQ(dc.image->height, 48u);
  EXPECT_EQ(dc.image->header.frame_id, kOptical);
  EXPECT_EQ(dc.info->header.stamp, tp);
  EXPECT_EQ(maxAbsDiff(*dc.image, *dr.image), 0.0) << "PNG is lossless: the depth must equal the raw input's";

  const ros::Time tj = nextStamp();
  ASSERT_TRUE(sendUntilBoth(tj, ros_conv::compressRgb(frame_.rgb, header(tj), ros_conv::ColourCodec::kJpeg, 95), &dc, &dr))
      << "no depth for the JPEG frame";
  const double diff = maxAbsDiff(*dc.image, *dr.image);
  RecordProperty("jpeg_max_abs_diff_m", std::to_string(diff));
  EXPECT_GE(diff, 0.0) << "the valid-pixel masks differ";
  // Measured 0.0020 m (tiny untrained model, 64x48 frame, quality 95); bound 10x that.
  EXPECT_LT(diff, 0.02) << "JPEG q95 input moved the depth by more than the bound";
}

TEST_F(NodeletCompressed, ImageWithoutItsCameraInfoGivesNoDepth) {
  const ros::Time lonely = nextStamp();
  const ros::Time paired = nextStamp();
  OutputCollector::Depth dc, dr;
  // camera_info 10 ms off the image's stamp: the exact-stamp pairing must not use it.
  send(lonely, ros_conv::compressRgb(frame_.rgb, header(lonely), ros_conv::ColourCodec::kPng),
       lonely + ros::Duration(0.01));
  ASSERT_TRUE(sendUntilBoth(paired, ros_conv::compressRgb(frame_.rgb, header(paired), ros_conv::ColourCodec::kJpeg), &dc, &dr));
  EXPECT_FALSE(out_->depthAt(lonely, &dc)) << "depth for an image whose camera_info has another stamp";
}

TEST_F(NodeletCompressed, UndecodableBytesAreCountedAndTheNodeletGoesOn) {
  DiagnosticsWatcher diag(nh_);
  RosoutWatcher rosout(nh_);
  std::vector<ros::Time> bad;
  // Sent until the warning arrives here (the first ones may go before /rosout is connected; the
  // launch sets warn_period 0.05 s).
  ASSERT_TRUE(waitUntil([&] {
    bad.push_back(nextStamp());
    sensor_msgs::CompressedImagePtr garbage(new sensor_msgs::CompressedImage);
    garbage->header = header(bad.back());
    garbage->format = "rgb8; jpeg compressed bgr8";
    garbage->data = {0xff, 0xd8, 0x00, 0x01, 0x02, 0x03, 0x04};  // a JPEG start marker, then nothing valid
    send(bad.back(), garbage, bad.back());
    return waitUntil([&] {
      return rosout.count({"/camera/color/image_raw/compressed", "cannot be decoded"}, rosgraph_msgs::Log::WARN) > 0;
    }, 0.3);
  }, 30.0)) << rosout.dump();
  ASSERT_TRUE(waitUntil([&] { return diag.get(kNode).num("input_problem.bad_compressed_image") >= 1.0; }, 20.0))
      << "undecodable image not counted";
  const ros::Time good = nextStamp();
  OutputCollector::Depth dc, dr;
  EXPECT_TRUE(sendUntilBoth(good, ros_conv::compressRgb(frame_.rgb, header(good), ros_conv::ColourCodec::kJpeg), &dc, &dr));
  for (const ros::Time& t : bad) EXPECT_FALSE(out_->depthAt(t, &dc));
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "test_nodelet_compressed"); }
