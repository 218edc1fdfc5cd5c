// bag-eval's reader loop: /tf_static first, then the bag's topics streamed in bag-time order with
// rosbag::View, every message checked against its type and size before it is decoded, and each
// frame processed once the stream has moved reorder_window_s past it.
#include <algorithm>

#include <boost/make_shared.hpp>
#include <cv_bridge/cv_bridge.h>
#include <ros/serialization.h>
#include <rosbag/view.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Imu.h>

#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/conversions.h"

#include "bag_eval_run.h"

namespace pose_aware_depth {
namespace bag_eval_internal {

namespace {

/// Largest message read from a bag: a 64 Mpx (input_limits.h) float image is 256 MiB.
constexpr std::uint32_t kMaxMessageBytes = 512u << 20;

/// m.instantiate<M>() with every length in the message checked against its size first
/// (ros_conv::decodeMessage): a corrupt length in a bag costs one message, never gigabytes. Null for
/// another type (as instantiate) or, with *why set, for a message that does not decode.
template <class M>
boost::shared_ptr<const M> decodeInstance(const rosbag::MessageInstance& m, ros_conv::WireType type, std::string* why) {
  why->clear();
  if (!m.isType<M>()) return nullptr;
  const std::uint32_t size = m.size();
  if (size > kMaxMessageBytes) {
    *why = "message of " + std::to_string(size) + " bytes is larger than the " + std::to_string(kMaxMessageBytes) +
           "-byte limit";
    return nullptr;
  }
  std::vector<std::uint8_t> bytes(size);
  ros::serialization::OStream os(bytes.data(), size);
  m.write(os);
  auto msg = boost::make_shared<M>();
  if (!ros_conv::decodeMessage(type, bytes.data(), bytes.size(), msg.get(), why)) return nullptr;
  return msg;
}

}  // namespace

void BagEvalRun::feedTf(const tf2_msgs::TFMessage& m, bool is_static) {
  for (const geometry_msgs::TransformStamped& tr : m.transforms) {
    geometry_msgs::TransformStamped x = tr;
    x.header.frame_id = ros_conv::tfFrameId(x.header.frame_id);
    x.child_frame_id = ros_conv::tfFrameId(x.child_frame_id);
    // tf2 throws for a stamp near the end of ros::Time's range (its cache pruning overflows, found
    // by fuzz_bag_stream): one bad transform must not stop reading the bag.
    try {
      if (!buffer.setTransform(x, "bag", is_static)) ++n_tf_rejected;
    } catch (const std::exception&) {
      ++n_tf_rejected;
    }
  }
}

void BagEvalRun::readStaticTf() {
  if (have_static) {
    try {
      rosbag::View sv(bag, rosbag::TopicQuery(t.tf_static));
      for (const rosbag::MessageInstance& m : sv) {
        std::string why;
        const tf2_msgs::TFMessage::ConstPtr msg = decodeInstance<tf2_msgs::TFMessage>(m, ros_conv::WireType::kTfMessage, &why);
        if (!msg) {
          warnings.add("undecodable_static", t.tf_static + ": a message is not a readable tf2_msgs/TFMessage (type " +
                                                 m.getDataType() + ", md5 " + m.getMD5Sum() +
                                                 (why.empty() ? std::string() : ", " + why) + "); skipped");
          continue;
        }
        feedTf(*msg, true);
        ++n_tf_static;
      }
    } catch (const std::exception& e) {
      warnings.add("tf_static_read", "reading " + t.tf_static + " failed: " + e.what() + " (static transforms may be missing)");
    }
  }
}

void BagEvalRun::processReady(const ros::Time& now, bool flush) {
  while (!images.empty() && !stop && (flush || images.begin()->first + ros::Duration(o.reorder_window_s) <= now)) {
    const auto it = images.begin();
    const ros::Time stamp = it->first;
    const sensor_msgs::ImageConstPtr img = it->second;
    images.erase(it);
    processFrame(stamp, img);
    if (o.progress) {
      BagEvalProgress p;
      p.frames_processed = n_frames_processed;
      p.frames_scored = n_scored;
      const double span = (bag_end - bag_begin).toSec();
      p.bag_fraction = span > 0 ? std::min(1.0, std::max(0.0, (now - bag_begin).toSec() / span)) : 1.0;
      if (flush) p.bag_fraction = 1.0;
      o.progress(p);
    }
  }
  // Forget what can no longer be paired: older than every pending image and the window.
  const double keep_s = o.reorder_window_s + o.stamp_tolerance_s + 1.0;
  const ros::Time horizon = now.toSec() > keep_s ? now - ros::Duration(keep_s) : ros::Time(0, 0);
  const ros::Time oldest_pending = images.empty() ? horizon : std::min(horizon, images.begin()->first);
  const ros::Time cut = oldest_pending.toSec() > o.stamp_tolerance_s
                            ? oldest_pending - ros::Duration(o.stamp_tolerance_s)
                            : ros::Time(0, 0);
  while (!gts.empty() && gts.begin()->first < cut) {
    ++n_gt_unmatched;
    gts.erase(gts.begin());
  }
  while (!infos.empty() && infos.begin()->first < cut) infos.erase(infos.begin());
}

void BagEvalRun::streamBag() {
  // ---- per-frame work ----
  outcome.assign(pipes.size(), {});
  predict_ms.assign(pipes.size(), 0.0);
  predicted.assign(pipes.size(), 0);
  align_scales.assign(pipes.size(), {});
  align_steps.assign(pipes.size(), {});
  std::vector<std::string> stream_topics = {t.image, t.info, t.gt};
  if (have_tf) stream_topics.push_back(t.tf);
  if (need_imu || (out && o.write_bag_inputs)) {
    if (topics.count(t.imu)) stream_topics.push_back(t.imu);
  }
  if (out && o.write_bag_inputs && have_static) stream_topics.push_back(t.tf_static);
  ros::Time now = bag_begin;
  try {
    rosbag::View view(bag, rosbag::TopicQuery(stream_topics));
    for (const rosbag::MessageInstance& m : view) {
      if (stop) break;
      const std::string topic = slashed(m.getTopic());
      now = std::max(now, m.getTime());
      if (out && o.write_bag_inputs) out->write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
      if (m.getMD5Sum() != "*" && topic != t.tf_static) {
        const bool known = (topic == t.tf && m.isType<tf2_msgs::TFMessage>()) ||
                           (topic == t.imu && m.isType<sensor_msgs::Imu>()) ||
                           (topic == t.image && (image_compressed ? m.isType<sensor_msgs::CompressedImage>()
                                                                  : m.isType<sensor_msgs::Image>())) ||
                           (topic == t.gt && (gt_compressed ? m.isType<sensor_msgs::CompressedImage>()
                                                            : m.isType<sensor_msgs::Image>())) ||
                           (topic == t.info && m.isType<sensor_msgs::CameraInfo>());
        if (!known) {
          ++n_undecodable;
          warnings.add("wrong_type:" + topic, topic + ": a message of type " + m.getDataType() + " (md5 " + m.getMD5Sum() +
                                                  ") cannot be read as the expected type; skipped");
          continue;
        }
      }
      std::string why;  // set by decodeInstance for a message that does not decode
      try {
        if (topic == t.tf) {
          const tf2_msgs::TFMessage::ConstPtr msg = decodeInstance<tf2_msgs::TFMessage>(m, ros_conv::WireType::kTfMessage, &why);
          if (msg) {
            feedTf(*msg, false);
            ++n_tf;
          }
        } else if (topic == t.imu) {
          const sensor_msgs::Imu::ConstPtr msg = decodeInstance<sensor_msgs::Imu>(m, ros_conv::WireType::kImu, &why);
          if (msg) {
            ++n_imu;
            const ImuMeasurement s = ros_conv::imuFromMsg(*msg);
            for (auto& p : pipes) {
              if (p->needsImu()) p->addImu(s, msg->header.frame_id);
            }
          }
        } else if (topic == t.image && image_compressed) {
          // Decoded here into an rgb8 Image, so the frame code below is the same for both.
          const sensor_msgs::CompressedImage::ConstPtr msg = m.instantiate<sensor_msgs::CompressedImage>();
          if (msg) {
            ++n_images;
            cv::Mat rgb;
            const ros_conv::InputProblem ip = ros_conv::rgbFromCompressed(*msg, &rgb);
            if (!ip.ok()) {
              ++n_bad_image;
              warnings.add("bad_image:" + ip.what, t.image + ": " + ip.what + " (image stamp " +
                                                       stampText(msg->header.stamp) + "); frame skipped. Fix: " + ip.fix);
            } else {
              images[msg->header.stamp] = cv_bridge::CvImage(msg->header, "rgb8", rgb).toImageMsg();
            }
          }
        } else if (topic == t.gt && gt_compressed) {
          const sensor_msgs::CompressedImage::ConstPtr msg = m.instantiate<sensor_msgs::CompressedImage>();
          if (msg) {
            ++n_gts;
            cv::Mat depth;
            const ros_conv::InputProblem ip = ros_conv::depthFromCompressed(*msg, &depth);
            if (!ip.ok()) {
              ++n_bad_gt;
              warnings.add("bad_gt:" + ip.what, t.gt + ": " + ip.what + " (stamp " + stampText(msg->header.stamp) +
                                                    "); frame not scored. Fix: " + ip.fix);
            } else {
              gts[msg->header.stamp] = ros_conv::depthToMsg(depth, msg->header);
            }
          }
        } else if (topic == t.image) {
          const sensor_msgs::Image::ConstPtr msg = decodeInstance<sensor_msgs::Image>(m, ros_conv::WireType::kImage, &why);
          if (msg) {
            ++n_images;
            images[msg->header.stamp] = msg;
          }
        } else if (topic == t.info) {
          const sensor_msgs::CameraInfo::ConstPtr msg = decodeInstance<sensor_msgs::CameraInfo>(m, ros_conv::WireType::kCameraInfo, &why);
          if (msg) {
            ++n_infos;
            infos[msg->header.stamp] = msg;
          }
        } else if (topic == t.gt) {
          const sensor_msgs::Image::ConstPtr msg = decodeInstance<sensor_msgs::Image>(m, ros_conv::WireType::kImage, &why);
          if (msg) {
            ++n_gts;
            gts[msg->header.stamp] = msg;
          }
        }
      } catch (const ros::serialization::StreamOverrunException& e) {
        why = e.what();
      }
      if (!why.empty()) {
        ++n_undecodable;
        warnings.add("undecodable", "a message on " + topic + " at bag time " + stampText(m.getTime()) +
                                        " cannot be decoded (" + why + "); skipped");
      }
      processReady(now, false);
    }
  } catch (const std::exception& e) {
    complete = false;
    stop_reason = "reading the bag stopped at bag time " + stampText(now) + " (" +
                  std::to_string((now - bag_begin).toSec()) + " s into it): " + e.what() +
                  "; the results cover the frames before that (corrupt or truncated bag?)";
    warnings.add("read_error", stop_reason);
  }
  processReady(now, true);
  n_gt_unmatched += static_cast<std::int64_t>(gts.size());
  if (stop && o.max_frames > 0) {
    warnings.add("max_frames", "stopped after --max-frames " + std::to_string(o.max_frames) + " scored frames");
  }
  if (out) {
    try {
      out->close();
      result.written_bag = o.write_bag_path;
    } catch (const std::exception& e) {
      warnings.add("write_bag", "--write-bag '" + o.write_bag_path + "': closing failed: " + e.what());
    }
  }
  bag.close();
  reindex_dir.remove();
}

}  // namespace bag_eval_internal
}  // namespace pose_aware_depth
