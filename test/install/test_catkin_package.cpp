// The package as a ROS user meets it: scripts/run_tests.sh builds it with catkin_make in a scratch
// catkin workspace and runs this test there, so rosrun, rospack and pluginlib resolve it exactly as
// in a user's workspace. Also runs catkin_lint on the package sources.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "../common/shell_command.h"

namespace {
namespace fs = std::filesystem;

using pose_aware_depth::test_shell::quote;
using pose_aware_depth::test_shell::runCommand;
using Result = pose_aware_depth::test_shell::CommandResult;

Result run(const std::string& command) {
  const std::string log = (fs::temp_directory_path() / ("padepth_catkin_" + std::to_string(::getpid()) + ".log")).string();
  Result r = runCommand(command, log);
  std::error_code ec;
  fs::remove(log, ec);
  return r;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

TEST(CatkinPackage, RosrunFindsPadepthAndItRuns) {
  const Result r = run("rosrun pose_aware_depth padepth --help");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Every layer's verbs are there: the default build is the whole package.
  for (const char* verb : {"encode", "synth", "train", "eval", "synth-bag", "bag-eval"}) {
    EXPECT_NE(r.output.find(std::string("\n  ") + verb + " "), std::string::npos) << verb << " missing:\n" << r.output;
  }
}

TEST(CatkinPackage, RosrunResolvesEachNodeToOneExecutable) {
  // `--prefix echo` prints the resolved command instead of starting the node; more than one match
  // would make rosrun ask which one (and fail without a terminal), none prints "Couldn't find".
  for (const char* exe : {"padepth", "synthetic_camera", "replay_evaluator"}) {
    const Result r = run(std::string("rosrun --prefix echo pose_aware_depth ") + exe + " < /dev/null");
    ASSERT_EQ(r.exit_code, 0) << exe << ": " << r.output;
    const std::string path = trimmed(r.output);
    EXPECT_EQ(fs::path(path).filename().string(), exe) << r.output;
    EXPECT_TRUE(fs::is_regular_file(path)) << path;
    EXPECT_EQ(path, fs::path(PADEPTH_DEVEL_DIR) / "lib/pose_aware_depth" / exe) << "resolved outside this build";
  }
}

TEST(CatkinPackage, PluginlibDeclaresTheNodelet) {
  // What pluginlib reads (nodelet's own declared_nodelets needs a rosdep database, which an offline
  // machine lacks): the package exports nodelet_plugins.xml, which names the DepthNodelet class and a
  // library that this build made.
  const Result r = run("rospack plugins --attrib=plugin nodelet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string key = "pose_aware_depth ";
  const std::size_t at = r.output.find(key);
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string xml = trimmed(r.output.substr(at + key.size(), r.output.find('\n', at) - at - key.size()));
  const std::string text = pose_aware_depth::test_shell::readText(xml);
  EXPECT_NE(text.find("pose_aware_depth/DepthNodelet"), std::string::npos) << xml;
  EXPECT_NE(text.find("path=\"lib/libpose_aware_depth_ros\""), std::string::npos) << text;
  EXPECT_TRUE(fs::is_regular_file(fs::path(PADEPTH_DEVEL_DIR) / "lib/libpose_aware_depth_ros.so"));
  const Result pkg = run("rospack find pose_aware_depth");
  ASSERT_EQ(pkg.exit_code, 0) << pkg.output;
  EXPECT_TRUE(fs::equivalent(trimmed(pkg.output), PADEPTH_SOURCE_DIR)) << pkg.output;
}

TEST(CatkinPackage, CatkinLintIsClean) {
  // Each ignored problem, and why it does not apply:
  // - UNINSTALLED_SCRIPT: scripts/ holds the source tree's own tools (setup, build, tests, the paper
  //   reproduction, soak, fuzzing); they drive a checkout, not an installed package. What the
  //   installed package needs (make_models.py for `padepth train --arch`, and model_source_paths.py,
  //   which it imports) is installed explicitly.
  // - WRONG_BIN_INSTALL_DESTINATION: those two, installed to share/<package>/scripts on purpose: the
  //   trainer's architecture library, run by padepth, not commands for users.
  // Warnings count as errors (--strict), so a new problem fails this test.
  const Result r = run("catkin_lint --strict -W1 --ignore uninstalled_script --ignore wrong_bin_install_destination " +
                       quote(PADEPTH_SOURCE_DIR) + " 2>/dev/null");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("error:"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("warning:"), std::string::npos) << r.output;
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
