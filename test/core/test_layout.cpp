// The repository's layout as docs/ARCHITECTURE.md describes it, checked by reading the sources:
// the layers include downwards only (core <- inference <- ros), the core's modules include only the
// modules their folder's README.md allows ("May include: ..."), those allowances form no cycle, and
// every core header lies in a module folder that says what it is for.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kSource = fs::weakly_canonical(PADEPTH_SOURCE_DIR);

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<fs::path> sourcesUnder(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const auto ext = e.path().extension();
    if (e.is_regular_file() && (ext == ".h" || ext == ".hpp" || ext == ".cpp")) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Every #include target of a file, quoted or angled, in the order written.
std::vector<std::string> includesOf(const fs::path& p) {
  static const std::regex kInclude(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  std::vector<std::string> out;
  std::istringstream in(readFile(p));
  std::string line;
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_search(line, m, kInclude)) out.push_back(m[1]);
  return out;
}

std::string rel(const fs::path& p) { return fs::relative(p, kSource).string(); }

// The core module an include names, or "" when it names none: "pose_aware_depth/core/<m>/x.h", or a
// private header of another module's source folder, "../<m>/x.h".
std::string coreModuleOf(const std::string& inc) {
  static const std::regex kPublic(R"(^pose_aware_depth/core/([a-z_]+)/)");
  static const std::regex kPrivate(R"(^\.\./([a-z_]+)/)");
  std::smatch m;
  if (std::regex_search(inc, m, kPublic) || std::regex_search(inc, m, kPrivate)) return m[1];
  return "";
}

// "May include: a, b." (or "nothing of ours") of a module's README.md; false when the line is absent.
bool allowedModules(const fs::path& readme, std::set<std::string>* out) {
  static const std::regex kLine(R"(^May include:\s*(.*)$)");
  std::istringstream in(readFile(readme));
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (!std::regex_search(line, m, kLine)) continue;
    static const std::regex kWord(R"([a-z_]+)");
    const std::string list = m[1];
    if (list.rfind("nothing of ours", 0) == 0) return true;
    // Words up to the first parenthesis or full stop are module names.
    const std::string names = list.substr(0, list.find_first_of("(."));
    for (std::sregex_iterator it(names.begin(), names.end(), kWord), end; it != end; ++it)
      out->insert(it->str());
    return true;
  }
  return false;
}

const fs::path kCoreInclude = kSource / "include/pose_aware_depth/core";

std::map<std::string, std::set<std::string>> coreModules() {
  std::map<std::string, std::set<std::string>> modules;
  for (const auto& e : fs::directory_iterator(kCoreInclude)) {
    if (!e.is_directory()) continue;
    std::set<std::string> allowed;
    const fs::path readme = e.path() / "README.md";
    EXPECT_TRUE(fs::is_regular_file(readme)) << rel(e.path()) << " has no README.md saying what the module is for";
    EXPECT_TRUE(fs::is_regular_file(readme) && allowedModules(readme, &allowed))
        << rel(readme) << " has no line 'May include: <modules>.'";
    modules[e.path().filename().string()] = allowed;
  }
  return modules;
}

bool mentions(const std::string& inc, const std::vector<std::string>& prefixes) {
  for (const auto& p : prefixes)
    if (inc.rfind(p, 0) == 0) return true;
  return false;
}

const std::vector<std::string> kRosHeaders = {
    "pose_aware_depth/ros/", "ros/", "nodelet/", "tf2", "sensor_msgs/", "std_msgs/", "geometry_msgs/",
    "cv_bridge/", "image_transport/", "rosbag/", "message_filters/", "diagnostic_updater/",
    "dynamic_reconfigure/", "pluginlib/", "pose_aware_depth/AlignmentStatus", "pose_aware_depth/PoseCheck"};
const std::vector<std::string> kTorchHeaders = {"torch/", "ATen/", "c10/", "caffe2/"};

}  // namespace

TEST(Layout, CoreModulesHaveAReadmeAndEveryHeaderLiesInOne) {
  const auto modules = coreModules();
  ASSERT_GE(modules.size(), 5u) << "expected the core's headers in module folders under " << rel(kCoreInclude);
  for (const auto& e : fs::directory_iterator(kCoreInclude))
    EXPECT_FALSE(e.is_regular_file() && e.path().extension() == ".h")
        << rel(e.path()) << " lies outside the core's module folders: move it into the module it belongs to";
  // Source and test folders mirror the header modules (tests may add a folder for the padepth CLI).
  for (const auto& e : fs::directory_iterator(kSource / "src/core")) {
    if (e.is_regular_file()) ADD_FAILURE() << rel(e.path()) << " lies outside the core's module folders";
    if (e.is_directory())
      EXPECT_TRUE(modules.count(e.path().filename().string()))
          << rel(e.path()) << " has no module folder of the same name under " << rel(kCoreInclude);
  }
}

TEST(Layout, CoreModuleAllowancesFormNoCycle) {
  const auto modules = coreModules();
  for (const auto& [m, allowed] : modules)
    for (const auto& a : allowed)
      EXPECT_TRUE(modules.count(a)) << "core/" << m << "/README.md allows '" << a << "', which is no module";
  // Depth-first search for a back edge.
  std::map<std::string, int> state;  // 0 new, 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::function<void(const std::string&)> visit = [&](const std::string& m) {
    state[m] = 1;
    stack.push_back(m);
    for (const auto& a : modules.at(m)) {
      if (!modules.count(a)) continue;
      if (state[a] == 1) {
        std::string cycle;
        for (auto it = std::find(stack.begin(), stack.end(), a); it != stack.end(); ++it) cycle += *it + " -> ";
        ADD_FAILURE() << "the core modules' allowances form a cycle: " << cycle << a;
      } else if (state[a] == 0) {
        visit(a);
      }
    }
    stack.pop_back();
    state[m] = 2;
  };
  for (const auto& [m, allowed] : modules)
    if (state[m] == 0) visit(m);
}

TEST(Layout, CoreModulesIncludeOnlyWhatTheirReadmeAllows) {
  const auto modules = coreModules();
  int checked = 0;
  for (const fs::path& root : {kCoreInclude, kSource / "src/core"}) {
    for (const auto& file : sourcesUnder(root)) {
      const std::string module = fs::relative(file, root).begin()->string();
      if (!modules.count(module)) continue;  // reported by the test above
      for (const auto& inc : includesOf(file)) {
        const std::string target = coreModuleOf(inc);
        if (target.empty() || target == module) continue;
        ++checked;
        EXPECT_TRUE(modules.at(module).count(target))
            << rel(file) << " includes " << inc << ": core/" << module << " may include only what "
            << "include/pose_aware_depth/core/" << module << "/README.md allows (move the code, or "
            << "change the allowance there and in docs/ARCHITECTURE.md)";
      }
    }
  }
  EXPECT_GT(checked, 20) << "read too few cross-module includes: is the include pattern still right?";
}

TEST(Layout, LayersIncludeDownwardsOnly) {
  int files = 0;
  // core: no Torch, no ROS, no upper layer of ours.
  for (const fs::path& root : {kCoreInclude, kSource / "src/core", kSource / "test/core"}) {
    for (const auto& file : sourcesUnder(root)) {
      ++files;
      for (const auto& inc : includesOf(file)) {
        EXPECT_FALSE(mentions(inc, kTorchHeaders) || mentions(inc, kRosHeaders) ||
                     inc.rfind("pose_aware_depth/inference/", 0) == 0)
            << rel(file) << " includes " << inc << ": the core layer knows no Torch, no ROS and no upper layer";
      }
    }
  }
  // inference: no ROS; its public headers no Torch either (Torch stays inside src/inference).
  for (const fs::path& root : {kSource / "include/pose_aware_depth/inference", kSource / "src/inference"}) {
    const bool public_headers = root.string().find("/include/") != std::string::npos;
    for (const auto& file : sourcesUnder(root)) {
      ++files;
      for (const auto& inc : includesOf(file)) {
        EXPECT_FALSE(mentions(inc, kRosHeaders))
            << rel(file) << " includes " << inc << ": the inference layer knows no ROS";
        if (public_headers)
          EXPECT_FALSE(mentions(inc, kTorchHeaders))
              << rel(file) << " includes " << inc << ": public inference headers keep Torch out";
      }
    }
  }
  // ROS public headers keep Torch out too (the nodelet compiles without Torch's headers).
  for (const auto& file : sourcesUnder(kSource / "include/pose_aware_depth/ros")) {
    ++files;
    for (const auto& inc : includesOf(file))
      EXPECT_FALSE(mentions(inc, kTorchHeaders)) << rel(file) << " includes " << inc;
  }
  EXPECT_GT(files, 150) << "read too few files under " << kSource;
}

TEST(Layout, NoSourceFileOver600Lines) {
  for (const auto& file : sourcesUnder(kSource / "src")) {
    const std::string text = readFile(file);
    const auto lines = std::count(text.begin(), text.end(), '\n');
    EXPECT_LE(lines, 600) << rel(file) << " has " << lines << " lines: split it by concern (docs/ARCHITECTURE.md)";
  }
}
