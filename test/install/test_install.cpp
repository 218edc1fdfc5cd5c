// The install space: `catkin_make install` (or `catkin build --install`) must give a package that runs
// without the source or build folder: the libraries padepth and the nodelet link, the nodelet plugin
// library its XML names, the launch/config/model files the launch files find, and the make_models.py
// that `padepth train --arch` runs. Installs this very build into a scratch prefix with
// `cmake --install`, then checks the layout and runs the installed padepth with only the prefix on
// the library path.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <regex>
#include <string>

#include "../common/shell_command.h"

namespace {
namespace fs = std::filesystem;

using pose_aware_depth::test_shell::quote;
using pose_aware_depth::test_shell::readText;
using Result = pose_aware_depth::test_shell::CommandResult;
using pose_aware_depth::test_shell::runCommand;

class InstallSpace : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    prefix_ = (fs::temp_directory_path() / ("padepth_install_" + std::to_string(::getpid()))).string();
    fs::remove_all(prefix_);
    install_ = runCommand("cmake --install " + quote(PADEPTH_BUILD_DIR) + " --prefix " + quote(prefix_),
                   prefix_ + ".install.log");
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(prefix_, ec);
    fs::remove(prefix_ + ".install.log", ec);
    fs::remove(prefix_ + ".run.log", ec);
  }
  void SetUp() override { ASSERT_EQ(install_.exit_code, 0) << install_.output; }

  /// The installed padepth with the install prefix as the only extra library folder, so that a library
  /// missing from the install space cannot be found in the build's devel space instead.
  static Result installedPadepth(const std::string& args) {
    return runCommand("env LD_LIBRARY_PATH=" + quote(prefix_ + "/lib") + " " + quote(prefix_ + "/lib/pose_aware_depth/padepth") +
                   " " + args,
               prefix_ + ".run.log");
  }

  static std::string prefix_;
  static Result install_;
};
std::string InstallSpace::prefix_;
Result InstallSpace::install_;

TEST_F(InstallSpace, HoldsWhatRoslaunchAndPadepthNeed) {
  for (const char* rel :
       {"lib/libpose_aware_depth_core.so", "lib/libpose_aware_depth_inference.so", "lib/libpose_aware_depth_ros.so",
        "lib/pose_aware_depth/padepth", "lib/pose_aware_depth/replay_evaluator",
        "lib/pose_aware_depth/synthetic_camera", "share/pose_aware_depth/package.xml",
        "share/pose_aware_depth/nodelet_plugins.xml", "share/pose_aware_depth/launch/depth.launch",
        "share/pose_aware_depth/launch/replay_eval.launch", "share/pose_aware_depth/config/default.yaml",
        "share/pose_aware_depth/models/default_cpp_pda.pt", "share/pose_aware_depth/models/pose_regressor.pt",
        "share/pose_aware_depth/models/quality_cpp_pda.pt", "share/pose_aware_depth/models/default_vanilla.pt",
        "share/pose_aware_depth/msg/PosePrior.msg", "include/pose_aware_depth/core/geometry/cpp_encoder.h"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(prefix_) / rel)) << rel << " is not installed";
  }
  // Where the installed trainer looks for make_models.py (src/inference/trainer_model_init.cpp): next
  // to its executable, ../../share/pose_aware_depth/scripts.
  const fs::path make_models = fs::path(prefix_) / "lib/pose_aware_depth/../../share/pose_aware_depth/scripts/make_models.py";
  EXPECT_TRUE(fs::is_regular_file(make_models));
  // Its imports resolve there (it imports model_source_paths.py from its own folder); --help comes
  // after them.
  const Result help = runCommand("/usr/bin/python3 " + quote(make_models.string()) + " --help", prefix_ + ".run.log");
  EXPECT_EQ(help.exit_code, 0) << help.output;
}

TEST_F(InstallSpace, NodeletPluginLibraryNamedByTheXmlIsInstalled) {
  std::smatch m;
  const std::string text = readText(prefix_ + "/share/pose_aware_depth/nodelet_plugins.xml");
  ASSERT_TRUE(std::regex_search(text, m, std::regex("library path=\"([^\"]+)\""))) << text;
  // pluginlib resolves the path against the prefix and adds the platform suffix.
  EXPECT_TRUE(fs::is_regular_file(prefix_ + "/" + m[1].str() + ".so")) << m[1].str();
  // The package.xml export points pluginlib at that XML.
  const std::string pkg = readText(prefix_ + "/share/pose_aware_depth/package.xml");
  EXPECT_NE(pkg.find("<nodelet plugin=\"${prefix}/nodelet_plugins.xml\"/>"), std::string::npos);
}

TEST_F(InstallSpace, InstalledPadepthRunsOnInstalledLibraries) {
  const Result ldd = runCommand("env LD_LIBRARY_PATH=" + quote(prefix_ + "/lib") + " ldd " +
                             quote(prefix_ + "/lib/pose_aware_depth/padepth"),
                         prefix_ + ".run.log");
  ASSERT_EQ(ldd.exit_code, 0) << ldd.output;
  EXPECT_EQ(ldd.output.find("not found"), std::string::npos) << ldd.output;
  for (const char* lib : {"libpose_aware_depth_core.so", "libpose_aware_depth_inference.so", "libpose_aware_depth_ros.so"}) {
    EXPECT_NE(ldd.output.find(std::string(lib) + " => " + prefix_ + "/lib/"), std::string::npos) << lib << "\n" << ldd.output;
  }
  // A verb of each layer: core (encode), Torch (eval's flag parsing), ROS (bag-eval's).
  const std::string npy = prefix_ + "/cpp.npy";
  const Result enc = installedPadepth("encode --width 32 --height 24 --fx 30 --pitch-deg 20 --roll-deg 0 --cam-height-m 1.5 --out " +
                                      quote(npy));
  EXPECT_EQ(enc.exit_code, 0) << enc.output;
  EXPECT_TRUE(fs::is_regular_file(npy));
  for (const char* verb : {"eval", "train", "bag-eval"}) {
    const Result help = installedPadepth(std::string(verb) + " --help");
    EXPECT_EQ(help.exit_code, 0) << verb << "\n" << help.output;
    EXPECT_NE(help.output.find("--"), std::string::npos) << verb << "\n" << help.output;
  }
}

}  // namespace

// catkin links gtest without gtest_main.
int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
