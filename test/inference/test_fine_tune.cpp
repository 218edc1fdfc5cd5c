// Fine-tuning a shipped model with `train --init` (trainer.h): a short run with frozen BatchNorm
// statistics lowers the parent's validation loss on the new data, the parent's contract is carried
// over, the training record names the parent without a machine path and keeps its validation loss,
// and a parent whose contract or output kind does not fit is refused.
#include <gtest/gtest.h>

#include <stdlib.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "../common/scratch_dir.h"
#include "../common/shell_command.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/model_contract.h"
#include "pose_aware_depth/inference/trainer.h"

namespace pose_aware_depth {
namespace {
namespace fs = std::filesystem;

const std::string kShipped = std::string(PADEPTH_SOURCE_DIR) + "/models/default_cpp_pda.pt";
const std::string kShippedVanilla = std::string(PADEPTH_SOURCE_DIR) + "/models/default_vanilla.pt";

/// 12 frames of the hand-held `scannet` preset (lower, more tilted cameras than the shipped models'
/// interiornet training data) at the shipped models' 160x120, one room: the first 8 train, the last
/// 4 validate (contiguous blocks, as bag-to-dataset splits one recording).
class FineTuneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = test_scratch::scratchDir("test_finetune");
    data_ = root_ + "/data";
    PosePreset preset = posePreset("scannet");
    preset.frames_per_scene = 12;
    const std::vector<PoseSample> pool = generatePosePool(preset, 12, 23, {}, 1);
    // A wide-angle camera (f = 60 px at 160 px, 106 deg across) unlike the shipped models' f = 150 px:
    // the parent's validation loss is clearly above its own figures here, so there is something to learn.
    const CameraIntrinsics K = CameraIntrinsics::centred(160, 120, 60.0);
    createDatasetFolder(data_);
    std::vector<FrameRecord> records;
    std::vector<std::int64_t> train, val;
    std::map<int, Scene> scenes;
    for (const PoseSample& row : pool) {
      if (!scenes.count(row.scene_id)) scenes[row.scene_id] = makeScene(23, row.scene_id);
      const RenderedFrame f = renderFrame(scenes[row.scene_id], K, row.worldFromCamera());
      writeFrameImages(data_, row.id, f.rgb, f.depth);
      records.push_back(makeFrameRecord(row.id, row.scene_id, K, row.worldFromCamera()));
      (train.size() < 8 ? train : val).push_back(row.id);
    }
    writeFramesCsv(data_ + "/frames.csv", records);
    writeMetaJson(data_ + "/meta.json", {{"dataset_id", "finetune-test"}});
    fs::create_directories(data_ + "/splits");
    writeFrameList(data_ + "/splits/train.txt", train);
    writeFrameList(data_ + "/splits/val.txt", val);
  }
  static void TearDownTestSuite() {
    if (std::getenv("PADEPTH_KEEP_TEST_FILES")) return;  // e.g. to try `padepth train` flags on the data
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

  static TrainOptions options(const std::string& init, TrainMode mode, const std::string& out) {
    TrainOptions o;
    o.task = TrainTask::kDepth;
    o.mode = mode;
    o.model.init_path = init;
    o.epochs = 100;
    o.max_steps = 12;
    o.val_every = 4;
    o.batch = 4;
    o.lr = 1e-4;  // the README's fine-tuning rate (the default 1e-3 is for training from scratch)
    o.flip_probability = 0.0;
    o.threads = 1;
    o.workers = 1;
    o.seed = 3;
    o.progress = false;
    o.out = root_ + "/" + out;
    return o;
  }

  static std::string root_, data_;
};
std::string FineTuneTest::root_, FineTuneTest::data_;

TEST_F(FineTuneTest, ShortRunLowersTheParentsLossKeepsItsContractAndRecordsTheParent) {
  ASSERT_TRUE(fs::exists(kShipped));
  TrainOptions o = options(kShipped, TrainMode::kCpp, "fine.pt");
  o.freeze_bn = true;  // the README's fine-tuning advice
  const TrainReport r = trainFromFolder(o, data_, "splits/train.txt", "splits/val.txt");
  ASSERT_TRUE(std::isfinite(r.init_val_loss));
  std::printf("parent val loss %.4f, after %lld steps at lr 1e-4 with frozen BatchNorm: best %.4f (step %lld)\n",
              r.init_val_loss, static_cast<long long>(r.steps), r.best_val_loss, static_cast<long long>(r.best_step));
  RecordProperty("parent_val_loss", std::to_string(r.init_val_loss));
  RecordProperty("fine_tuned_val_loss", std::to_string(r.best_val_loss));
  // The parent's loss is the trainer's own validation on the same 4 frames before the first step.
  // Measured (12 steps of 4 frames, lr 1e-4): with frozen BatchNorm 0.167 -> 0.077 (0.46 x; 4 steps
  // already 0.098). Without it the loss rose, whatever the rate or batch: 0.199 at lr 1e-4, 0.210 at
  // 3e-5, 0.183 with batches of all 8 frames; in train mode BatchNorm normalises with each small
  // batch's statistics and pulls the running statistics that validation uses towards them (momentum
  // 0.1: 72 % replaced after 12 steps). Bound: below 0.75 x the parent's loss.
  EXPECT_GT(r.init_val_loss, 0.0);
  EXPECT_LT(r.best_val_loss, 0.75 * r.init_val_loss);
  EXPECT_EQ(r.steps, 12);

  // The fine-tuned model keeps the parent's contract and names the parent without a machine path.
  const DepthPredictor parent_model(kShipped), child_model(o.out);
  const ModelContract& parent = parent_model.contract();
  const ModelContract& child = child_model.contract();
  EXPECT_EQ(child.input_width, parent.input_width);
  EXPECT_EQ(child.input_height, parent.input_height);
  EXPECT_EQ(child.pose_encoding, parent.pose_encoding);
  EXPECT_DOUBLE_EQ(child.ceiling_m, parent.ceiling_m);
  EXPECT_DOUBLE_EQ(child.depth_min_m, parent.depth_min_m);
  EXPECT_DOUBLE_EQ(child.depth_max_m, parent.depth_max_m);
  const nlohmann::json init = child.document["training"]["init"];
  EXPECT_EQ(init["source"], "file");
  EXPECT_EQ(init["file"], "default_cpp_pda.pt");
  EXPECT_EQ(init["weights_digest"].get<std::string>().size(), 16u);
  EXPECT_FALSE(init.contains("path"));
  EXPECT_EQ(init.dump().find(PADEPTH_SOURCE_DIR), std::string::npos);
  EXPECT_NEAR(init["val_loss"].get<double>(), r.init_val_loss, 1e-12);
  EXPECT_TRUE(init.contains("previous_training"));  // the parent's own record is kept
  EXPECT_TRUE(child.document["training"]["options"]["freeze_bn"].get<bool>());

  // Frozen BatchNorm: the child's running statistics are the parent's, bit for bit, while the weights
  // (BatchNorm's affine ones included) moved.
  const std::string script = root_ + "/compare_bn.py";
  {
    std::ofstream py(script);
    py << "import sys, torch\n"
          "a = dict(torch.jit.load(sys.argv[1]).named_buffers())\n"
          "b = dict(torch.jit.load(sys.argv[2]).named_buffers())\n"
          "pa = dict(torch.jit.load(sys.argv[1]).named_parameters())\n"
          "pb = dict(torch.jit.load(sys.argv[2]).named_parameters())\n"
          "stats = [k for k in a if k.endswith('running_mean') or k.endswith('running_var')]\n"
          "print('bn_buffers', len(stats))\n"
          "print('stats_max_diff', max(float((a[k] - b[k]).abs().max()) for k in stats))\n"
          "print('weights_max_diff', max(float((pa[k] - pb[k]).abs().max()) for k in pa))\n";
  }
  const test_shell::CommandResult cmp = test_shell::runCommand(
      "/usr/bin/python3 " + test_shell::quote(script) + " " + test_shell::quote(kShipped) + " " +
          test_shell::quote(o.out),
      root_ + "/compare_bn.log");
  ASSERT_EQ(cmp.exit_code, 0) << cmp.output;
  std::printf("%s", cmp.output.c_str());
  EXPECT_EQ(cmp.output.find("bn_buffers 0\n"), std::string::npos) << cmp.output;
  EXPECT_NE(cmp.output.find("stats_max_diff 0.0\n"), std::string::npos) << cmp.output;
  EXPECT_EQ(cmp.output.find("weights_max_diff 0.0\n"), std::string::npos) << cmp.output;
}

TEST_F(FineTuneTest, AParentWhoseContractDoesNotFitIsRefused) {
  // RGB-only parent, CPP mode: the message names both encodings and the modes that fit.
  try {
    trainFromFolder(options(kShippedVanilla, TrainMode::kCpp, "bad.pt"), data_, "splits/train.txt",
                    "splits/val.txt");
    ADD_FAILURE() << "a vanilla parent was accepted for --mode cpp";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("default_vanilla.pt"), std::string::npos) << m;
    EXPECT_NE(m.find("'none'"), std::string::npos) << m;
    EXPECT_NE(m.find("'cpp'"), std::string::npos) << m;
  }
  // A pose regressor is not a depth model.
  EXPECT_THROW(trainFromFolder(options(std::string(PADEPTH_SOURCE_DIR) + "/models/pose_regressor.pt",
                                       TrainMode::kCpp, "bad2.pt"),
                               data_, "splits/train.txt", "splits/val.txt"),
               InputError);
  EXPECT_FALSE(fs::exists(root_ + "/bad.pt"));
}

TEST_F(FineTuneTest, ARelativeModelIsRefused) {
  // The shipped RGB-only model wrapped as relative_depth (weights unchanged): the trainer's loss is on
  // metric depth, so fine-tuning it is refused before any step, naming the file, the kind and the fix.
  const std::string wrapped = root_ + "/wrapped_relative.pt";
  const test_shell::CommandResult w = test_shell::runCommand(
      "/usr/bin/python3 " + test_shell::quote(std::string(PADEPTH_SOURCE_DIR) + "/scripts/wrap_model.py") +
          " --model " + test_shell::quote(kShippedVanilla) + " --out " + test_shell::quote(wrapped) +
          " --output relative_depth --width 160 --height 120",
      root_ + "/wrap.log");
  ASSERT_EQ(w.exit_code, 0) << w.output;
  try {
    trainFromFolder(options(wrapped, TrainMode::kVanilla, "relative_out.pt"), data_, "splits/train.txt",
                    "splits/val.txt");
    ADD_FAILURE() << "a relative_depth parent was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("wrapped_relative.pt"), std::string::npos) << m;
    EXPECT_NE(m.find("relative_depth"), std::string::npos) << m;
    EXPECT_NE(m.find("metric_depth"), std::string::npos) << m;
    EXPECT_NE(m.find("floor alignment"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(root_ + "/relative_out.pt"));
}

}  // namespace
}  // namespace pose_aware_depth
