// replay_evaluator: scores the nodelet's depth against a ground-truth topic while a bag plays and
// writes the bag-eval report at the end (replay_evaluator.h; launch/replay_eval.launch).
#include <ros/ros.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/replay_evaluator.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "replay_evaluator");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  try {
    pose_aware_depth::ReplayEvaluator evaluator(nh, pnh);
    // spinOnce in a loop rather than ros::spin(): the node ends by itself after ~idle_timeout, and on
    // Ctrl-C (ros::ok() turns false) it still writes the report.
    while (ros::ok() && !evaluator.idle()) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
    const std::int64_t scored = evaluator.finish();
    return scored > 0 ? 0 : 1;
  } catch (const pose_aware_depth::InputError& e) {
    ROS_FATAL("replay_evaluator: %s", e.what());
    return 1;
  }
}
