// scripts/merge_datasets.py (the robot recipe's Natural + Uniform training folder) end to end: two
// folders rendered by `padepth synth` merge into one that DatasetReader accepts, with renumbered
// frames, disjoint scenes, the sources' images and poses, merged splits, and the refusals.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../../common/shell_command.h"
#include "pose_aware_depth/core/data/dataset_io.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;
using pad::test_shell::quote;
using pad::test_shell::readText;
using pad::test_shell::runCommand;

namespace {

// The scripts folder beside test/data (the core tests know the data folder only).
std::string mergeScript() {
  return (fs::path(PADEPTH_TEST_DATA_DIR).parent_path().parent_path() / "scripts" / "merge_datasets.py").string();
}

class MergeDatasets : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = (fs::temp_directory_path() / ("padepth_merge_" + std::to_string(::getpid()))).string();
    fs::remove_all(root_);
    fs::create_directories(root_);
    // 3 rooms x 2 frames each, small images; the third folder has another focal length.
    for (const auto& [name, args] : {std::pair<std::string, std::string>{"natural", "--preset interiornet --seed 5"},
                                     {"uniform", "--preset uniform --seed 6"},
                                     {"other_camera", "--preset uniform --seed 6 --fx 50"}}) {
      const auto r = runCommand(std::string(PADEPTH_EXE) + " synth " + args + " --count 6 --frames-per-scene 2 " +
                                    "--width 64 --height 48 --threads 1 --quiet --out " + quote(root_ + "/" + name),
                                root_ + "/synth.log");
      synth_ok_ = synth_ok_ && r.exit_code == 0;
    }
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  void SetUp() override { ASSERT_TRUE(synth_ok_) << "padepth synth failed, see " << root_ << "/synth.log"; }

  static pad::test_shell::CommandResult merge(const std::string& out, const std::string& sources) {
    return runCommand("/usr/bin/python3 " + quote(mergeScript()) + " --out " + quote(out) + " " + sources,
                      root_ + "/merge.log");
  }

  static std::string root_;
  static bool synth_ok_;
};
std::string MergeDatasets::root_;
bool MergeDatasets::synth_ok_ = true;

std::set<std::int64_t> listIds(const std::string& path) {
  const std::vector<std::int64_t> v = pad::readFrameList(path);
  return {v.begin(), v.end()};
}

TEST_F(MergeDatasets, MergedFolderHoldsBothSourcesRenumbered) {
  const std::string out = root_ + "/merged";
  const auto r = merge(out, quote(root_ + "/natural") + " " + quote(root_ + "/uniform"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("12 frames from 2 folders"), std::string::npos) << r.output;

  const pad::DatasetReader a(root_ + "/natural"), b(root_ + "/uniform"), m(out);
  ASSERT_EQ(m.records().size(), 12u);
  int max_scene_a = -1;
  for (const auto& rec : a.records()) max_scene_a = std::max<int>(max_scene_a, rec.scene_id);
  for (std::size_t i = 0; i < 12; ++i) {
    const pad::FrameRecord& got = m.records()[i];
    const pad::FrameRecord& src = i < 6 ? a.records()[i] : b.records()[i - 6];
    const std::string src_dir = root_ + (i < 6 ? "/natural" : "/uniform");
    EXPECT_EQ(got.id, static_cast<std::int64_t>(i));
    // Scenes of the second folder come after the first's, so none is shared.
    EXPECT_EQ(got.scene_id, src.scene_id + (i < 6 ? 0 : max_scene_a + 1)) << i;
    EXPECT_EQ(got.pose.pitch, src.pose.pitch) << i;
    EXPECT_EQ(got.pose.height, src.pose.height) << i;
    EXPECT_EQ(readText(pad::rgbPath(out, got.id)), readText(pad::rgbPath(src_dir, src.id))) << i;
    EXPECT_EQ(readText(pad::depthPath(out, got.id)), readText(pad::depthPath(src_dir, src.id))) << i;
  }
  // Each merged split is the union of the sources' lists, renumbered.
  for (const char* split : {"train", "val", "test"}) {
    std::set<std::int64_t> want;
    for (std::int64_t id : listIds(root_ + "/natural/splits/" + split + ".txt")) want.insert(id);
    for (std::int64_t id : listIds(root_ + "/uniform/splits/" + split + ".txt")) want.insert(id + 6);
    if (want.empty()) continue;
    EXPECT_EQ(listIds(out + "/splits/" + split + ".txt"), want) << split;
  }
  // The metadata names the sources and an id that model contracts record.
  const std::string meta = readText(out + "/meta.json");
  EXPECT_NE(meta.find("\"dataset_id\": \"merged-natural+uniform-"), std::string::npos) << meta.substr(0, 400);
  EXPECT_NE(meta.find("\"frames_csv_sha256\""), std::string::npos);
  EXPECT_EQ(meta.find(root_), std::string::npos) << "no machine paths in meta.json";
}

TEST_F(MergeDatasets, RefusesOtherIntrinsicsAndAnExistingOutput) {
  const std::string out = root_ + "/refused";
  auto r = merge(out, quote(root_ + "/natural") + " " + quote(root_ + "/other_camera"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("intrinsics"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("other_camera"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));

  fs::create_directories(out);
  r = merge(out, quote(root_ + "/natural"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("exists"), std::string::npos) << r.output;

  r = merge(root_ + "/from_nothing", quote(root_ + "/no_such_folder"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no frames.csv"), std::string::npos) << r.output;
}

// `padepth bag-to-dataset` writes meta.json with "intrinsics": null (each frame carries its own in
// frames.csv), so the camera check reads the frames: such a folder merges with generated frames of the
// same camera, and is refused beside another camera all the same.
TEST_F(MergeDatasets, TheCameraCheckReadsTheFramesNotMetaJson) {
  for (const char* name : {"natural", "other_camera"}) {
    const std::string copy = root_ + "/" + name + "_null_meta";
    fs::remove_all(copy);
    fs::copy(root_ + "/" + name, copy, fs::copy_options::recursive);
    const auto r = runCommand("/usr/bin/python3 -c \"import json,sys; p=sys.argv[1]; j=json.load(open(p)); "
                              "j['intrinsics']=None; json.dump(j,open(p,'w'))\" " +
                                  quote(copy + "/meta.json"),
                              root_ + "/null_meta.log");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    ASSERT_NE(readText(copy + "/meta.json").find("\"intrinsics\": null"), std::string::npos);
  }
  const std::string out = root_ + "/merged_null_meta";
  auto r = merge(out, quote(root_ + "/natural_null_meta") + " " + quote(root_ + "/uniform"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const pad::DatasetReader m(out), u(root_ + "/uniform");
  ASSERT_EQ(m.records().size(), 12u);
  EXPECT_EQ(m.records()[6].intrinsics.fx, u.records()[0].intrinsics.fx);
  // The merged meta.json summarises the camera again (here from the second source's meta.json).
  const nlohmann::json meta = nlohmann::json::parse(readText(out + "/meta.json"));
  ASSERT_TRUE(meta["intrinsics"].is_object()) << meta.dump().substr(0, 400);
  EXPECT_EQ(meta["intrinsics"]["fx"].get<double>(), u.records()[0].intrinsics.fx);
  EXPECT_EQ(meta["intrinsics"]["width"].get<int>(), 64);
  // With no source's meta.json to take it from, the summary is built from the frames.
  r = merge(root_ + "/merged_frames_only", quote(root_ + "/natural_null_meta"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json alone = nlohmann::json::parse(readText(root_ + "/merged_frames_only/meta.json"));
  ASSERT_TRUE(alone["intrinsics"].is_object()) << alone.dump().substr(0, 400);
  EXPECT_EQ(alone["intrinsics"]["fx"].get<double>(), m.records()[0].intrinsics.fx);
  EXPECT_EQ(alone["intrinsics"]["height"].get<int>(), 48);

  r = merge(root_ + "/refused_null_meta", quote(root_ + "/natural") + " " + quote(root_ + "/other_camera_null_meta"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("other_camera_null_meta: frame 0 has intrinsics (fx 50"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(root_ + "/refused_null_meta"));
}

}  // namespace
