// `padepth synth|poses --scenes furniture` end to end on a catalogue written here (boxes of every
// role, PADEPTH_FURNITURE_DIR): a dataset that DatasetReader reads, byte-identical for any --threads,
// meta.json crediting every model used with its creator and licence, and a pose pool that records
// its furnished rooms so that `synth --poses` renders the same frames.
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "furniture_fixtures.h"
#include "pose_aware_depth/core/data/dataset_io.h"

namespace pose_aware_depth {
namespace {

using namespace furniture_test;

int run(const std::string& env, const std::string& args, std::string* log) {
  const std::string out = scratch("cli_log") + "/log.txt";
  const int status = std::system((env + " " + std::string(PADEPTH_EXE) + " " + args + " > " + out + " 2>&1").c_str());
  std::ifstream f(out);
  *log = std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

TEST(FurnitureCli, SynthWritesACreditedDatasetTheSameForAnyThreadCount) {
  const std::string cat = scratch("cli_catalogue");
  writeBoxCatalogue(cat + "/boxes.sh3f", roomSpecs());
  // Its own model cache: the second and later runs read the models from it.
  const std::string env = "PADEPTH_FURNITURE_DIR=" + cat + " PADEPTH_FURNITURE_CACHE=" + cat + "/cache";
  const std::string work = scratch("cli_work");
  const std::string pool = "--preset uniform --count 8 --frames-per-scene 4 --seed 3";
  const std::string common = pool + " --width 64 --height 48 --fx 50";
  std::string log;
  ASSERT_EQ(run(env, "synth --scenes furniture " + common + " --threads 1 --out " + work + "/a", &log), 0) << log;
  ASSERT_EQ(run(env, "synth --scenes furniture " + common + " --threads 2 --quiet --out " + work + "/b", &log), 0) << log;
  ASSERT_EQ(run(env, "poses --scenes furniture " + pool + " --out " + work + "/pool.csv", &log), 0) << log;
  EXPECT_NE(log.find("1 of 1 catalogues from the cache"), std::string::npos) << log;
  ASSERT_EQ(run(env, "synth --poses " + work + "/pool.csv --width 64 --height 48 --fx 50 --quiet --out " + work + "/c", &log),
            0) << log;
  EXPECT_NE(bytes(work + "/pool.csv").find("# scenes=furniture"), std::string::npos);

  const DatasetReader a(work + "/a");
  ASSERT_EQ(a.size(), 8u);
  const nlohmann::json& meta = a.meta();
  EXPECT_EQ(meta["scene_source"], "furniture");
  ASSERT_TRUE(meta.contains("furniture"));
  EXPECT_EQ(meta["furniture"]["catalogues"][0]["license"], "Creative Commons Attribution 3.0 license");
  ASSERT_GE(meta["furniture"]["models_used"].size(), 5u);
  for (const auto& m : meta["furniture"]["models_used"]) {
    EXPECT_EQ(m["creator"], "Tester");
    EXPECT_EQ(m["catalogue"], "boxes.sh3f");
    EXPECT_FALSE(m["name"].get<std::string>().empty());
  }
  EXPECT_EQ(meta["furniture"]["models_skipped"].size(), 0u);
  for (const FrameRecord& r : a.records()) {
    for (const char* other : {"/b", "/c"}) {
      EXPECT_EQ(bytes(rgbPath(work + "/a", r.id)), bytes(rgbPath(work + other, r.id))) << other << " " << r.id;
      EXPECT_EQ(bytes(depthPath(work + "/a", r.id)), bytes(depthPath(work + other, r.id))) << other << " " << r.id;
    }
    const DatasetFrame f = a.frame(static_cast<std::size_t>(&r - a.records().data()));
    // Depth is valid except where a window shows the outside.
    EXPECT_GT(cv::countNonZero(f.depth == f.depth), f.depth.total() / 2) << r.id;
  }
  // The procedural rooms' meta.json carries no furniture keys.
  ASSERT_EQ(run("", "synth " + common + " --quiet --out " + work + "/p", &log), 0) << log;
  EXPECT_FALSE(DatasetReader(work + "/p").meta().contains("furniture"));
  EXPECT_EQ(run(env, "synth --scenes furniture --realism all " + common + " --out " + work + "/r", &log), 2) << log;
}

}  // namespace
}  // namespace pose_aware_depth
