#include "pose_aware_depth/ros/bag_output.h"

#include <exception>
#include <fstream>

#include <rosbag/bag.h>
#include <rosbag/view.h>

namespace pose_aware_depth {

std::string foreignToPadepthBag(const std::string& path) {
  {
    std::ifstream f(path, std::ios::binary);
    std::string head(13, '\0');
    f.read(&head[0], 13);
    if (f.gcount() != 13 || head != "#ROSBAG V2.0\n") return describePath(path) + ", not a ROS bag";
  }
  try {
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Read);
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      if (!c->header) continue;
      const auto it = c->header->find("callerid");
      if (it != c->header->end() && (it->second.rfind(kPadepthCallerId, 0) == 0 || it->second == "/synth_bag")) {
        return "";
      }
    }
  } catch (const std::exception&) {
    return "a ROS bag that cannot be read (a recording cut short?)";
  }
  return "a ROS bag recorded by another program";
}

OutputRequest bagFileOutput(const std::string& flag, const std::string& path) {
  return recognisedFileOutput(flag, path, "a bag written by padepth", foreignToPadepthBag);
}

}  // namespace pose_aware_depth
