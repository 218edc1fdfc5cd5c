// --scenes on the command line, in builds with and without the furnished rooms: another word than
// procedural or furniture is bad use (exit 2); furniture without catalogues (or without the
// libraries in this build) exits 1 with a message naming the Debian package to install.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"

namespace {

namespace fs = std::filesystem;

int run(const std::string& env, const std::string& args, std::string* log) {
  const fs::path out = fs::temp_directory_path() / ("padepth_scenes_" + std::to_string(::getpid()) + ".txt");
  const std::string cmd = env + " " + std::string(PADEPTH_EXE) + " " + args + " > " + out.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream f(out);
  *log = std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  fs::remove(out);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ScenesFlag, OtherWordsAreBadUseAndMissingCataloguesNameThePackage) {
  const std::string out = (fs::temp_directory_path() / ("padepth_scenes_out_" + std::to_string(::getpid()))).string();
  std::string log;
  EXPECT_EQ(run("", "synth --scenes kitchens --preset uniform --count 2 --out " + out, &log), 2) << log;
  EXPECT_NE(log.find("procedural or furniture"), std::string::npos) << log;
  EXPECT_EQ(run("", "poses --scenes 3 --preset uniform --count 2 --out " + out + ".csv", &log), 2) << log;
  const std::string empty = "PADEPTH_FURNITURE_DIR=" + out + "_no_catalogues";
  for (const std::string verb : {"synth --preset uniform --count 2 --out " + out, "poses --preset uniform --count 2 --out " + out + ".csv"}) {
    EXPECT_EQ(run(empty, verb + " --scenes furniture", &log), 1) << log;
    EXPECT_NE(log.find("sweethome3d-furniture"), std::string::npos) << log;
    if (!pose_aware_depth::furnishedScenesBuilt()) EXPECT_NE(log.find("libembree-dev"), std::string::npos) << log;
  }
  EXPECT_FALSE(fs::exists(out)) << "a failed run left a dataset folder";
}

TEST(ScenesFlag, SceneSourceWords) {
  using pose_aware_depth::SceneSourceKind;
  EXPECT_EQ(pose_aware_depth::parseSceneSourceKind("furniture"), SceneSourceKind::kFurniture);
  EXPECT_EQ(pose_aware_depth::parseSceneSourceKind("procedural"), SceneSourceKind::kProcedural);
  EXPECT_STREQ(pose_aware_depth::sceneSourceKindName(SceneSourceKind::kFurniture), "furniture");
  EXPECT_THROW(pose_aware_depth::parseSceneSourceKind("Furniture"), pose_aware_depth::InputError);
}

}  // namespace
