// rostest node for launch/replay_eval.launch (see replay_eval.test).
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <ros/ros.h>
#include <std_msgs/String.h>

#include "pose_aware_depth/ros/sequence_bag.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class MetricsWatcher {
 public:
  explicit MetricsWatcher(ros::NodeHandle& nh) {
    sub_ = nh.subscribe("/camera/replay_evaluator/metrics", 10, &MetricsWatcher::cb, this);
  }
  int count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return count_;
  }
  json last() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_;
  }

 private:
  void cb(const std_msgs::String::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++count_;
    last_ = json::parse(m->data);
  }
  ros::Subscriber sub_;
  mutable std::mutex mutex_;
  int count_ = 0;
  json last_;
};

TEST(ReplayEval, LaunchProducesTheReport) {
  ros::NodeHandle nh, pnh("~");
  std::string models;
  ASSERT_TRUE(pnh.getParam("test_models", models));
  const fs::path dir = fs::temp_directory_path() / ("padepth_replay_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  SequenceBagParams p;
  p.preset = "interiornet";
  p.seconds = 3.0;
  p.width = 160;
  p.height = 120;
  p.seed = 11;
  p.threads = 1;
  const std::string bag = (dir / "replay.bag").string();
  const SequenceBagSummary s = writeSequenceBag(p, bag);
  ASSERT_EQ(s.frames, 45);

  MetricsWatcher watcher(nh);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const std::string report = (dir / "report").string();
  const std::string cmd = "PATH=/usr/bin:$PATH timeout 90 roslaunch --skip-log-check pose_aware_depth replay_eval.launch bag:=" +
                          bag + " model:=" + models + "/tiny_cpp.pt report_dir:=" + report +
                          " start_delay:=2.0 idle_timeout:=2.0 depth_range_min:=0.5 depth_range_max:=8 > " + (dir / "roslaunch.log").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  spinner.stop();
  std::ifstream logf(dir / "roslaunch.log");
  const std::string log((std::istreambuf_iterator<char>(logf)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 124) << "roslaunch timed out:\n" << log;

  ASSERT_TRUE(fs::exists(report + "/metrics.json")) << log;
  EXPECT_TRUE(fs::exists(report + "/report.md"));
  EXPECT_TRUE(fs::exists(report + "/breakdown.png"));
  std::ifstream f(report + "/metrics.json");
  const json j = json::parse(f);
  EXPECT_EQ(j["tool"], "replay_evaluator");
  EXPECT_EQ(j["pose_source"], "imu");
  EXPECT_EQ(j["depth_range_m"], json::array({0.5, 8.0}));  // the launch's scored range reached the node
  ASSERT_EQ(j["models"].size(), 1u);
  EXPECT_EQ(j["models"][0]["label"], "tiny_cpp");
  const int scored = j["counts"]["frames_scored"].get<int>();
  // Playback starts 2 s after launch, by then the nodelet is subscribed. The first frames arrive while
  // LibTorch runs its first (profiling, slow) forwards, so the one-slot nodelet drops them: they are
  // unmatched ground truth, not errors. Measured: 36-40 of 45 scored (the first 0.3-0.6 s missing).
  EXPECT_GE(scored, 20) << log;
  EXPECT_LE(scored, 45);
  EXPECT_EQ(j["models"][0]["metrics"]["frames_used"].get<int>(), scored);
  EXPECT_EQ(j["counts"]["frames_without_true_pose"].get<int>(), 0) << j["warnings"].dump();
  EXPECT_EQ(j["models"][0]["frames"][0]["prior"]["source"], "imu");
  // Running metrics were published while the bag played.
  EXPECT_GE(watcher.count(), 1);
  if (watcher.count() > 0) EXPECT_GT(watcher.last()["frames_scored"].get<int>(), 0);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "replay_eval_test");
  return RUN_ALL_TESTS();
}
