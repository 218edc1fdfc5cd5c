// `padepth synth` end to end: a dataset folder that DatasetReader accepts, byte-identical files for
// any --threads, split lists that partition the frames by scene, and the exit codes of bad use.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "../../common/scratch_dir.h"
#include "pose_aware_depth/core/data/dataset_io.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;

namespace {

std::string tempPath(const std::string& tag) {
  static const std::string dir = pad::test_scratch::scratchDir("synth_cli");
  return dir + "/" + tag;
}

/// Runs padepth with arguments; returns the exit code, output in *log.
int runPadepth(const std::string& args, std::string* log = nullptr) {
  const std::string out = tempPath("log") + ".txt";
  const std::string cmd = std::string(PADEPTH_EXE) + " " + args + " > " + out + " 2>&1";
  const int status = std::system(cmd.c_str());
  if (log) {
    std::ifstream f(out);
    *log = std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  fs::remove(out);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string readBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace

TEST(SynthCli, PresetDatasetIsDeterministicAndSplitByScene) {
  const std::string a = tempPath("a"), b = tempPath("b");
  fs::remove_all(a);
  fs::remove_all(b);
  const std::string common =
      "synth --preset uniform --count 40 --frames-per-scene 2 --seed 5 --width 64 --height 48 --fx 60 --noise 2 --quiet";
  std::string log;
  ASSERT_EQ(runPadepth(common + " --threads 1 --out " + a + " --preview " + a + "/sheet.png", &log), 0) << log;
  ASSERT_EQ(runPadepth(common + " --threads 3 --out " + b, &log), 0) << log;

  const pad::DatasetReader ra(a);
  ASSERT_EQ(ra.size(), 40u);
  EXPECT_EQ(ra.meta()["format_version"], pad::kDatasetFormatVersion);
  EXPECT_EQ(ra.meta()["seed"], 5);
  EXPECT_TRUE(fs::exists(a + "/sheet.png"));
  EXPECT_EQ(readBytes(a + "/frames.csv"), readBytes(b + "/frames.csv"));
  for (const pad::FrameRecord& r : ra.records()) {
    EXPECT_EQ(readBytes(pad::rgbPath(a, r.id)), readBytes(pad::rgbPath(b, r.id))) << r.id;
    EXPECT_EQ(readBytes(pad::depthPath(a, r.id)), readBytes(pad::depthPath(b, r.id))) << r.id;
    const pad::DatasetFrame f = ra.frame(&r - ra.records().data());
    // Generated cameras are inside closed rooms: every depth pixel valid.
    EXPECT_EQ(cv::countNonZero(f.depth != f.depth), 0) << r.id;
  }
  // Splits: every frame in exactly one list; scenes never shared between lists.
  std::map<std::int64_t, int> scene_of;
  for (const auto& r : ra.records()) scene_of[r.id] = r.scene_id;
  std::set<std::int64_t> all;
  std::vector<std::set<int>> scenes(3);
  int part = 0;
  for (const char* name : {"train", "val", "test"}) {
    const auto ids = pad::readFrameList(a + "/splits/" + name + ".txt");
    EXPECT_FALSE(ids.empty()) << name;
    for (auto id : ids) {
      EXPECT_TRUE(all.insert(id).second) << id;
      scenes[part].insert(scene_of.at(id));
    }
    ++part;
  }
  EXPECT_EQ(all.size(), 40u);
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      for (int s : scenes[i]) EXPECT_EQ(scenes[j].count(s), 0u) << "scene " << s;
  EXPECT_EQ(scenes[2].size(), 3u);  // 20 scenes -> 3 test (15 %), 2 val, 15 train (subset_sampler.h)
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(SynthCli, PosePoolRowsKeepTheirIds) {
  const std::string dir = tempPath("pool");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string log;
  ASSERT_EQ(runPadepth("poses --preset scannet --count 6 --seed 2 --out " + dir + "/pool.csv", &log), 0) << log;
  // Keep rows 1, 4, 5 only (a subset): ids must survive into the dataset's file names.
  std::ifstream in(dir + "/pool.csv");
  std::ofstream out(dir + "/subset.csv");
  std::string line;
  int data_row = -1;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("id,", 0) == 0) {
      out << line << "\n";
      continue;
    }
    ++data_row;
    if (data_row == 1 || data_row == 4 || data_row == 5) out << line << "\n";
  }
  out.close();
  ASSERT_EQ(runPadepth("synth --poses " + dir + "/subset.csv --width 32 --height 24 --fx 30 --quiet --out " + dir + "/ds", &log), 0) << log;
  const pad::DatasetReader r(dir + "/ds");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.records()[0].id, 1);
  EXPECT_EQ(r.records()[2].id, 5);
  EXPECT_TRUE(fs::exists(dir + "/ds/rgb/000004.png"));
  EXPECT_EQ(r.meta()["preset"], "scannet");
  // Writing again into the same folder needs --overwrite (exit 2: an output that may not be written).
  EXPECT_EQ(runPadepth("synth --poses " + dir + "/subset.csv --quiet --out " + dir + "/ds", &log), 2);
  EXPECT_NE(log.find("exists already (a dataset folder written by padepth)"), std::string::npos) << log;
  EXPECT_NE(log.find("pass --overwrite"), std::string::npos) << log;
  fs::remove_all(dir);
}

TEST(SynthCli, BadUseGivesExitCodes) {
  std::string log;
  EXPECT_EQ(runPadepth("synth --help", &log), 0);
  for (const char* flag : {"--poses", "--preset", "--count", "--noise", "--threads", "--preview", "--fx", "--cy"})
    EXPECT_NE(log.find(flag), std::string::npos) << flag;
  EXPECT_EQ(runPadepth("synth --out /tmp/x", &log), 2) << log;                           // no source
  EXPECT_EQ(runPadepth("synth --preset uniform --out /tmp/x", &log), 2) << log;          // no --count
  EXPECT_EQ(runPadepth("synth --poses a.csv --preset uniform --out /tmp/x", &log), 2);   // both
  EXPECT_EQ(runPadepth("synth --preset uniform --count 2 --fx -1 --out /tmp/x", &log), 2);
  EXPECT_NE(log.find("fx"), std::string::npos) << log;
  EXPECT_EQ(runPadepth("synth --preset uniform --count 2 --noise -1 --out /tmp/x", &log), 2);
  EXPECT_EQ(runPadepth("synth --preset uniform --count 2 --realism clutter,glitter --out /tmp/x", &log), 2);
  EXPECT_NE(log.find("unknown option 'glitter'"), std::string::npos) << log;
  const std::string missing = tempPath("missing") + ".csv";
  EXPECT_EQ(runPadepth("synth --poses " + missing + " --out " + tempPath("never"), &log), 1);
  EXPECT_NE(log.find(missing), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(tempPath("never")));
}

// --realism: deterministic for any --threads, recorded in meta.json, and off leaves meta.json as it
// was (no realism keys), so datasets of today's look keep their ids.
TEST(SynthCli, RealismOptionsAreDeterministicAndRecorded) {
  const std::string a = tempPath("ra"), b = tempPath("rb"), c = tempPath("rc");
  for (const std::string& d : {a, b, c}) fs::remove_all(d);
  const std::string common =
      "synth --preset interiornet --count 12 --frames-per-scene 4 --seed 5 --width 64 --height 48 --fx 60 --quiet";
  std::string log;
  ASSERT_EQ(runPadepth(common + " --realism all --threads 1 --out " + a, &log), 0) << log;
  ASSERT_EQ(runPadepth(common + " --realism all --threads 3 --out " + b, &log), 0) << log;
  ASSERT_EQ(runPadepth(common + " --threads 2 --out " + c, &log), 0) << log;
  const pad::DatasetReader ra(a), rc(c);
  EXPECT_EQ(ra.meta()["realism"], nlohmann::json({"materials", "clutter", "thin", "exposure", "ao"}));
  EXPECT_EQ(ra.meta()["scene_params"]["realism"], 15);
  EXPECT_EQ(ra.meta()["render"]["ambient_occlusion"], true);
  EXPECT_FALSE(rc.meta().contains("realism"));
  EXPECT_FALSE(rc.meta()["scene_params"].contains("realism"));
  EXPECT_FALSE(rc.meta()["render"].contains("ambient_occlusion"));
  int differ = 0;
  for (const pad::FrameRecord& r : ra.records()) {
    EXPECT_EQ(readBytes(pad::rgbPath(a, r.id)), readBytes(pad::rgbPath(b, r.id))) << r.id;
    EXPECT_EQ(readBytes(pad::depthPath(a, r.id)), readBytes(pad::depthPath(b, r.id))) << r.id;
    differ += readBytes(pad::rgbPath(a, r.id)) != readBytes(pad::rgbPath(c, r.id));
  }
  EXPECT_EQ(differ, 12);  // every frame looks different with the options on
  for (const std::string& d : {a, b, c}) fs::remove_all(d);
}
