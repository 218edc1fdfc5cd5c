// Data-parallel training on c10d (distributed.h, issue 17): the rendezvous variables, the shards of an
// epoch, and `padepth train` with 2 ranks on 127.0.0.1 (started by --nproc 2 and by hand with RANK /
// WORLD_SIZE / LOCAL_RANK / MASTER_ADDR / MASTER_PORT): the same weights as one process with the global
// batch, a run without gradient averaging that does not agree, stop + resume, a killed rank, the bad
// inputs of the issue, and BatchNorm models still converging.
//
// Fixture: 16 frames of 64x48 from the `interiornet` preset (train: 12 frames of scenes 0-2, val: 4 of
// scene 3), written as a dataset folder; GroupNorm and BatchNorm UNets of base width 4, 2 poolings,
// 32x24 input, made once by one /usr/bin/python3 process.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../common/shell_command.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/distributed.h"

namespace pose_aware_depth {
namespace {
namespace fs = std::filesystem;
using test_shell::quote;
using test_shell::readText;
using test_shell::runCommand;

constexpr int kFrames = 16;
constexpr int kTrainFrames = 12;
constexpr std::uint64_t kDataSeed = 11;

std::string tempDir(const std::string& tag) {
  std::string templ = (fs::temp_directory_path() / ("padepth_test_" + tag + "_XXXXXX")).string();
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed");
  return buf.data();
}

/// A free port on 127.0.0.1 (bound to 0 and released).
int freePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

DistributedEnv envOf(const std::map<std::string, std::string>& vars) {
  return distributedEnvFromEnvironment([&](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  });
}

std::string errorOf(const std::map<std::string, std::string>& vars) {
  try {
    envOf(vars);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DistributedEnvTest, ReadsTorchrunAndSlurmVariables) {
  EXPECT_FALSE(envOf({}).enabled());
  EXPECT_EQ(envOf({}).source, "none");
  const DistributedEnv one = envOf({{"RANK", "0"}, {"WORLD_SIZE", "1"}});
  EXPECT_FALSE(one.enabled());
  const DistributedEnv t = envOf({{"RANK", "3"}, {"WORLD_SIZE", "4"}, {"LOCAL_RANK", "1"},
                                  {"MASTER_ADDR", "node7"}, {"MASTER_PORT", "29500"}});
  EXPECT_TRUE(t.enabled());
  EXPECT_EQ(t.rank, 3);
  EXPECT_EQ(t.world_size, 4);
  EXPECT_EQ(t.local_rank, 1);
  EXPECT_EQ(t.master_addr, "node7");
  EXPECT_EQ(t.master_port, 29500);
  EXPECT_EQ(t.source, "torchrun");
  const DistributedEnv s = envOf({{"SLURM_PROCID", "1"}, {"SLURM_NTASKS", "2"}, {"SLURM_LOCALID", "1"},
                                  {"MASTER_ADDR", "127.0.0.1"}, {"MASTER_PORT", "1234"}});
  EXPECT_EQ(s.source, "slurm");
  EXPECT_EQ(s.rank, 1);
  EXPECT_EQ(s.world_size, 2);
  EXPECT_EQ(s.local_rank, 1);
  // torchrun's variables win over Slurm's (torchrun inside an allocation).
  EXPECT_EQ(envOf({{"RANK", "0"}, {"WORLD_SIZE", "1"}, {"SLURM_PROCID", "5"}, {"SLURM_NTASKS", "8"}}).world_size, 1);
}

TEST(DistributedEnvTest, InconsistentVariablesAreErrors) {
  EXPECT_NE(errorOf({{"RANK", "2"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}})
                .find("RANK=2 is not below WORLD_SIZE=2"), std::string::npos);
  EXPECT_NE(errorOf({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "1"}}).find("MASTER_ADDR is not set"),
            std::string::npos);
  EXPECT_NE(errorOf({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}}).find("MASTER_PORT is not set"),
            std::string::npos);
  EXPECT_NE(errorOf({{"RANK", "0"}}).find("WORLD_SIZE is not"), std::string::npos);
  EXPECT_NE(errorOf({{"WORLD_SIZE", "2"}}).find("RANK is not"), std::string::npos);
  EXPECT_NE(errorOf({{"RANK", "x"}, {"WORLD_SIZE", "2"}}).find("RANK='x'"), std::string::npos);
  EXPECT_NE(errorOf({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "70000"}})
                .find("MASTER_PORT='70000'"), std::string::npos);
  EXPECT_NE(errorOf({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}}).find("Slurm sets neither"), std::string::npos);
}

// The trainer cuts every global batch of an epoch's plan with shardOfBatch: over an epoch (batches of
// batch x world frames, the last one short) the shards must be disjoint in positions and cover the plan.
TEST(DistributedShardTest, ShardsOfAnEpochAreDisjointAndCoverThePlan) {
  for (const std::size_t n : {1u, 7u, 12u, 23u, 64u}) {
    for (const std::size_t per_rank : {1u, 4u, 5u}) {
      for (const int world : {1, 2, 3, 8}) {
        const std::size_t global = per_rank * static_cast<std::size_t>(world);
        std::vector<int> owner(n, -1);
        for (std::size_t start = 0; start < n; start += global) {
          const std::size_t count = std::min(global, n - start);
          for (int r = 0; r < world; ++r) {
            const ShardRange s = shardOfBatch(count, per_rank, r, world);
            EXPECT_LE(s.size(), per_rank);
            for (std::size_t p = s.begin; p < s.end; ++p) {
              ASSERT_LT(start + p, n);
              EXPECT_EQ(owner[start + p], -1) << "position " << start + p << " in two shards";
              owner[start + p] = r;
            }
          }
        }
        for (std::size_t p = 0; p < n; ++p) EXPECT_GE(owner[p], 0) << "position " << p << " in no shard";
      }
    }
  }
}

class DistributedTrainTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = tempDir("distributed");
    data_dir_ = root_ + "/data";
    PosePreset preset = posePreset("interiornet");
    preset.frames_per_scene = 4;
    const std::vector<PoseSample> pool = generatePosePool(preset, kFrames, kDataSeed, {}, 1);
    const CameraIntrinsics K = CameraIntrinsics::centred(64, 48, 55.0);
    createDatasetFolder(data_dir_);
    std::vector<FrameRecord> records;
    std::map<int, Scene> scenes;
    for (const PoseSample& row : pool) {
      if (!scenes.count(row.scene_id)) scenes[row.scene_id] = makeScene(kDataSeed, row.scene_id);
      const RenderedFrame f = renderFrame(scenes[row.scene_id], K, row.worldFromCamera());
      FrameRecord rec = makeFrameRecord(row.id, row.scene_id, K, row.worldFromCamera());
      writeFrameImages(data_dir_, row.id, f.rgb, f.depth);
      records.push_back(rec);
      if (row.id >= kTrainFrames) {
        RgbdSample s;
        s.rgb = f.rgb;
        s.depth = f.depth;
        s.intrinsics = K;
        s.pose = rec.pose;
        val_.push_back(s);
      }
    }
    writeFramesCsv(data_dir_ + "/frames.csv", records);
    writeMetaJson(data_dir_ + "/meta.json", {{"preset", "interiornet"}, {"seed", kDataSeed}, {"test", true}});
    fs::create_directories(data_dir_ + "/splits");
    std::vector<std::int64_t> train_ids, val_ids;
    for (int i = 0; i < kFrames; ++i) (i < kTrainFrames ? train_ids : val_ids).push_back(i);
    writeFrameList(data_dir_ + "/splits/train.txt", train_ids);
    writeFrameList(data_dir_ + "/splits/val.txt", val_ids);

    gn_model_ = root_ + "/unet_gn_cpp.pt";
    bn_model_ = root_ + "/unet_bn_cpp.pt";
    const std::string py = root_ + "/make.py";
    std::ofstream(py) << "import argparse, sys\n"
                      << "sys.path.insert(0, '" << PADEPTH_SOURCE_DIR << "/scripts')\n"
                      << "import make_models as mm\n"
                      << "def ns(**k):\n"
                      << "    d = dict(arch='unet', encoding='cpp', width=32, height=24, base=4, poolings=2,\n"
                      << "             ceiling=3.0, tau=20.0, seed=3)\n"
                      << "    d.update(k)\n"
                      << "    return argparse.Namespace(**d)\n"
                      << "mm.build(ns(arch='unet_gn', out='" << gn_model_ << "'))\n"
                      << "mm.build(ns(arch='unet', out='" << bn_model_ << "'))\n";
    make_models_rc_ = std::system(("/usr/bin/python3 " + py + " > " + root_ + "/make.log 2>&1").c_str());
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  void SetUp() override { ASSERT_EQ(make_models_rc_, 0) << "make_models.py failed, see " << root_ << "/make.log"; }

  /// `padepth train` on the fixture (mode cpp, 1 thread, 1 worker, lr 1e-2 so that runs which differ
  /// in their gradients differ clearly after a few steps) writing `out`, with extra flags.
  static std::string trainCommand(const std::string& out, const std::string& extra,
                                  const std::string& model = "") {
    return std::string(PADEPTH_EXE) + " train --data " + quote(data_dir_) +
           " --train-list splits/train.txt --val-list splits/val.txt --mode cpp --init " +
           quote(model.empty() ? gn_model_ : model) + " --threads 1 --workers 1 --seed 4 --lr 1e-2 --quiet --out " +
           quote(out) + " " + extra;
  }
  /// "RANK=r WORLD_SIZE=2 LOCAL_RANK=r MASTER_ADDR=127.0.0.1 MASTER_PORT=port" for a shell line.
  static std::string rankEnv(int rank, int port, int world = 2) {
    return "RANK=" + std::to_string(rank) + " WORLD_SIZE=" + std::to_string(world) + " LOCAL_RANK=" +
           std::to_string(rank) + " MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " ";
  }
  struct TwoRanks {
    int rc0 = -1, rc1 = -1;
    std::string log0, log1;
  };
  /// Starts rank 0 and rank 1 by hand (commands per rank), waits for both (a 120 s guard against a
  /// hang: `timeout` exits 124).
  static TwoRanks runTwoByHand(const std::string& cmd0, const std::string& cmd1, const std::string& tag) {
    const int port = freePort();
    const std::string l0 = root_ + "/" + tag + "_r0.log", l1 = root_ + "/" + tag + "_r1.log";
    const std::string script = root_ + "/" + tag + ".sh";
    std::ofstream(script) << rankEnv(0, port) << "timeout 120 " << cmd0 << " > " << l0 << " 2>&1 & p0=$!\n"
                          << rankEnv(1, port) << "timeout 120 " << cmd1 << " > " << l1 << " 2>&1 & p1=$!\n"
                          << "wait $p0; r0=$?\nwait $p1; r1=$?\necho $r0 $r1 > " << root_ << "/" << tag << ".rc\n";
    std::system(("/bin/sh " + script).c_str());
    TwoRanks t;
    std::ifstream(root_ + "/" + tag + ".rc") >> t.rc0 >> t.rc1;
    t.log0 = readText(l0);
    t.log1 = readText(l1);
    return t;
  }
  /// Normalised predictions of a saved model on the validation frames.
  static std::vector<float> predictions(const std::string& model) {
    DepthPredictor p(model);
    const ModelContract& c = p.contract();
    ModelInputSpec spec = c.inputSpec();
    ModelInputBuilder b(spec);
    std::vector<float> in(b.floatCount() * val_.size());
    for (std::size_t i = 0; i < val_.size(); ++i) {
      b.build(val_[i].rgb, val_[i].intrinsics, &val_[i].pose, in.data() + i * b.floatCount());
    }
    std::vector<float> out(val_.size() * static_cast<std::size_t>(c.input_width * c.input_height));
    p.forwardNormalised(in.data(), static_cast<int>(val_.size()), out.data());
    return out;
  }
  static double maxAbsDiff(const std::vector<float>& a, const std::vector<float>& b) {
    double m = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(static_cast<double>(a[i]) - b[i]));
    return m;
  }
  static nlohmann::json trainingRecord(const std::string& model) {
    return DepthPredictor(model).contract().document["training"];
  }

  static std::string root_, data_dir_, gn_model_, bn_model_;
  static std::vector<RgbdSample> val_;
  static int make_models_rc_;
};
std::string DistributedTrainTest::root_, DistributedTrainTest::data_dir_, DistributedTrainTest::gn_model_,
    DistributedTrainTest::bn_model_;
std::vector<RgbdSample> DistributedTrainTest::val_;
int DistributedTrainTest::make_models_rc_ = -1;

// 2 ranks x batch 4 against 1 process x batch 8, same seed, GroupNorm model: 1 epoch of 12 frames is
// 2 steps (global batches 8 and 4: in the short one rank 1's shard is empty). Float sums in another
// order differ in the last bits, and Adam's first steps (update ~ lr * g / |g|) amplify that: measured
// parameter differences 2e-8 after 2 steps, 2e-6 after 4, 5e-4 after 8 (of 9e-3 moved), hence so few
// steps. The bounds are at the checks below, with what was measured.
TEST_F(DistributedTrainTest, TwoRanksMatchOneProcessWithTheGlobalBatch) {
  const std::string one = root_ + "/one.pt", two = root_ + "/two.pt", noavg = root_ + "/noavg.pt";
  const auto r1 = runCommand(trainCommand(one, "--epochs 1 --batch 8"), root_ + "/one.log");
  ASSERT_EQ(r1.exit_code, 0) << r1.output;
  const auto r2 = runCommand(trainCommand(two, "--epochs 1 --batch 4 --nproc 2"), root_ + "/two.log");
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  EXPECT_NE(r2.output.find("data parallel: 2 ranks, global batch 8"), std::string::npos) << r2.output;
  // Rank 0 alone prints the summary.
  ASSERT_NE(r2.output.find("train: finished"), std::string::npos) << r2.output;
  EXPECT_EQ(r2.output.find("train: finished"), r2.output.rfind("train: finished")) << r2.output;
  const TwoRanks t = runTwoByHand(trainCommand(noavg, "--epochs 1 --batch 4 --test-no-grad-average"),
                                  trainCommand(noavg, "--epochs 1 --batch 4 --test-no-grad-average"), "noavg");
  ASSERT_EQ(t.rc0, 0) << t.log0 << t.log1;
  ASSERT_EQ(t.rc1, 0) << t.log1;

  const std::vector<float> p1 = predictions(one), p2 = predictions(two), pn = predictions(noavg);
  const double d_avg = maxAbsDiff(p1, p2), d_noavg = maxAbsDiff(p1, pn);
  std::printf("max |one - two| = %.3g, max |one - two without averaging| = %.3g\n", d_avg, d_noavg);
  // Measured (lr 1e-2, predictions are tanh outputs in [-1, 1]): 1.4e-5 .. 2.3e-4 with averaging;
  // 1.2 .. 1.7 without. Bounds: 2e-3 (about 10x the largest measured) and 0.1.
  EXPECT_LT(d_avg, 2e-3);
  EXPECT_GT(d_noavg, 0.1);

  const nlohmann::json rec2 = trainingRecord(two), rec1 = trainingRecord(one);
  EXPECT_EQ(rec2["distributed"]["world_size"], 2);
  EXPECT_EQ(rec2["distributed"]["backend"], "gloo");
  EXPECT_EQ(rec2["distributed"]["per_rank_batch"], 4);
  EXPECT_EQ(rec2["distributed"]["global_batch"], 8);
  EXPECT_EQ(rec2["steps"], 2);
  EXPECT_EQ(rec1["distributed"]["world_size"], 1);
  EXPECT_EQ(rec1["distributed"]["backend"], "none");
  EXPECT_EQ(rec1["steps"], 2);
  EXPECT_EQ(rec1["validation"]["step"], rec2["validation"]["step"]);
  // Validation is sharded and reduced: the same loss as one process (measured equal to 1e-7).
  EXPECT_NEAR(rec1["validation"]["l1_normalised_depth"].get<double>(),
              rec2["validation"]["l1_normalised_depth"].get<double>(), 1e-5);
  EXPECT_EQ(rec1["validation"]["pixels"], rec2["validation"]["pixels"]);
}

// SIGTERM to the launcher: forwarded to both ranks, which stop after the same step (a stop on any rank
// is all-reduced), rank 0 writes the checkpoint, the launcher exits 143. --resume under 2 ranks then
// reaches the weights of an uninterrupted 2-rank run of the same length (measured: identical
// predictions; bound 1e-6).
TEST_F(DistributedTrainTest, StopAndResumeUnderTwoRanksMatchesUninterrupted) {
  const std::string out = root_ + "/stop.pt", log = root_ + "/stop.log";
  const std::string script = root_ + "/stop.sh";
  std::ofstream(script) << "timeout 120 " << trainCommand(out, "--epochs 100000 --batch 4 --nproc 2 --val-every 1000")
                        << " > " << log << " 2>&1 & pid=$!\n"
                        << "for i in $(seq 600); do [ -f " << out << ".ckpt ] && break; sleep 0.05; done\n"
                        << "kill -TERM $pid\nwait $pid\nexit $?\n";
  const int rc = std::system(("/bin/sh " + script).c_str());
  const std::string text = readText(log);
  ASSERT_TRUE(WIFEXITED(rc)) << rc;
  ASSERT_EQ(WEXITSTATUS(rc), 143) << text;
  const std::size_t at = text.find("train: interrupted after ");
  ASSERT_NE(at, std::string::npos) << text;
  const long long stopped = std::atoll(text.c_str() + at + std::strlen("train: interrupted after "));
  ASSERT_GT(stopped, 0) << text;
  const std::string n = std::to_string(stopped + 3);
  const auto resumed = runCommand(trainCommand(out, "--epochs 100000 --batch 4 --nproc 2 --val-every 1000 "
                                                    "--resume --max-steps " + n),
                                  root_ + "/stop_resume.log");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("train: finished after " + n + " steps"), std::string::npos) << resumed.output;
  const std::string ref = root_ + "/stop_ref.pt";
  const auto straight = runCommand(trainCommand(ref, "--epochs 100000 --batch 4 --nproc 2 --val-every 1000 "
                                                     "--max-steps " + n),
                                   root_ + "/stop_ref.log");
  ASSERT_EQ(straight.exit_code, 0) << straight.output;
  EXPECT_LT(maxAbsDiff(predictions(out), predictions(ref)), 1e-6);

  // The checkpoint records its world size; resuming it in one process is refused, naming it.
  const auto single = runCommand(trainCommand(out, "--epochs 100000 --batch 4 --val-every 1000 --resume --max-steps 100"),
                                 root_ + "/stop_single.log");
  EXPECT_EQ(single.exit_code, 1) << single.output;
  EXPECT_NE(single.output.find("world size 2"), std::string::npos) << single.output;
}

// A rank killed mid-run (SIGKILL: no chance to report): the other exits non-zero with a message naming
// it and the fix, bounded by --dist-timeout (a `timeout 120` guard turns a hang into exit 124).
TEST_F(DistributedTrainTest, KilledRankMakesTheOtherExitWithAMessage) {
  const int port = freePort();
  const std::string out = root_ + "/killed.pt", l0 = root_ + "/killed_r0.log", l1 = root_ + "/killed_r1.log";
  const std::string cmd = trainCommand(out, "--epochs 100000 --batch 4 --dist-timeout 20 --val-every 1000");
  const std::string script = root_ + "/killed.sh";
  std::ofstream(script) << rankEnv(0, port) << "timeout 120 " << cmd << " > " << l0 << " 2>&1 & p0=$!\n"
                        << rankEnv(1, port) << "exec " << cmd << " > " << l1 << " 2>&1 & p1=$!\n"
                        << "for i in $(seq 600); do [ -f " << out << ".ckpt ] && break; sleep 0.05; done\n"
                        << "kill -KILL $p1\nwait $p0\nexit $?\n";
  const int rc = std::system(("/bin/sh " + script).c_str());
  const std::string text = readText(l0);
  ASSERT_TRUE(WIFEXITED(rc)) << rc;
  EXPECT_EQ(WEXITSTATUS(rc), 1) << text;  // not 124 (hung), not 0
  EXPECT_NE(text.find("rank 1 died or hangs"), std::string::npos) << text;
  EXPECT_NE(text.find("--resume"), std::string::npos) << text;
}

// Ranks with different flags, or a dataset folder missing on one rank: every rank exits 1 with a
// message naming both values (or the rank and the folder), and nothing is written to the output.
TEST_F(DistributedTrainTest, MismatchedFlagsAndMissingDataAreRefusedOnAllRanks) {
  const std::string out = root_ + "/mismatch.pt";
  const TwoRanks f = runTwoByHand(trainCommand(out, "--epochs 1 --batch 4"),
                                  trainCommand(out, "--epochs 1 --batch 4 --lr 2e-3"), "mismatch");
  EXPECT_EQ(f.rc0, 1) << f.log0;
  EXPECT_EQ(f.rc1, 1) << f.log1;
  EXPECT_NE(f.log0.find("lr: rank 0 has 0.01, rank 1 has 0.002"), std::string::npos) << f.log0;
  EXPECT_NE(f.log1.find("lr: rank 0 has 0.01, rank 1 has 0.002"), std::string::npos) << f.log1;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".ckpt"));

  std::string missing_cmd = trainCommand(out, "--epochs 1 --batch 4");
  const std::string missing = root_ + "/no_such_data";
  missing_cmd.replace(missing_cmd.find(quote(data_dir_)), quote(data_dir_).size(), quote(missing));
  const TwoRanks m = runTwoByHand(trainCommand(out, "--epochs 1 --batch 4"), missing_cmd, "missing");
  EXPECT_EQ(m.rc0, 1) << m.log0;
  EXPECT_EQ(m.rc1, 1) << m.log1;
  EXPECT_NE(m.log0.find("another rank could not start (rank 1: "), std::string::npos) << m.log0;
  EXPECT_NE(m.log0.find(missing), std::string::npos) << m.log0;
  EXPECT_NE(m.log1.find(missing), std::string::npos) << m.log1;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".ckpt"));
}

// Bad variables and a port in use fail at once with a message (no rendezvous wait); CUDA on this
// CPU-only LibTorch names the fix.
TEST_F(DistributedTrainTest, BadVariablesPortInUseAndCudaAreClearErrors) {
  const std::string out = root_ + "/badenv.pt";
  const auto r = runCommand("RANK=2 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=1 " +
                            trainCommand(out, "--epochs 1 --batch 4"), root_ + "/badenv1.log");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("RANK=2 is not below WORLD_SIZE=2"), std::string::npos) << r.output;
  const auto a = runCommand("RANK=0 WORLD_SIZE=2 MASTER_PORT=1 " + trainCommand(out, "--epochs 1 --batch 4"),
                            root_ + "/badenv2.log");
  EXPECT_EQ(a.exit_code, 1) << a.output;
  EXPECT_NE(a.output.find("MASTER_ADDR is not set"), std::string::npos) << a.output;

  // A port held by a listening socket of this test.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_ANY);
  socklen_t len = sizeof(sa);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)), 0);
  ASSERT_EQ(listen(fd, 1), 0);
  getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
  const int port = ntohs(sa.sin_port);
  const auto p = runCommand("timeout 60 env " + rankEnv(0, port) + trainCommand(out, "--epochs 1 --batch 4"),
                            root_ + "/port.log");
  close(fd);
  EXPECT_EQ(p.exit_code, 1) << p.output;
  EXPECT_NE(p.output.find("port is in use"), std::string::npos) << p.output;

  const auto c = runCommand(trainCommand(out, "--epochs 1 --batch 4 --device cuda"), root_ + "/cuda.log");
  EXPECT_EQ(c.exit_code, 1) << c.output;
  EXPECT_NE(c.output.find("-DTorch_DIR="), std::string::npos) << c.output;
  EXPECT_THROW(DepthPredictor(gn_model_, std::nan(""), "cuda:0"), InputError);
  EXPECT_THROW(DepthPredictor(gn_model_, std::nan(""), "gpu"), InputError);
  EXPECT_FALSE(fs::exists(out));
}

/// A listening socket on 127.0.0.1 that is not padepth's: it accepts connections and, with
/// `reset_after_s` > 0, resets each one after that long (an ssh tunnel, a web server going away).
class ForeignServer {
 public:
  explicit ForeignServer(double reset_after_s) : reset_after_s_(reset_after_s) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(sa);
    bind(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof(sa));
    listen(fd_, 16);
    getsockname(fd_, reinterpret_cast<sockaddr*>(&sa), &len);
    port_ = ntohs(sa.sin_port);
    thread_ = std::thread([this] {
      std::vector<std::pair<int, std::chrono::steady_clock::time_point>> open;
      while (!stop_) {
        pollfd p{fd_, POLLIN, 0};
        if (poll(&p, 1, 50) > 0) {
          const int c = accept(fd_, nullptr, nullptr);
          if (c >= 0) open.emplace_back(c, std::chrono::steady_clock::now());
        }
        for (auto it = open.begin(); it != open.end();) {
          if (reset_after_s_ > 0 && std::chrono::steady_clock::now() - it->second >
                                        std::chrono::duration<double>(reset_after_s_)) {
            linger l{1, 0};  // close with RST: "Connection reset by peer" on the other side
            setsockopt(it->first, SOL_SOCKET, SO_LINGER, &l, sizeof(l));
            close(it->first);
            it = open.erase(it);
          } else {
            ++it;
          }
        }
      }
      for (auto& c : open) close(c.first);
    });
  }
  ~ForeignServer() {
    stop_ = true;
    thread_.join();
    close(fd_);
  }
  int port() const { return port_; }

 private:
  double reset_after_s_;
  int fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Issue 32, item 3: with another program listening on --master-port, rank 0 failed at once but rank 1
// stayed connected to the stranger until it went away, then died of an uncaught std::system_error.
// Now the launcher refuses a taken port before starting any rank (exit 2, naming it); a rank started by
// hand (torchrun-style) checks that it reached padepth's rank 0 and exits 1 naming the port, also when
// the stranger resets the connection (never an abort).
TEST_F(DistributedTrainTest, ForeignServerOnTheRendezvousPortIsNamedNeverAnAbort) {
  const std::string out = root_ + "/foreign.pt";
  {
    ForeignServer quiet(0.0);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = runCommand("timeout 120 " + trainCommand(out, "--epochs 1 --batch 4 --nproc 2 --master-port " +
                                                                 std::to_string(quiet.port())),
                              root_ + "/foreign_launch.log");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("another program already uses port " + std::to_string(quiet.port())), std::string::npos)
        << r.output;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
    // Rank 1 by hand, rank 0 never started: the stranger never greets; bounded by --dist-timeout.
    const auto h = runCommand("timeout 120 env " + rankEnv(1, quiet.port()) +
                                  trainCommand(out, "--epochs 1 --batch 4 --dist-timeout 3"),
                              root_ + "/foreign_rank1.log");
    EXPECT_EQ(h.exit_code, 1) << h.output;
    EXPECT_NE(h.output.find("rank 1: the server at 127.0.0.1:" + std::to_string(quiet.port()) +
                            " did not answer as padepth's rank 0"), std::string::npos) << h.output;
    EXPECT_NE(h.output.find("another program may be listening on port"), std::string::npos) << h.output;
  }
  {
    ForeignServer resetting(1.0);
    const auto h = runCommand("timeout 120 env " + rankEnv(1, resetting.port()) +
                                  trainCommand(out, "--epochs 1 --batch 4 --dist-timeout 10"),
                              root_ + "/foreign_reset.log");
    EXPECT_EQ(h.exit_code, 1) << h.output;  // not 134 (abort) or 124 (hang)
    EXPECT_NE(h.output.find("rank 1"), std::string::npos) << h.output;
    EXPECT_NE(h.output.find(std::to_string(resetting.port())), std::string::npos) << h.output;
    EXPECT_EQ(h.output.find("terminate called"), std::string::npos) << h.output;
  }
  EXPECT_FALSE(fs::exists(out));
}

// Issue 32, item 2: SIGKILL or SIGHUP to the `train --nproc` launcher left both ranks training as
// orphans. Now each rank ends with its launcher however it ends (PR_SET_PDEATHSIG, and a check that the
// parent is still the launcher): the ranks stop like a forwarded SIGTERM (a checkpoint, exit 143);
// SIGHUP to the launcher is forwarded as SIGTERM (exit 129).
TEST_F(DistributedTrainTest, RanksEndWhenTheLauncherIsKilledOrHungUp) {
  for (const std::string sig : {"KILL", "HUP"}) {
    const std::string out = root_ + "/orphan_" + sig + ".pt", log = root_ + "/orphan_" + sig + ".log";
    const std::string script = root_ + "/orphan_" + sig + ".sh";
    // The ranks' pids (the launcher's children) are taken once training runs, then the launcher is
    // signalled; the script waits up to 90 s for the ranks to be gone and prints how many remain.
    std::ofstream(script) << trainCommand(out, "--epochs 100000 --batch 4 --nproc 2 --val-every 1000") << " > "
                          << log << " 2>&1 & pid=$!\n"
                          << "for i in $(seq 1200); do [ -f " << out << ".ckpt ] && break; sleep 0.05; done\n"
                          << "ranks=$(pgrep -P $pid)\n"
                          << "echo ranks $ranks\n"
                          << "kill -" << sig << " $pid\nwait $pid; echo launcher $?\n"
                          << "for i in $(seq 900); do alive=0; for r in $ranks; do kill -0 $r 2>/dev/null && "
                             "alive=$((alive+1)); done; [ $alive -eq 0 ] && break; sleep 0.1; done\n"
                          << "echo alive $alive\nfor r in $ranks; do kill -KILL $r 2>/dev/null; done\n";
    const auto r = runCommand("/bin/sh " + quote(script), root_ + "/orphan_" + sig + "_script.log");
    const std::string text = readText(log);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.output, m, std::regex("ranks ([0-9]+) ([0-9]+)"))) << r.output << text;
    EXPECT_NE(r.output.find("alive 0"), std::string::npos) << r.output << "\n" << text;
    if (sig == "HUP") {
      EXPECT_NE(r.output.find("launcher 129"), std::string::npos) << r.output << "\n" << text;
      EXPECT_NE(text.find("train: interrupted after"), std::string::npos) << text;
    }
    EXPECT_TRUE(fs::exists(out + ".ckpt"));
  }
}

// Issue 32, item 17: `--nproc 64` on 2 cores started without a word. More ranks x threads than cores
// is warned about, naming the --threads that fits (the ranks then stop here: no such data folder).
TEST_F(DistributedTrainTest, MoreThreadsThanCoresIsWarnedAbout) {
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::string cmd = trainCommand(root_ + "/oversubscribed.pt",
                                 "--epochs 1 --batch 4 --nproc " + std::to_string(cores + 1));
  cmd.replace(cmd.find(quote(data_dir_)), quote(data_dir_).size(), quote(root_ + "/no_data_here"));
  const auto r = runCommand("timeout 120 " + cmd, root_ + "/oversubscribed.log");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: " + std::to_string(cores + 1) + " ranks x 1 LibTorch threads = " +
                          std::to_string(cores + 1) + " threads on " + std::to_string(cores) + " core(s)"),
            std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at most --nproc " + std::to_string(cores)), std::string::npos) << r.output;
}

// BatchNorm under 2 ranks behaves like PyTorch's default DDP: each rank normalises with its own batch's
// statistics, the running statistics are rank 0's (broadcast before each forward). Training still
// converges on the small set: measured validation L1 0.62 at step 3 -> 0.2-0.3 by step 30; the test
// asks for the best to be below 0.8 x the first.
TEST_F(DistributedTrainTest, BatchNormModelConvergesUnderTwoRanks) {
  const std::string out = root_ + "/bn.pt";
  std::string cmd = trainCommand(out, "--epochs 100 --batch 4 --nproc 2 --max-steps 30 --val-every 3", bn_model_);
  cmd.replace(cmd.find(" --quiet"), 8, "");  // the validation lines are progress messages
  const auto r = runCommand(cmd, root_ + "/bn.log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json rec = trainingRecord(out);
  EXPECT_EQ(rec["distributed"]["world_size"], 2);
  const std::regex line("validation at step ([0-9]+): loss ([0-9.e+-]+)");
  std::vector<double> losses;
  for (std::sregex_iterator it(r.output.begin(), r.output.end(), line), end; it != end; ++it) {
    losses.push_back(std::stod((*it)[2].str()));
  }
  ASSERT_GE(losses.size(), 2u) << r.output;
  const double best = *std::min_element(losses.begin(), losses.end());
  std::printf("BatchNorm, 2 ranks: validation L1 first %.4f, best %.4f\n", losses.front(), best);
  EXPECT_LT(best, 0.8 * losses.front()) << r.output;
}

}  // namespace
}  // namespace pose_aware_depth
