// Tests of the C++ trainer (trainer.h) and its data pipeline: a tiny end-to-end run on frames rendered
// by the core generator, determinism, resume, the joint PDA scheme and the error paths.
//
// Fixture: 16 frames of 64x48 (f = 55 px) from the `interiornet` preset, 4 frames per scene, rendered
// in memory and also written as a dataset folder (train: scenes 0-2, 12 frames; val: scene 3, 4
// frames). Models: UNets of base width 4, 2 poolings, 32x24 input, made once per suite by one
// /usr/bin/python3 process importing scripts/make_models.py.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <random>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/flip_augmentation.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/base/random_draws.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/pose_regressor.h"
#include "pose_aware_depth/inference/trainer.h"
// The pipeline is private to the inference layer; it has no Torch in it and is tested directly.
#include "../../src/inference/training_pipeline.h"

namespace pose_aware_depth {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 16;
constexpr int kTrainFrames = 12;
constexpr std::uint64_t kDataSeed = 11;
// One intra-op thread: on a shared 2-core machine OpenMP barriers of 2 threads stall under load
// (measured: 10-100x slower steps at load 8); the determinism test also runs 2 threads.
constexpr int kThreads = 1;

std::string tempDir(const std::string& tag) {
  std::string templ = (fs::temp_directory_path() / ("padepth_test_" + tag + "_XXXXXX")).string();
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed");
  return buf.data();
}

class TrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = tempDir("trainer");
    data_dir_ = root_ + "/data";
    PosePreset preset = posePreset("interiornet");
    preset.frames_per_scene = 4;
    const std::vector<PoseSample> pool = generatePosePool(preset, kFrames, kDataSeed, {}, 1);
    const CameraIntrinsics K = CameraIntrinsics::centred(64, 48, 55.0);
    createDatasetFolder(data_dir_);
    std::vector<FrameRecord> records;
    std::map<int, Scene> scenes;
    train_.clear();
    val_.clear();
    for (const PoseSample& row : pool) {
      if (!scenes.count(row.scene_id)) scenes[row.scene_id] = makeScene(kDataSeed, row.scene_id);
      const RenderedFrame f = renderFrame(scenes[row.scene_id], K, row.worldFromCamera());
      FrameRecord rec = makeFrameRecord(row.id, row.scene_id, K, row.worldFromCamera());
      writeFrameImages(data_dir_, row.id, f.rgb, f.depth);
      records.push_back(rec);
      RgbdSample s;
      s.rgb = f.rgb;
      s.depth = f.depth;
      s.intrinsics = K;
      s.pose = rec.pose;
      (row.id < kTrainFrames ? train_ : val_).push_back(s);
    }
    writeFramesCsv(data_dir_ + "/frames.csv", records);
    writeMetaJson(data_dir_ + "/meta.json", {{"preset", "interiornet"}, {"seed", kDataSeed}, {"test", true}});
    fs::create_directories(data_dir_ + "/splits");
    std::vector<std::int64_t> train_ids, val_ids;
    for (int i = 0; i < kFrames; ++i) (i < kTrainFrames ? train_ids : val_ids).push_back(i);
    writeFrameList(data_dir_ + "/splits/train.txt", train_ids);
    writeFrameList(data_dir_ + "/splits/val.txt", val_ids);

    // One interpreter start (importing torch takes seconds) builds every model the tests need.
    models_["none"] = root_ + "/unet_none.pt";
    models_["cpp"] = root_ + "/unet_cpp.pt";
    models_["pose"] = root_ + "/posenet.pt";
    models_["cpp_resized"] = root_ + "/unet_cpp_48x32.pt";
    const std::string py = root_ + "/make.py";
    std::ofstream(py) << "import argparse, sys\n"
                      << "sys.path.insert(0, '" << PADEPTH_SOURCE_DIR << "/scripts')\n"
                      << "import make_models as mm\n"
                      << "def ns(**k):\n"
                      << "    d = dict(arch='unet', encoding='none', width=32, height=24, base=4, poolings=2,\n"
                      << "             ceiling=3.0, tau=20.0, seed=3)\n"
                      << "    d.update(k)\n"
                      << "    return argparse.Namespace(**d)\n"
                      << "mm.build(ns(encoding='none', out='" << models_["none"] << "'))\n"
                      << "mm.build(ns(encoding='cpp', out='" << models_["cpp"] << "'))\n"
                      << "mm.build(ns(arch='posenet', out='" << models_["pose"] << "'))\n"
                      // The cpp model's weights at 48x32 (make_models.py --weights-from; another seed, so that only
                      // copied weights compute the same).
                      << "mm.build(ns(arch=None, encoding=None, base=None, poolings=None, width=48, height=32, seed=4,\n"
                      << "            weights_from='" << models_["cpp"] << "', out='" << models_["cpp_resized"]
                      << "'))\n";
    const std::string cmd = "/usr/bin/python3 " + py + " > " + root_ + "/make.log 2>&1";
    make_models_rc_ = std::system(cmd.c_str());
    setTorchThreads(kThreads);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  void SetUp() override { ASSERT_EQ(make_models_rc_, 0) << "make_models.py failed, see " << root_ << "/make.log"; }

  static TrainingData memoryData() {
    TrainingData d;
    d.train = std::make_shared<InMemorySamples>(train_);
    d.val = std::make_shared<InMemorySamples>(val_);
    return d;
  }
  /// The fixture models' input: 32x24, RGB + CPP.
  static ModelInputSpec cppSpec() {
    ModelInputSpec spec;
    spec.width = 32;
    spec.height = 24;
    spec.encoding = PoseEncoding::kCpp;
    return spec;
  }
  static TrainOptions tinyOptions(TrainMode mode, const std::string& out_name) {
    TrainOptions o;
    o.mode = mode;
    o.model.init_path = models_[encodingUsesPose(trainModeEncoding(mode)) ? "cpp" : "none"];
    o.epochs = 2;
    o.batch = 4;
    o.threads = kThreads;
    o.workers = 2;
    o.seed = 5;
    o.out = root_ + "/" + out_name;
    return o;
  }
  /// Model inputs for the validation frames, built as the predictor builds them.
  static std::vector<float> valInputs(const ModelContract& c) {
    ModelInputSpec spec;
    spec.width = c.input_width;
    spec.height = c.input_height;
    spec.encoding = c.pose_encoding;
    ModelInputBuilder b(spec);
    std::vector<float> in(b.floatCount() * val_.size());
    for (std::size_t i = 0; i < val_.size(); ++i) {
      b.build(val_[i].rgb, val_[i].intrinsics, &val_[i].pose, in.data() + i * b.floatCount());
    }
    return in;
  }

  static std::string root_, data_dir_;
  static std::vector<RgbdSample> train_, val_;
  static std::map<std::string, std::string> models_;
  static int make_models_rc_;
};
std::string TrainerTest::root_, TrainerTest::data_dir_;
std::vector<RgbdSample> TrainerTest::train_, TrainerTest::val_;
std::map<std::string, std::string> TrainerTest::models_;
int TrainerTest::make_models_rc_ = -1;

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

TEST_F(TrainerTest, ModeTable) {
  EXPECT_EQ(trainModeEncoding(TrainMode::kBoth), PoseEncoding::kCpp);
  EXPECT_EQ(trainModeEncoding(TrainMode::kPda), PoseEncoding::kNone);
  EXPECT_EQ(trainModeEncoding(TrainMode::kBlind), PoseEncoding::kBlind);
  EXPECT_EQ(trainModeEncoding(TrainMode::kNaive), PoseEncoding::kNaive);
  EXPECT_EQ(trainModeEncoding(TrainMode::kClip), PoseEncoding::kClip);
  for (const std::string& n : trainModeNames()) EXPECT_EQ(trainModeName(parseTrainMode(n)), n);
  try {
    parseTrainMode("cppp");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("both"), std::string::npos) << e.what();
  }
}

// End to end from the dataset folder: the loss falls, and the saved model, reloaded by the predictor,
// computes exactly what the trainer's module computes.
TEST_F(TrainerTest, EndToEndLossFallsAndSavedModelMatches) {
  TrainOptions o = tinyOptions(TrainMode::kCpp, "e2e.pt");
  o.epochs = 8;  // 3 steps per epoch: 24 steps
  Trainer trainer(o, openTrainingData(data_dir_, "splits/train.txt", "splits/val.txt"));
  const TrainReport r = trainer.run();
  ASSERT_FALSE(r.interrupted);
  EXPECT_EQ(r.steps, 24);
  EXPECT_EQ(r.epochs_done, 8);
  ASSERT_EQ(r.step_losses.size(), 24u);
  // Measured (1 thread, deterministic): first three steps 0.897, last three 0.673 (ratio 0.75).
  // Require a clear drop (ratio < 0.9), not a value.
  const double first = mean(r.step_losses, 0, 3), last = mean(r.step_losses, 21, 24);
  std::printf("[ trainer  ] loss: first 3 steps %.4f, last 3 steps %.4f; best validation %.4f at step %lld\n",
              first, last, r.best_val_loss, static_cast<long long>(r.best_step));
  EXPECT_LT(last, 0.9 * first) << "first " << first << " last " << last;
  EXPECT_EQ(r.val_history.size(), 8u);
  EXPECT_GE(r.best_step, 3);
  EXPECT_GE(r.inputs_seen, 8 * kTrainFrames);

  // The graph as saved: the predictor's inference graph (BatchNorm folded, oneDNN) differs from the
  // trainer's forward in the last bits, and the comparison below is bit for bit.
  DepthPredictor pred(o.out, std::numeric_limits<double>::quiet_NaN(), "cpu", /*optimise=*/false);
  const ModelContract& c = pred.contract();
  EXPECT_EQ(c.pose_encoding, PoseEncoding::kCpp);
  const nlohmann::json& t = c.document["training"];
  ASSERT_TRUE(t.is_object());
  EXPECT_EQ(t["mode"], "cpp");
  EXPECT_EQ(t["complete"], true);
  EXPECT_EQ(t["steps"], 24);
  EXPECT_EQ(t["epochs"], 8);
  EXPECT_EQ(t["seed"], 5);
  EXPECT_EQ(t["threads"], kThreads);
  EXPECT_EQ(t["dataset"]["train_count"], kTrainFrames);
  EXPECT_EQ(t["dataset"]["val_count"], kFrames - kTrainFrames);
  // Lists by their place in the dataset folder and digest, the folder by its name: no machine path
  // anywhere in the record, so a shipped contract does not say where it was built.
  EXPECT_EQ(t["dataset"]["train_list"], "splits/train.txt");
  EXPECT_EQ(t["dataset"]["val_list"], "splits/val.txt");
  EXPECT_EQ(t["dataset"]["folder"], fs::path(data_dir_).filename().string());
  EXPECT_EQ(t["dataset"]["train_list_digest"], frameListDigest(readFrameList(data_dir_ + "/splits/train.txt")));
  EXPECT_NE(t["dataset"]["train_list_digest"], t["dataset"]["val_list_digest"]);
  EXPECT_EQ(t.dump().find(fs::absolute(data_dir_).string()), std::string::npos) << t.dump();
  EXPECT_FALSE(t["dataset"].contains("train_list_path"));
  EXPECT_EQ(t["dataset"]["scenes_in_both"], 0);
  EXPECT_EQ(t["dataset"]["id"], datasetIdFromMeta(readMetaJson(data_dir_ + "/meta.json")));
  EXPECT_EQ(t["validation"]["step"], r.best_step);
  EXPECT_DOUBLE_EQ(t["validation"]["l1_normalised_depth"].get<double>(), r.best_val_loss);
  EXPECT_EQ(t["project_version"], PADEPTH_VERSION);
  // The parent is named by its file name and weights digest, never by a machine path.
  EXPECT_EQ(t["init"]["source"], "file");
  EXPECT_EQ(t["init"]["file"].get<std::string>(), fs::path(models_["cpp"]).filename().string());
  EXPECT_FALSE(t["init"].contains("path"));

  // Same weights, same thread count, same graph: bit-identical outputs expected (measured: equal).
  const std::vector<float> in = valInputs(c);
  const int n = static_cast<int>(val_.size());
  const std::size_t plane = static_cast<std::size_t>(c.input_width) * c.input_height;
  std::vector<float> a(n * plane), b(n * plane);
  trainer.forward(in.data(), n, a.data(), true);
  pred.forwardNormalised(in.data(), n, b.data());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  EXPECT_EQ(differ, 0u);
  // The last weights are not the saved ones unless the last validation was the best.
  trainer.forward(in.data(), n, a.data(), false);
  std::size_t differ_last = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ_last += a[i] != b[i];
  EXPECT_EQ(differ_last == 0, r.best_step == r.steps);
  // A full predict works on a source-size frame.
  const DepthPrediction p = pred.predict(val_[0].rgb, val_[0].intrinsics, &val_[0].pose);
  EXPECT_EQ(p.depth.cols, 64);
  EXPECT_TRUE(std::isfinite(p.depth.at<float>(24, 32)));
}

// Same seed and threads -> bit-identical weights, whatever the worker count and queue depth (1 worker,
// queue 4 vs 3 workers, queue 1), with 2 intra-op threads; another seed gives other weights.
TEST_F(TrainerTest, DeterministicForSeedAndThreads) {
  TrainOptions o = tinyOptions(TrainMode::kBoth, "det_a.pt");
  o.threads = 2;
  o.epochs = 1;
  o.max_steps = 2;
  o.workers = 1;
  const TrainReport a = Trainer(o, memoryData()).run();
  o.out = root_ + "/det_b.pt";
  o.workers = 3;
  o.queue_batches = 1;
  const TrainReport b = Trainer(o, memoryData()).run();
  setTorchThreads(kThreads);
  EXPECT_EQ(a.steps, 2);
  EXPECT_EQ(a.last_weights_digest, b.last_weights_digest);
  EXPECT_EQ(a.best_weights_digest, b.best_weights_digest);
  EXPECT_EQ(a.step_losses, b.step_losses);

  o.threads = kThreads;
  o.out = root_ + "/det_c.pt";
  const TrainReport c = Trainer(o, memoryData()).run();
  o.out = root_ + "/det_d.pt";
  o.seed = 6;
  const TrainReport d = Trainer(o, memoryData()).run();
  EXPECT_NE(c.last_weights_digest, d.last_weights_digest);
  EXPECT_NE(c.step_losses, d.step_losses);
}

// Interrupt mid-epoch (the SIGINT path), resume from the checkpoint: the final weights, the best step
// and the saved model equal those of an uninterrupted run.
TEST_F(TrainerTest, ResumeEqualsUninterrupted) {
  TrainOptions o = tinyOptions(TrainMode::kPda, "full.pt");
  o.epochs = 3;
  o.val_every = 2;  // validation cadence crosses the interruption too
  const TrainReport full = Trainer(o, memoryData()).run();
  ASSERT_EQ(full.steps, 9);

  o.out = root_ + "/split.pt";
  const TrainReport part =
      Trainer(o, memoryData()).run([](const TrainProgress& p) { return p.step == 4; });
  EXPECT_TRUE(part.interrupted);
  EXPECT_EQ(part.steps, 4);
  EXPECT_TRUE(fs::exists(o.out + ".ckpt"));
  o.resume = true;
  o.model.init_path = "/does/not/matter/on/resume.pt";
  const TrainReport rest = Trainer(o, memoryData()).run();
  EXPECT_FALSE(rest.interrupted);
  EXPECT_EQ(rest.steps, 9);
  EXPECT_EQ(rest.steps_this_run, 5);
  EXPECT_EQ(rest.last_weights_digest, full.last_weights_digest);
  EXPECT_EQ(rest.best_weights_digest, full.best_weights_digest);
  EXPECT_EQ(rest.best_step, full.best_step);
  EXPECT_EQ(rest.best_val_loss, full.best_val_loss);

  DepthPredictor pa(full.out_path), pb(rest.out_path);
  const std::vector<float> in = valInputs(pa.contract());
  const int n = static_cast<int>(val_.size());
  std::vector<float> a(n * 32 * 24), b(n * 32 * 24);
  pa.forwardNormalised(in.data(), n, a.data());
  pb.forwardNormalised(in.data(), n, b.data());
  EXPECT_EQ(a, b);

  // Resuming with other settings is refused, naming the setting.
  o.batch = 3;
  try {
    Trainer t(o, memoryData());
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("batch"), std::string::npos) << e.what();
  }
  // Without a checkpoint there is nothing to resume.
  o.batch = 4;
  o.out = root_ + "/never_trained.pt";
  try {
    Trainer t(o, memoryData());
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("never_trained.pt.ckpt"), std::string::npos) << e.what();
  }
}

// A run killed outright (no chance to write a checkpoint) resumes from its last validation, not from
// the last epoch's end: the checkpoint as it stood at step 5 (validation at 4, epoch ends at 3 and 6)
// resumes at step 4 and ends with the uninterrupted run's weights.
TEST_F(TrainerTest, KilledRunResumesFromItsLastValidation) {
  TrainOptions o = tinyOptions(TrainMode::kPda, "full_k.pt");
  o.epochs = 3;
  o.val_every = 2;
  const TrainReport full = Trainer(o, memoryData()).run();
  ASSERT_EQ(full.steps, 9);

  o.out = root_ + "/killed.pt";
  const std::string ckpt = o.out + ".ckpt", kept = root_ + "/killed_at_step5.ckpt";
  const TrainReport run = Trainer(o, memoryData()).run([&](const TrainProgress& p) {
    if (p.step == 5) fs::copy_file(ckpt, kept, fs::copy_options::overwrite_existing);
    return false;
  });
  ASSERT_EQ(run.steps, 9);
  ASSERT_TRUE(fs::exists(kept));
  fs::copy_file(kept, ckpt, fs::copy_options::overwrite_existing);  // what a SIGKILL at step 5 leaves
  o.resume = true;
  const TrainReport rest = Trainer(o, memoryData()).run();
  EXPECT_EQ(rest.steps, 9);
  EXPECT_EQ(rest.steps_this_run, 5);
  EXPECT_EQ(rest.last_weights_digest, full.last_weights_digest);
  EXPECT_EQ(rest.best_step, full.best_step);
}

// The joint scheme: every frame enters the batch as its (flipped) original and as its PDA view, whose
// CPP channel comes from the rotated pose; the batch equals what the core functions give by hand.
TEST_F(TrainerTest, JointPdaBatchHoldsOriginalAndWarpedView) {
  InMemorySamples src(train_);
  const ModelInputSpec spec = cppSpec();
  training::AugmentConfig aug;
  aug.pda = true;
  aug.pda_scale = 0.1;
  training::BatchJobs jobs = {{2, 1234, true}, {7, 999, true}};
  ModelInputBuilder builder(spec);
  training::Batch batch;
  training::buildBatch(src, jobs, aug, TrainTask::kDepth, builder, &batch);
  ASSERT_EQ(batch.count, 4);
  const std::size_t per = builder.floatCount();
  const std::size_t plane = 32 * 24;
  for (int j = 0; j < 2; ++j) {
    std::mt19937_64 rng(jobs[j].rng_key);
    const RgbdSample flipped = randomFlip(train_[jobs[j].index], rng, 0.5);
    const PdaAngles angles = samplePdaAngles(rng, 0.1);
    const PdaResult warped = applyPerspectiveAugmentation(flipped, angles);
    // The warped pose is g' = R^T g (pitch moves by about a for small angles, height is kept).
    EXPECT_DOUBLE_EQ(warped.sample.pose.height, flipped.pose.height);
    EXPECT_NEAR(warped.sample.pose.pitch, flipped.pose.pitch + angles.a, 0.03);
    std::vector<float> expect(per);
    ModelInputBuilder b2(spec);
    b2.build(flipped.rgb, flipped.intrinsics, &flipped.pose, expect.data());
    EXPECT_TRUE(std::equal(expect.begin(), expect.end(), batch.input.begin() + (2 * j) * per));
    b2.build(warped.sample.rgb, warped.sample.intrinsics, &warped.sample.pose, expect.data());
    EXPECT_TRUE(std::equal(expect.begin(), expect.end(), batch.input.begin() + (2 * j + 1) * per));
    // The target of the warped view is its own depth (NaN outside the source -> masked out).
    const cv::Mat d = depthToModel(warped.sample.depth, b2.geometry(), 32, 24);
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < plane; ++i) {
      const float z = d.ptr<float>(0)[i];
      const bool valid = std::isfinite(z) && z >= 1.0f && z <= 10.0f;
      mismatches += (batch.mask[(2 * j + 1) * plane + i] == 1.0f) != valid;
    }
    EXPECT_EQ(mismatches, 0u);
  }
  // The CPP channels of original and warped view differ (the pose changed).
  EXPECT_FALSE(std::equal(batch.input.begin() + 3 * plane, batch.input.begin() + per,
                          batch.input.begin() + per + 3 * plane));

  // And a training run in mode `both` sees twice the inputs.
  TrainOptions o = tinyOptions(TrainMode::kBoth, "both.pt");
  const TrainReport r = Trainer(o, memoryData()).run();
  EXPECT_EQ(r.inputs_seen, 2 * 2 * kTrainFrames);
  EXPECT_EQ(r.record["options"]["pda"], true);
  EXPECT_EQ(r.record["mode"], "both");
  for (double l : r.step_losses) EXPECT_TRUE(std::isfinite(l));
}

// The replace scheme: each frame enters once, as its PDA view when the coin (drawn after the flip)
// falls below pda_prob, else as its flipped original; a run sees the vanilla number of inputs, and
// the scheme is refused without PDA.
TEST_F(TrainerTest, ReplacePdaBatchHoldsOneViewPerFrame) {
  InMemorySamples src(train_);
  const ModelInputSpec spec = cppSpec();
  training::AugmentConfig aug;
  aug.pda = true;
  aug.pda_replace = true;
  const training::BatchJobs jobs = {{2, 1234, true}, {7, 999, true}, {4, 31, true}};
  ModelInputBuilder builder(spec), b2(spec);
  const std::size_t per = builder.floatCount();
  std::vector<float> expect(per);
  for (double prob : {1.0, 0.0}) {
    aug.pda_prob = prob;
    training::Batch batch;
    training::buildBatch(src, jobs, aug, TrainTask::kDepth, builder, &batch);
    ASSERT_EQ(batch.count, 3);
    for (int j = 0; j < 3; ++j) {
      std::mt19937_64 rng(jobs[j].rng_key);
      RgbdSample view = randomFlip(train_[jobs[j].index], rng, 0.5);
      const double coin = unitDraw(rng);
      ASSERT_TRUE(coin < 1.0 && coin >= 0.0);
      const bool warp = coin < prob;
      EXPECT_EQ(warp, prob == 1.0);
      if (warp) view = applyPerspectiveAugmentation(view, samplePdaAngles(rng, aug.pda_scale)).sample;
      b2.build(view.rgb, view.intrinsics, &view.pose, expect.data());
      EXPECT_TRUE(std::equal(expect.begin(), expect.end(), batch.input.begin() + j * per))
          << "prob " << prob << " job " << j;
    }
  }
  // With prob 1 every input is a warped view: it differs from the flipped original's input.
  {
    aug.pda_prob = 1.0;
    training::Batch warped, plain;
    training::buildBatch(src, jobs, aug, TrainTask::kDepth, builder, &warped);
    aug.pda = false;
    training::buildBatch(src, jobs, aug, TrainTask::kDepth, builder, &plain);
    EXPECT_FALSE(std::equal(plain.input.begin(), plain.input.end(), warped.input.begin()));
  }

  TrainOptions o = tinyOptions(TrainMode::kBoth, "both_replace.pt");
  o.pda_replace = true;
  o.pda_prob = 0.5;
  const TrainReport r = Trainer(o, memoryData()).run();
  EXPECT_EQ(r.inputs_seen, 2 * kTrainFrames);
  EXPECT_EQ(r.record["options"]["pda_prob"], 0.5);
  EXPECT_EQ(r.record["options"]["pda_scheme"].get<std::string>().rfind("replace", 0), 0u);
  for (double l : r.step_losses) EXPECT_TRUE(std::isfinite(l));

  TrainOptions no_pda = tinyOptions(TrainMode::kCpp, "cpp_replace.pt");
  no_pda.pda_replace = true;
  try {
    Trainer t(no_pda, memoryData());
    FAIL() << "the replace scheme without PDA was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--pda-scheme replace"), std::string::npos) << e.what();
  }
}

// Photometric augmentation is colour-only: with it on, depth targets, masks and the CPP channel of
// both PDA views are bit-identical to a run without it, the RGB channels are not, and a key always
// gives the same batch.
TEST_F(TrainerTest, PhotometricAugmentationChangesOnlyColour) {
  InMemorySamples src(train_);
  const ModelInputSpec spec = cppSpec();
  training::AugmentConfig plain;
  plain.pda = true;
  training::AugmentConfig photo = plain;
  photo.photometric.setOperations("all");
  photo.photometric.p_colour = 1.0;  // so every view surely changes colour
  const training::BatchJobs jobs = {{1, 77, true}, {5, 78, true}, {9, 79, true}};
  ModelInputBuilder builder(spec);
  training::Batch a, b, c;
  training::buildBatch(src, jobs, plain, TrainTask::kDepth, builder, &a);
  training::buildBatch(src, jobs, photo, TrainTask::kDepth, builder, &b);
  training::buildBatch(src, jobs, photo, TrainTask::kDepth, builder, &c);
  ASSERT_EQ(a.count, 6);
  EXPECT_EQ(a.target, b.target);
  EXPECT_EQ(a.mask, b.mask);
  EXPECT_EQ(a.valid_pixels, b.valid_pixels);
  EXPECT_EQ(b.input, c.input);
  const std::size_t plane = 32 * 24, per = builder.floatCount();
  for (int k = 0; k < a.count; ++k) {
    const auto a0 = a.input.begin() + k * per, b0 = b.input.begin() + k * per;
    EXPECT_TRUE(std::equal(a0 + 3 * plane, a0 + 4 * plane, b0 + 3 * plane)) << "CPP channel of input " << k;
    EXPECT_FALSE(std::equal(a0, a0 + 3 * plane, b0)) << "RGB of input " << k;
  }
  // Pose regressor targets stay exact as well.
  training::AugmentConfig pose_plain, pose_photo;
  pose_photo.photometric.setOperations("all");
  ModelInputSpec rgb_spec = spec;
  rgb_spec.encoding = PoseEncoding::kNone;
  ModelInputBuilder rgb_builder(rgb_spec);
  training::buildBatch(src, jobs, pose_plain, TrainTask::kPose, rgb_builder, &a);
  training::buildBatch(src, jobs, pose_photo, TrainTask::kPose, rgb_builder, &b);
  EXPECT_EQ(a.target, b.target);
}

// The robot range: targets are log-normalised over [0.25, 10] m (hand-checked on one pixel), the
// contract records range, normalisation and the learning-rate schedule, and the predictor turns the
// output back into metres inside the range.
TEST_F(TrainerTest, RobotDepthRangeAndCosineScheduleAreRecorded) {
  InMemorySamples src(train_);
  ModelInputSpec spec;
  spec.width = 32;
  spec.height = 24;
  training::AugmentConfig aug;
  aug.depth_range = DepthRange::robot();
  const training::BatchJobs jobs = {{3, 0, false}};
  ModelInputBuilder builder(spec);
  training::Batch batch;
  training::buildBatch(src, jobs, aug, TrainTask::kDepth, builder, &batch);
  const cv::Mat d = depthToModel(train_[3].depth, builder.geometry(), 32, 24);
  std::int64_t valid = 0, checked = 0;
  for (int i = 0; i < 32 * 24; ++i) {
    const float z = d.ptr<float>(0)[i];
    const bool in = std::isfinite(z) && z >= 0.25f && z <= 10.0f;
    valid += in;
    if (in) {
      ++checked;
      EXPECT_NEAR(batch.target[i], (std::log(z / 0.25) / std::log(40.0) - 0.5) * 2.0, 1e-6);
    }
    EXPECT_EQ(batch.mask[i] == 1.0f, in);
  }
  EXPECT_EQ(batch.valid_pixels, valid);
  EXPECT_GT(checked, 0);

  TrainOptions o = tinyOptions(TrainMode::kCpp, "robot.pt");
  o.depth_range = DepthRange::robot();
  o.lr_schedule.kind = LrScheduleKind::kCosine;
  o.lr_schedule.warmup_steps = 1;
  o.photometric.setOperations("colour,noise");
  o.max_steps = 4;
  const TrainReport r = Trainer(o, memoryData()).run();
  EXPECT_EQ(r.steps, 4);
  EXPECT_EQ(r.record["options"]["lr_schedule"]["kind"], "cosine");
  EXPECT_EQ(r.record["options"]["lr_schedule"]["total_steps"], 4);  // the planned steps
  EXPECT_EQ(r.record["options"]["photometric"]["enabled"], true);
  EXPECT_EQ(r.record["options"]["photometric"]["probability"]["jpeg"], 0.0);
  EXPECT_TRUE(r.best_val_loss > 0 && std::isfinite(r.best_val_loss));
  DepthPredictor p(o.out);
  EXPECT_EQ(p.contract().depth_min_m, 0.25);
  EXPECT_EQ(p.contract().depth_normalisation, DepthNormalisation::kLog);
  EXPECT_EQ(p.contract().document["depth"]["normalisation"], "log_to_tanh_range");
  // tanh output in (-1, 1) -> metres strictly inside [0.25, 10].
  const float out[3] = {-1.0f, 0.0f, 1.0f};
  float m[3];
  p.contract().denormalise(out, 3, m);
  EXPECT_NEAR(m[0], 0.25, 1e-6);
  EXPECT_NEAR(m[1], std::sqrt(2.5), 1e-6);
  EXPECT_NEAR(m[2], 10.0, 1e-5);

  // Resuming with another range, or another schedule, is refused with the reason.
  TrainOptions again = o;
  again.resume = true;
  again.max_steps = 6;
  again.lr_schedule.total_steps = 4;  // keep the horizon: resumes
  again.depth_range = DepthRange::paper();
  try {
    Trainer t(again, memoryData());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("trains depth [0.25, 10] m, log"), std::string::npos) << e.what();
  }
  again.depth_range.reset();
  again.lr_schedule.kind = LrScheduleKind::kStep;
  again.lr_schedule.step_every = 2;
  try {
    Trainer t(again, memoryData());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lr_schedule"), std::string::npos) << e.what();
  }
  again.lr_schedule = o.lr_schedule;
  again.lr_schedule.total_steps = 4;
  const TrainReport r2 = Trainer(again, memoryData()).run();
  EXPECT_EQ(r2.steps, 6);
}

// Batch content depends only on the jobs: identical for any worker count and queue depth.
TEST_F(TrainerTest, PipelineIsIndependentOfWorkers) {
  InMemorySamples src(train_);
  const ModelInputSpec spec = cppSpec();
  training::AugmentConfig aug;
  aug.cda = true;
  std::vector<training::BatchJobs> plan;
  for (int k = 0; k < 4; ++k) {
    training::BatchJobs b;
    for (int j = 0; j < 3; ++j) b.push_back({static_cast<std::size_t>((3 * k + j) % kTrainFrames),
                                             training::streamKey(1, 3, k, j), true});
    plan.push_back(b);
  }
  auto collect = [&](int workers, int capacity) {
    training::BatchPipeline pipe(src, plan, aug, TrainTask::kDepth, spec, workers, capacity);
    std::vector<std::vector<float>> out;
    training::Batch b;
    double waited = 0.0;
    while (pipe.next(&b, &waited)) out.push_back(b.input);
    return out;
  };
  const auto one = collect(1, 1), many = collect(3, 2);
  ASSERT_EQ(one.size(), 4u);
  EXPECT_EQ(one, many);
}

TEST_F(TrainerTest, ShuffleIsAPermutation) {
  std::mt19937_64 rng(42);
  std::vector<std::size_t> o = training::shuffledOrder(100, rng);
  std::vector<std::size_t> sorted = o;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < 100; ++i) EXPECT_EQ(sorted[i], i);
  EXPECT_NE(o, sorted);
}

// RS and CDA modes train (RS draws with replacement: inputs = frames per epoch).
TEST_F(TrainerTest, ResamplingAndCropModesRun) {
  for (TrainMode m : {TrainMode::kRs, TrainMode::kCda}) {
    TrainOptions o = tinyOptions(m, std::string(trainModeName(m)) + ".pt");
    o.epochs = 1;
    const TrainReport r = Trainer(o, memoryData()).run();
    EXPECT_EQ(r.inputs_seen, kTrainFrames) << trainModeName(m);
    EXPECT_EQ(r.record["options"]["resampling"], m == TrainMode::kRs);
    EXPECT_EQ(r.record["options"]["cda"], m == TrainMode::kCda);
    EXPECT_TRUE(fs::exists(o.out));
  }
}

// make_models.py --weights-from: the parent's weights at another input size. The UNet is fully
// convolutional, so on one input the two compute the same; the contract names the parent and its new
// size, and the trainer fine-tunes it at that size.
TEST_F(TrainerTest, ResizedParentKeepsItsWeightsAndFineTunes) {
  // LibTorch is private to the inference layer, so the two forwards run in Debian's Python torch.
  const std::string py = root_ + "/compare_resized.py";
  std::ofstream(py) << "import torch\n"
                    << "torch.manual_seed(3)\n"
                    << "a = torch.jit.load('" << models_["cpp"] << "').eval()\n"
                    << "b = torch.jit.load('" << models_["cpp_resized"] << "').eval()\n"
                    << "x = torch.rand(2, 4, 32, 48) * 2 - 1\n"
                    << "with torch.no_grad():\n"
                    << "    ya, yb = a(x), b(x)\n"
                    << "assert ya.shape == yb.shape == (2, 1, 32, 48), (ya.shape, yb.shape)\n"
                    << "d = float((ya - yb).abs().max())\n"
                    << "print('max |difference| %.3g' % d)\n"
                    << "raise SystemExit(0 if d < 1e-6 else 1)\n";
  const int cmp = std::system(("/usr/bin/python3 " + py + " > " + root_ + "/compare_resized.log 2>&1").c_str());
  std::ifstream cmp_log(root_ + "/compare_resized.log");
  const std::string cmp_out((std::istreambuf_iterator<char>(cmp_log)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(WIFEXITED(cmp) && WEXITSTATUS(cmp) == 0) << cmp_out;

  {
    DepthPredictor p(models_["cpp_resized"], std::numeric_limits<double>::quiet_NaN(), "cpu", /*optimise=*/false);
    EXPECT_EQ(p.contract().input_width, 48);
    EXPECT_EQ(p.contract().input_height, 32);
    EXPECT_EQ(p.contract().pose_encoding, PoseEncoding::kCpp);
    EXPECT_EQ(p.contract().document["weights_from"]["model"], "unet_cpp.pt");
    EXPECT_EQ(p.contract().document["weights_from"]["input"], nlohmann::json::array({32, 24}));
  }
  TrainOptions o = tinyOptions(TrainMode::kBoth, "resized_tuned.pt");
  o.model.init_path = models_["cpp_resized"];
  o.epochs = 1;
  const TrainReport r = Trainer(o, memoryData()).run();
  EXPECT_GT(r.steps, 0);
  DepthPredictor tuned(o.out);
  EXPECT_EQ(tuned.contract().input_width, 48);
  EXPECT_EQ(tuned.contract().input_height, 32);

  // A flag that contradicts the parent is refused, naming both.
  const std::string log = root_ + "/resize_bad.log";
  const std::string cmd = "/usr/bin/python3 " + std::string(PADEPTH_SOURCE_DIR) + "/scripts/make_models.py --weights-from " +
                          models_["cpp"] + " --encoding none --width 48 --height 32 --out " + root_ + "/bad.pt > " +
                          log + " 2>&1";
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  std::ifstream f(log);
  const std::string out((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("--encoding none contradicts"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(root_ + "/bad.pt"));
}

TEST_F(TrainerTest, ModelModeMismatchIsAnError) {
  TrainOptions o = tinyOptions(TrainMode::kVanilla, "mismatch.pt");
  o.model.init_path = models_["cpp"];
  try {
    Trainer t(o, memoryData());
    FAIL() << "no throw";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(models_["cpp"]), std::string::npos) << w;
    EXPECT_NE(w.find("'cpp'"), std::string::npos) << w;
    EXPECT_NE(w.find("'none'"), std::string::npos) << w;
    EXPECT_NE(w.find("vanilla"), std::string::npos) << w;
  }
  o.model.init_path = models_["pose"];
  EXPECT_THROW(Trainer(o, memoryData()), ModelLoadError);
  o.task = TrainTask::kPose;
  o.model.init_path = models_["none"];
  try {
    Trainer t(o, memoryData());
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("depth model"), std::string::npos) << e.what();
  }
  o.task = TrainTask::kDepth;
  o.model.init_path = root_ + "/missing.pt";
  try {
    Trainer t(o, memoryData());
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.pt"), std::string::npos) << e.what();
  }
  o.model.init_path = models_["none"];
  o.batch = 0;
  EXPECT_THROW(Trainer(o, memoryData()), InputError);
}

TEST_F(TrainerTest, BadDataFolderNamesThePath) {
  auto message = [](const std::string& dir, const std::string& train, const std::string& val) {
    try {
      openTrainingData(dir, train, val);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string missing = root_ + "/no_such_folder";
  EXPECT_NE(message(missing, "t", "v").find(missing), std::string::npos);
  const std::string empty = root_ + "/empty_folder";
  fs::create_directories(empty);
  EXPECT_NE(message(empty, "t", "v").find(empty), std::string::npos);
  EXPECT_NE(message(data_dir_, "splits/nope.txt", "splits/val.txt").find("nope.txt"), std::string::npos);
  const std::string bad_list = root_ + "/bad_list.txt";
  writeFrameList(bad_list, {0, 99});
  const std::string m = message(data_dir_, bad_list, "splits/val.txt");
  EXPECT_NE(m.find(bad_list), std::string::npos) << m;
  EXPECT_NE(m.find("99"), std::string::npos) << m;
  const std::string overlap = root_ + "/overlap.txt";
  writeFrameList(overlap, {12, 3});
  EXPECT_NE(message(data_dir_, "splits/train.txt", overlap).find("also in the training list"),
            std::string::npos);
  // A frame whose image is gone fails in a worker; the error reaches the caller with the file name.
  const std::string broken = root_ + "/broken";
  fs::copy(data_dir_, broken, fs::copy_options::recursive);
  fs::remove(broken + "/rgb/" + frameFileStem(5) + ".png");
  TrainOptions o = tinyOptions(TrainMode::kVanilla, "broken.pt");
  try {
    trainFromFolder(o, broken, "splits/train.txt", "splits/val.txt");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(frameFileStem(5) + ".png"), std::string::npos) << e.what();
  }
}

// Issue 32, item 4: `train` on a folder whose depth is all invalid (or in the wrong unit) ran with loss
// NaN and failed only at validation. Now its frames are looked at before the first step: the folder is
// refused at once, naming the list and the likely cause. And (item 1 for train) --out is never an input
// of the run, nor a file that is not a model with a contract.
TEST_F(TrainerTest, FramesAndOutputAreCheckedBeforeTheFirstStep) {
  auto message = [](const std::string& dir) {
    try {
      openTrainingData(dir, "splits/train.txt", "splits/val.txt");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string nan_dir = root_ + "/nan_depth";
  fs::copy(data_dir_, nan_dir, fs::copy_options::recursive);
  const cv::Mat invalid(48, 64, CV_16UC1, cv::Scalar(0));  // 0 = invalid in the dataset format
  for (int i = 0; i < kFrames; ++i) cv::imwrite(depthPath(nan_dir, i), invalid);
  std::string m = message(nan_dir);
  EXPECT_NE(m.find("no valid depth pixel in any of its"), std::string::npos) << m;
  EXPECT_NE(m.find("not training on it"), std::string::npos) << m;
  const std::string mm_dir = root_ + "/tiny_depth";
  fs::copy(data_dir_, mm_dir, fs::copy_options::recursive);
  const cv::Mat one_mm(48, 64, CV_16UC1, cv::Scalar(2));  // 2 mm: metres stored as millimetres
  for (int i = 0; i < kFrames; ++i) cv::imwrite(depthPath(mm_dir, i), one_mm);
  m = message(mm_dir);
  EXPECT_NE(m.find("the typical depth is 0.002 m"), std::string::npos) << m;
  EXPECT_EQ(message(data_dir_), "(no error)");

  const std::string exe = PADEPTH_EXE;
  const std::string log = root_ + "/checked.log";
  const std::string base = exe + " train --train-list splits/train.txt --val-list splits/val.txt --mode cpp "
                                 "--epochs 1 --batch 4 --threads 1 --quiet --init " + models_["cpp"];
  int rc = std::system((base + " --data " + nan_dir + " --out " + root_ + "/nan.pt > " + log + " 2>&1").c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 1) << rc;
  EXPECT_FALSE(fs::exists(root_ + "/nan.pt"));
  // --out onto the --init model, and onto a file that is not a model.
  rc = std::system((base + " --data " + data_dir_ + " --out " + models_["cpp"] + " > " + log + " 2>&1").c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2) << rc;
  std::stringstream text;
  text << std::ifstream(log).rdbuf();
  EXPECT_NE(text.str().find("is this run's input --init"), std::string::npos) << text.str();
  const std::string notes = root_ + "/notes.pt";
  std::ofstream(notes) << "my notes";
  rc = std::system((base + " --data " + data_dir_ + " --out " + notes + " > " + log + " 2>&1").c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2) << rc;
  std::stringstream text2;
  text2 << std::ifstream(log).rdbuf();
  EXPECT_NE(text2.str().find("not a TorchScript model"), std::string::npos) << text2.str();
  std::stringstream kept;
  kept << std::ifstream(notes).rdbuf();
  EXPECT_EQ(kept.str(), "my notes");
}

// padepth train-pose end to end through the CLI: --arch path (make_models.py), contract record with
// validation errors in degrees and metres, the model loads as a PoseRegressor. Also padepth train's
// exit codes for a bad folder (1) and bad flags (2).
TEST_F(TrainerTest, CommandLine) {
  const std::string exe = PADEPTH_EXE;
  const std::string out = root_ + "/pose_cli.pt";
  const std::string log = root_ + "/cli.log";
  std::string cmd = exe + " train-pose --data " + data_dir_ +
                    " --train-list splits/train.txt --val-list splits/val.txt --base 4 --width 32 --height 24"
                    " --epochs 2 --batch 4 --threads 1 --seed 1 --pda --quiet --out " + out + " > " + log + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  PoseRegressor reg(out);
  const nlohmann::json& v = reg.contract().document["training"]["validation"];
  EXPECT_TRUE(v["pitch_deg"].is_number());
  EXPECT_TRUE(v["roll_deg"].is_number());
  EXPECT_TRUE(v["height_m"].is_number());
  EXPECT_EQ(reg.contract().document["training"]["init"]["source"], "make_models.py");
  const CameraPose p = reg.predict(val_[0].rgb, val_[0].intrinsics);
  EXPECT_TRUE(std::isfinite(p.pitch) && std::isfinite(p.height));

  const std::string missing = root_ + "/cli_missing_dir";
  cmd = exe + " train --data " + missing + " --train-list a --val-list b --mode cpp --init " + models_["cpp"] +
        " --out " + root_ + "/x.pt > " + log + " 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 1) << rc;
  std::stringstream text;
  text << std::ifstream(log).rdbuf();
  EXPECT_NE(text.str().find(missing), std::string::npos) << text.str();
  cmd = exe + " train --data " + data_dir_ + " --train-list a --val-list b --mode cpp --out x.pt > " + log + " 2>&1";
  const int rc2 = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(rc2) && WEXITSTATUS(rc2) == 2) << rc2;  // neither --init nor --arch
}

// SIGTERM (timeout, docker stop, systemd) stops `padepth train` the way Ctrl-C does: it writes the
// checkpoint, reports the interruption, exits 143, and --resume finishes the training from there. The
// signal is sent once the trainer has printed its header, i.e. after its handlers are installed; an
// uncaught SIGTERM would also give 143 from the shell, hence the checks on the summary and checkpoint.
TEST_F(TrainerTest, TermSignalCheckpointsAndResumeFinishes) {
  const std::string out = root_ + "/term_cli.pt";
  const std::string log = root_ + "/term_cli.log";
  const std::string base = std::string(PADEPTH_EXE) + " train --data " + data_dir_ +
                           " --train-list splits/train.txt --val-list splits/val.txt --mode cpp --init " +
                           models_["cpp"] + " --batch 4 --threads 1 --workers 1 --seed 2 --out " + out;
  // Far more steps than the test could wait for: only the signal ends this run.
  const std::string script =
      base + " --epochs 100000 > " + log + " 2>&1 & pid=$!\n"
      "for i in $(seq 600); do grep -q 'training frames' " + log + " 2>/dev/null && break; sleep 0.1; done\n"
      "kill -TERM $pid\nwait $pid\nexit $?\n";
  const std::string script_path = root_ + "/term_cli.sh";
  std::ofstream(script_path) << script;
  const int rc = std::system(("/bin/sh " + script_path).c_str());
  std::stringstream text;
  text << std::ifstream(log).rdbuf();
  ASSERT_TRUE(WIFEXITED(rc)) << rc;
  EXPECT_EQ(WEXITSTATUS(rc), 143) << text.str();
  EXPECT_NE(text.str().find("train: interrupted after"), std::string::npos) << text.str();
  ASSERT_TRUE(fs::exists(out + ".ckpt")) << text.str();
  // Three steps more from the checkpoint, then a normal finish.
  long long stopped_at = -1;
  const std::size_t at = text.str().find("train: interrupted after ");
  ASSERT_NE(at, std::string::npos) << text.str();
  stopped_at = std::atoll(text.str().c_str() + at + std::strlen("train: interrupted after "));
  ASSERT_GT(stopped_at, 0) << text.str();
  const std::string resumed_log = root_ + "/term_cli_resume.log";
  const int rc2 = std::system((base + " --epochs 100000 --max-steps " + std::to_string(stopped_at + 3) +
                               " --resume --quiet > " + resumed_log + " 2>&1").c_str());
  std::stringstream resumed;
  resumed << std::ifstream(resumed_log).rdbuf();
  EXPECT_TRUE(WIFEXITED(rc2) && WEXITSTATUS(rc2) == 0) << rc2 << "\n" << resumed.str();
  EXPECT_NE(resumed.str().find("train: finished after " + std::to_string(stopped_at + 3) + " steps"),
            std::string::npos) << resumed.str();
}

}  // namespace
}  // namespace pose_aware_depth
