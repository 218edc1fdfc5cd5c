// rostest: `rosbag play --loop` (private parameter clock: with --clock and /use_sim_time) of a short
// bag made here by `padepth synth-bag` (2 s at 10 Hz, 64x48, IMU at 200 Hz, tf) into a DepthNodelet
// with pose_source imu and the height from tf. At every loop point the stamps (and with --clock the
// clock) jump back by the bag's length; the nodelet must keep publishing in every pass after the
// first. A pass is counted from the depth stamps: a stamp below the previous one starts a new pass.
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../common/scratch_dir.h"
#include "../common/shell_command.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;
constexpr int kPassesWanted = 3;  // the first pass and two after loop points
// 20 frames per pass; the first frames of a pass may go while the IMU estimate restarts (up to 50
// out-of-order samples = 0.25 s, see DepthNodelet::imuCb) and frames may be dropped on a loaded
// machine: 5 of 20 is well above zero and well below what a healthy run gives (18-20 measured).
constexpr std::size_t kMinDepthsPerPass = 5;

/// Depth counts per pass, from the stamps in arrival order.
std::vector<std::size_t> passes(const std::vector<OutputCollector::Depth>& depths) {
  std::vector<std::size_t> n;
  ros::Time prev;
  for (const auto& d : depths) {
    if (n.empty() || d.image->header.stamp < prev) n.push_back(0);
    ++n.back();
    prev = d.image->header.stamp;
  }
  return n;
}

TEST(NodeletBagLoop, KeepsPublishingAcrossLoopPoints) {
  ros::NodeHandle nh, pnh("~");
  bool clock = false;
  pnh.param("clock", clock, false);
  const std::string dir = pose_aware_depth::test_scratch::scratchDir("bag_loop");
  const std::string bag = dir + "/loop.bag";
  const test_shell::CommandResult made = test_shell::runCommand(
      std::string(PADEPTH_EXE) + " synth-bag --seconds 2 --rate 10 --width 64 --height 48 --seed 3 --threads 1 --quiet --out " +
          test_shell::quote(bag),
      dir + "/synth_bag.log");
  ASSERT_EQ(made.exit_code, 0) << made.output;

  OutputCollector out(nh, "/camera");
  DiagnosticsWatcher diag(nh);
  RosoutWatcher rosout(nh);
  // Lazy subscriptions: the nodelet subscribes its inputs once an output is subscribed.
  ASSERT_TRUE(waitUntil([&] { return !topicSubscribers("/camera/color/image_raw").empty() &&
                                     !topicSubscribers("/imu/data_raw").empty(); }, 60.0))
      << "the nodelet never subscribed its inputs";

  std::vector<std::string> args = {"rosbag", "play", "--loop", "--quiet", "--delay=0.5"};
  if (clock) args.push_back("--clock");
  args.push_back(bag);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(&a[0]);
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    std::perror("execvp rosbag");
    _exit(127);
  }
  const bool enough = waitUntil([&] {
    const auto n = passes(out.depths());
    return n.size() > kPassesWanted && n[kPassesWanted - 1] >= kMinDepthsPerPass;  // pass 3 complete
  }, 60.0);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);

  const auto n = passes(out.depths());
  std::string counts;
  for (std::size_t c : n) counts += std::to_string(c) + " ";
  RecordProperty("depths_per_pass", counts);
  EXPECT_TRUE(enough) << "depths per pass: " << counts;
  ASSERT_GE(n.size(), static_cast<std::size_t>(kPassesWanted)) << "depths per pass: " << counts;
  for (int i = 1; i < kPassesWanted; ++i) {
    EXPECT_GE(n[i], kMinDepthsPerPass) << "pass " << i + 1 << " (after loop point " << i << "); all: " << counts;
  }
  // Issue 32, item 11: each loop point is one time jump, said on /rosout at most once per jump (tf2's
  // TF_OLD_DATA once per transform before; the tf buffer is now cleared at the jump) and counted.
  const DiagStatus d = diag.next("camera/pose_aware_depth", 5.0);
  EXPECT_GE(d.num("input_problem.time_jump"), kPassesWanted - 1) << d.message;
  const int said = rosout.count({"stamps jumped back by", "the tf buffer and the IMU filter were cleared"});
  EXPECT_GE(said, 1) << rosout.dump();
  EXPECT_LE(said, static_cast<int>(n.size())) << rosout.dump();
  // The pose was the IMU's throughout.
  for (const auto& p : out.priors()) EXPECT_EQ(p.source, PosePrior::SOURCE_IMU);
  EXPECT_FALSE(out.priors().empty());
  test_shell::runCommand("rm -rf " + test_shell::quote(dir), "/dev/null");
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) { return pose_aware_depth::test::runRostest(argc, argv, "test_nodelet_bag_loop"); }
