// scripts/mount_transfer.sh run small (one short training room, 64x48 bags, 2 fine-tuning steps): the
// whole chain synth-bag -> bag-to-dataset -> train (both shipped parents) -> bag-eval -> report, the
// JSON in exactly the documented shape with every model scored on every test bag, a rerun that skips
// the finished steps, bad flags (exit 2) and a failing step that is named and leaves its work behind.
// The figures themselves mean nothing at this size; the full run's are in docs/MOUNT_TRANSFER.md.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "bag_test_support.h"

namespace pose_aware_depth {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const char* const kModels[] = {"parent_cpp_pda", "parent_vanilla", "finetuned_cpp_pda", "finetuned_vanilla"};

std::string script(const std::string& env, const std::string& args) {
  // Small sizes: 6 s + 2 x 3 s of bags at 4 Hz, batch 4, 2 steps with one validation, one thread (on a
  // busy machine one LibTorch thread is the faster choice). Both tests took 100 s of wall time (22 s of CPU)
  // on the 2-core development machine under a load average of 10.
  return "TRAIN_ROOMS=1 TRAIN_SECONDS=6 TEST_SECONDS=3 RATE=4 WIDTH=64 HEIGHT=48 BATCH=4 VAL_EVERY=2 NICE=0 "
         "PADEPTH=" + std::string(PADEPTH_EXE) + " " + env + " " + std::string(PADEPTH_SOURCE_DIR) +
         "/scripts/mount_transfer.sh --steps 2 --seed 2 --threads 1 " + args;
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

TEST(MountTransfer, SmallRunWritesTheJsonWithEveryModelScoredOnEveryBag) {
  const std::string out = bagtest::scratchDir() + "/mount_transfer";
  const bagtest::CommandResult r = bagtest::runCommand(script("", "--out " + out + " --mount-b 0.9,70"));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const json j = readJson(out + "/mount_transfer.json");
  // Exactly the shape: these keys and no others, at every level.
  std::set<std::string> keys;
  for (const auto& kv : j.items()) keys.insert(kv.key());
  EXPECT_EQ(keys, (std::set<std::string>{"mount_a", "mount_b", "steps", "models"})) << j.dump(1);
  EXPECT_EQ(j["mount_a"], json::array({0.45, 90.0}));
  EXPECT_EQ(j["mount_b"], json::array({0.9, 70.0}));
  EXPECT_EQ(j["steps"], 2);
  ASSERT_TRUE(j["models"].is_object());
  EXPECT_EQ(j["models"].size(), 4u);
  for (const char* name : kModels) {
    ASSERT_TRUE(j["models"].contains(name)) << name;
    const json& m = j["models"][name];
    EXPECT_EQ(m.size(), 2u) << name;
    for (const char* mount : {"mount_a", "mount_b"}) {
      ASSERT_TRUE(m.contains(mount)) << name << " " << mount;
      EXPECT_EQ(m[mount].size(), 2u) << name << " " << mount;
      ASSERT_TRUE(m[mount]["abs_rel"].is_number()) << name << " " << mount;
      ASSERT_TRUE(m[mount]["delta1"].is_number()) << name << " " << mount;
      EXPECT_GT(m[mount]["abs_rel"].get<double>(), 0.0);
      EXPECT_TRUE(std::isfinite(m[mount]["abs_rel"].get<double>()));
      EXPECT_GE(m[mount]["delta1"].get<double>(), 0.0);
      EXPECT_LE(m[mount]["delta1"].get<double>(), 1.0);
    }
  }
  // Every model scored on every test bag, on the same frames (bag-eval scores a frame only when every
  // model gave depth for it), and the JSON's figures are bag-eval's pooled ones.
  for (const char* mount : {"a", "b"}) {
    const json e = readJson(out + "/intermediate/evals/test_" + std::string(mount) + "/metrics.json");
    ASSERT_EQ(e["models"].size(), 4u);
    const long long frames = e["models"][0]["counts"]["frames_scored"].get<long long>();
    EXPECT_GE(frames, 8) << mount;
    for (const json& m : e["models"]) {
      EXPECT_EQ(m["counts"]["frames_scored"].get<long long>(), frames) << m["label"];
      const std::string label = m["label"].get<std::string>();
      EXPECT_EQ(j["models"][label]["mount_" + std::string(mount)]["abs_rel"], m["metrics"]["pooled"]["abs_rel"]);
    }
  }
  // The fine-tuned models are new weights, not copies of their parents.
  EXPECT_NE(j["models"]["finetuned_cpp_pda"]["mount_b"]["abs_rel"], j["models"]["parent_cpp_pda"]["mount_b"]["abs_rel"]);
  EXPECT_NE(j["models"]["finetuned_vanilla"]["mount_b"]["abs_rel"], j["models"]["parent_vanilla"]["mount_b"]["abs_rel"]);
  EXPECT_TRUE(fs::exists(out + "/report.md"));
  EXPECT_GT(fs::file_size(out + "/mount_b_breakdown.png"), 1000u);
  std::ifstream md(out + "/report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("| finetuned_vanilla |"), std::string::npos) << report;
  EXPECT_NE(report.find("## Targets"), std::string::npos) << report;

  // A rerun of the same command skips every finished step and writes the same JSON.
  const bagtest::CommandResult again = bagtest::runCommand(script("", "--out " + out + " --mount-b 0.9,70"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  for (const char* started : {"] synth-bag ", "] bag-to-dataset ", "] fine-tune ", "] bag-eval "}) {
    EXPECT_EQ(again.output.find(started), std::string::npos) << started << again.output;
  }
  EXPECT_NE(again.output.find("] report"), std::string::npos) << again.output;
  EXPECT_EQ(readJson(out + "/mount_transfer.json"), j);
  // Other flags on the same folder are refused (the work would mix two experiments).
  const bagtest::CommandResult other = bagtest::runCommand(script("", "--out " + out + " --mount-b 1.0,70"));
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("another configuration"), std::string::npos) << other.output;
}

TEST(MountTransfer, BadFlagsExit2AndAFailingStepIsNamed) {
  const std::string out = bagtest::scratchDir() + "/mount_transfer_bad";
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {{"--mount-b 3.5,65", "(0.05, 3) m"},
                        {"--mount-a 0.45,180", "(0, 180) deg"},
                        {"--mount-a 0.45", "HEIGHT_M,PITCH_DEG"},
                        {"--steps 0", "--steps"},
                        {"", "--out"}};
  for (const Case& c : cases) {
    const bagtest::CommandResult r = bagtest::runCommand(script("", c.args + (c.expect == "--out" ? "" : " --out " + out)));
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists(out)) << "bad flags must not start an intermediate folder";

  // A parent that is no model: the bags and the dataset are made, then the first fine-tuning fails;
  // the script names that step and its log and keeps the intermediate folder.
  const std::string not_a_model = bagtest::scratchDir() + "/not_a_model.pt";
  std::ofstream(not_a_model) << "not a TorchScript file\n";
  const bagtest::CommandResult r = bagtest::runCommand(script("PARENT_CPP=" + not_a_model, "--out " + out));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("step 'fine-tune finetuned_cpp_pda' FAILED"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("kept for inspection"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out + "/intermediate/data/train_a/frames.csv"));
  EXPECT_TRUE(fs::exists(out + "/intermediate/logs/fine-tune_finetuned_cpp_pda.log"));
  EXPECT_FALSE(fs::exists(out + "/mount_transfer.json"));
}

}  // namespace
}  // namespace pose_aware_depth
