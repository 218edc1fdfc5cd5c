#pragma once
// Bags as outputs (output_path.h): which existing bag `padepth synth-bag --out` and `bag-eval
// --write-bag` may replace. A bag padepth writes marks its connections with a callerid of its own
// (kPadepthCallerId, or "/synth_bag" of earlier synth-bag versions); a recording (rosbag record) never
// carries it, so it is never replaced.
#include <string>

#include <boost/make_shared.hpp>
#include <ros/message_traits.h>
#include <ros/datatypes.h>

#include "pose_aware_depth/core/base/output_path.h"

namespace pose_aware_depth {

/// The callerid of every connection a padepth tool writes into a bag.
constexpr const char* kPadepthCallerId = "/padepth";

/// The connection header for rosbag::Bag::write of a message of type M on `topic`, marked as
/// padepth's (it also carries the type, md5sum and definition, which a header given to Bag::write
/// must: Python's rosbag refuses a bag without them).
template <class M>
boost::shared_ptr<ros::M_string> padepthConnectionHeader(const std::string& topic, bool latching = false) {
  auto h = boost::make_shared<ros::M_string>();
  (*h)["topic"] = topic;
  (*h)["type"] = ros::message_traits::datatype<M>();
  (*h)["md5sum"] = ros::message_traits::md5sum<M>();
  (*h)["message_definition"] = ros::message_traits::definition<M>();
  (*h)["callerid"] = kPadepthCallerId;
  if (latching) (*h)["latching"] = "1";
  return h;
}

/// "" when `path` is a bag that padepth wrote (a connection with padepth's callerid), else what it is
/// ("a ROS bag recorded by another program", "a file of 3 bytes, not a ROS bag").
std::string foreignToPadepthBag(const std::string& path);
/// The output request for a bag file.
OutputRequest bagFileOutput(const std::string& flag, const std::string& path);

}  // namespace pose_aware_depth
