// Every flag and parameter that the package's messages advise exists (issue 32: a bag without tf was
// told to use "--height-source fixed with --fixed-height", flags that no verb has). The test reads the
// string literals of src/, collects
// - every `--flag` they name, and checks it against the flags of all verbs' --help (the same table
//   that parses them: cli.h), and
// - every snake_case name in an advice (a literal with "Fix:", "set ", "raise ", "check ", ...), and
//   checks it against the parameters the nodes read (pnh.param calls and cfg/*.cfg), or a short,
//   explained list of other names an advice may mention (topics, frames, packages, contract fields).
// A new advice that names something which does not exist fails here, with the file that says it.
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "bag_test_support.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;

std::string readFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// The source files of src/ with their text, comments removed (a comment is not a message).
std::map<std::string, std::string> sources() {
  std::map<std::string, std::string> out;
  static const std::regex kLineComment(R"(//[^\n]*)");
  for (const auto& e : fs::recursive_directory_iterator(fs::path(PADEPTH_SOURCE_DIR) / "src")) {
    const std::string ext = e.path().extension().string();
    if (!e.is_regular_file() || (ext != ".cpp" && ext != ".h")) continue;
    out[fs::relative(e.path(), PADEPTH_SOURCE_DIR).string()] = std::regex_replace(readFile(e.path()), kLineComment, "");
  }
  return out;
}

/// The string literals of a source (escapes kept as written).
std::vector<std::string> literals(const std::string& code) {
  static const std::regex kLiteral(R"re("((?:[^"\\\n]|\\.)*)")re");
  std::vector<std::string> out;
  for (std::sregex_iterator it(code.begin(), code.end(), kLiteral), end; it != end; ++it) out.push_back((*it)[1]);
  return out;
}

std::set<std::string> flagsOfAllVerbs() {
  std::set<std::string> flags = {"--help", "--version"};
  const bagtest::CommandResult verbs = bagtest::runCommand(bagtest::padepth() + " --help");
  EXPECT_EQ(verbs.exit_code, 0) << verbs.output;
  static const std::regex kVerb(R"(^  ([a-z][a-z-]*) )");
  static const std::regex kFlag(R"(^  (--[a-z][a-z0-9-]*))");
  std::istringstream lines(verbs.output);
  std::string line, verb;
  int n_verbs = 0;
  std::smatch m;
  while (std::getline(lines, line)) {
    if (!std::regex_search(line, m, kVerb)) continue;
    ++n_verbs;
    const bagtest::CommandResult help = bagtest::runCommand(bagtest::padepth() + " " + m[1].str() + " --help");
    EXPECT_EQ(help.exit_code, 0) << m[1].str() << ": " << help.output;
    std::istringstream h(help.output);
    std::string hl;
    std::smatch f;
    while (std::getline(h, hl)) {
      if (std::regex_search(hl, f, kFlag)) flags.insert(f[1].str());
    }
  }
  EXPECT_GE(n_verbs, 14) << verbs.output;  // every verb of a ROS + LibTorch build
  return flags;
}

/// Parameters the nodes read: pnh.param("name", ...) / param<T>("name", ...) in src/, and cfg/*.cfg's
/// <group>.add("name", ...).
std::set<std::string> nodeParameters(const std::map<std::string, std::string>& src) {
  std::set<std::string> out;
  static const std::regex kParam(R"re(param(?:<[^>]*>)?\(\s*"([a-z][a-z0-9_]*)")re");
  static const std::regex kGetParam(R"re((?:getParam|hasParam|searchParam)\(\s*"([a-z][a-z0-9_]*)")re");
  for (const auto& kv : src) {
    if (kv.first.rfind("src/ros", 0) != 0) continue;  // src/ros and src/ros_nodes
    for (const std::regex* re : {&kParam, &kGetParam}) {
      for (std::sregex_iterator it(kv.second.begin(), kv.second.end(), *re), end; it != end; ++it) {
        out.insert((*it)[1]);
      }
    }
  }
  static const std::regex kCfg(R"re(\.add\(\s*"([a-z][a-z0-9_]*)")re");
  for (const auto& e : fs::directory_iterator(fs::path(PADEPTH_SOURCE_DIR) / "cfg")) {
    const std::string text = readFile(e.path());
    for (std::sregex_iterator it(text.begin(), text.end(), kCfg), end; it != end; ++it) out.insert((*it)[1]);
  }
  return out;
}

// Flags of other programs that messages quote in full commands (the command is part of the advice).
const std::set<std::string> kOtherProgramsFlags = {
    "--clock",           // rosbag play --clock (sim time for a replayed bag)
    "--no_python",       // torchrun --no_python (starting padepth train ranks)
    "--nproc_per_node",  // torchrun --nproc_per_node
    "--output-dir",      // rosbag reindex --output-dir (repairing an unindexed bag into a copy)
};

// snake_case names an advice may mention that are not node parameters, by kind.
const std::set<std::string> kOtherNames = {
    // ROS topics, message fields, packages and tools
    "camera_info", "camera_info_url", "camera_calibration", "image_rect_color", "image_transport", "frame_id",
    "dynamic_reconfigure", "sensor_msgs", "robot_state_publisher", "use_sim_time", "synthetic_camera",
    "orientation_covariance", "static_transform_publisher", "depth_image_proc", "image_proc",
    // parameters of compressed_depth_image_transport (another package's nodes)
    "depth_max", "depth_quantization",
    // frame names in examples
    "camera_color_optical_frame", "base_footprint", "base_link",
    // dataset and contract fields, model kinds and architectures
    "format_version", "scene_id", "metric_depth", "relative_depth", "relative_inverse_depth", "unet_gn",
    "unet_lite", "pose_aware_depth",
    // fields of core option structs named in their own validation messages (the programmer's API)
    "inlier_m", "max_angle_deg", "min_specific_force",
    // example output names
    "short_ds", "furnished_pool",
};

TEST(AdviceNames, EveryFlagAMessageNamesExists) {
  const std::set<std::string> flags = flagsOfAllVerbs();
  ASSERT_GT(flags.size(), 100u);
  static const std::regex kFlagRef(R"((?:^|[^A-Za-z0-9_-])(--[a-z][a-z0-9_-]*[a-z0-9])(-?\*)?)");
  int checked = 0;
  for (const auto& kv : sources()) {
    for (const std::string& lit : literals(kv.second)) {
      for (std::sregex_iterator it(lit.begin(), lit.end(), kFlagRef), end; it != end; ++it) {
        const std::string flag = (*it)[1];
        if (kOtherProgramsFlags.count(flag)) continue;
        ++checked;
        if ((*it)[2].matched) {  // "--pose-noise-*": a family of flags
          const auto at = flags.lower_bound(flag + "-");
          EXPECT_TRUE(at != flags.end() && at->rfind(flag + "-", 0) == 0) << kv.first << ": \"" << lit << "\"";
          continue;
        }
        EXPECT_TRUE(flags.count(flag)) << kv.first << " advises " << flag << ", which no verb has: \"" << lit << "\"";
      }
    }
  }
  EXPECT_GT(checked, 300);
}

TEST(AdviceNames, EveryParameterAnAdviceNamesExists) {
  const std::map<std::string, std::string> src = sources();
  const std::set<std::string> params = nodeParameters(src);
  for (const char* p : {"pose_source", "height_source", "fixed_height_m", "max_pose_age", "gravity_frame"}) {
    ASSERT_TRUE(params.count(p)) << p;  // the collection itself works
  }
  static const std::regex kAdvice(R"(Fix:|[Ss]et |[Rr]aise |[Ll]ower |[Gg]ive |[Cc]heck |[Cc]hoose |[Uu]se |parameter)");
  static const std::regex kName(R"((?:^|[^A-Za-z0-9_/.-])([a-z][a-z0-9]*(?:_[a-z0-9]+)+)(?![A-Za-z0-9_(]))");
  int checked = 0;
  for (const auto& kv : src) {
    for (const std::string& lit : literals(kv.second)) {
      if (!std::regex_search(lit, kAdvice)) continue;
      for (std::sregex_iterator it(lit.begin(), lit.end(), kName), end; it != end; ++it) {
        const std::string name = (*it)[1];
        ++checked;
        EXPECT_TRUE(params.count(name) || kOtherNames.count(name))
            << kv.first << " advises '" << name << "', which no node reads as a parameter: \"" << lit << "\"";
      }
    }
  }
  EXPECT_GT(checked, 20);
}

}  // namespace
}  // namespace pose_aware_depth
