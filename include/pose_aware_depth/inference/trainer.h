#pragma once
// The C++ trainer behind `padepth train` and `padepth train-pose` (issue 4): trains any TorchScript
// module that follows the model contract (model_contract.h) on RGB-D frames, as in "Camera Pose
// Matters" (Zhao, Kong, Fowlkes, CVPR 2021):
//   - depth: L1 on normalised depth (depth_normalisation.h) over pixels whose ground truth is finite
//     and in the model's depth range, pooled over the batch; the range and normalisation are the
//     contract's: [1, 10] m linear (the paper's) unless TrainOptions::depth_range sets another one
//     (the robot models: [0.25, 10] m, log). Pose (train-pose): L1 on (pitch rad, roll rad, height m)
//     averaged over the batch and the three outputs;
//   - Adam, lr 1e-3, betas (0.5, 0.999), constant learning rate by default; optionally a schedule
//     (learning_rate_schedule.h: cosine or step decay, optional warm-up), recorded in the contract;
//   - optional photometric augmentation (photometric_augmentation.h), colour only, after the
//     geometric ones, on each model input, keyed by the frame's augmentation key;
//   - random horizontal flip (flip_augmentation.h: image, depth, intrinsics, roll), then per mode CDA
//     (crop_augmentation.h) or PDA (perspective_augmentation.h, scale 0.1 rad by default). PDA uses the
//     paper's joint scheme: every frame of a batch enters it twice, as the (flipped) original and as its
//     PDA-warped view, so a "pda" batch of B frames holds 2B inputs and the loss is pooled over both.
//     The CPP channel of a warped view is computed from the warped pose g' = R^T g;
//   - RS: each epoch draws N frames with replacement, with probability inversely proportional to the
//     frequency of their true pitch bin (resampling_weights.h);
//   - augmentation happens at the dataset's resolution; then ModelInputBuilder (model_input.h, the
//     predictor's own preprocessing) and depthToModel bring inputs and targets to the model size;
//   - the saved model (--out) is the one with the best validation loss (never the test set), with the
//     contract's "training" record filled in.
//
// Data pipeline: worker threads load, augment, encode and batch frames ahead of the optimiser through a
// bounded reorder queue. Batch k always holds the same frames with the same augmentation: the epoch's
// frame order comes from a seeded shuffle (Fisher-Yates on random_draws.h, keyed by (seed, epoch)) and
// each frame's augmentation from its own std::mt19937_64 keyed by (seed, epoch, frame index, draw
// number), so results do not depend on worker scheduling. With the same seed, thread count and data the
// trained weights are bit-identical (LibTorch's CPU kernels split work by the intra-op thread count, so
// a different --threads may change the last bits).
//
// Checkpoints: <out>.ckpt after every epoch and on interruption (the stop callback; SIGINT or SIGTERM
// in padepth): the module, Adam's state (torch::serialize) and the bookkeeping (epoch, step, position
// in the epoch, best validation loss and step, wall time) as JSON, in one TorchScript archive. Resuming from it
// continues exactly where it stopped: the resumed run ends with the same weights as an uninterrupted one.
//
// Data parallel (issue 17, distributed.h): with TrainOptions::distributed each rank trains on its shard
// of every global batch (batch x world size frames, the same epoch plan on every rank); gradients are
// all-reduced and averaged every step, validation sums are reduced, a stop on any rank stops all after
// the same step, and rank 0 alone writes the model and the checkpoint (which records the world size).
//
// No Torch header is included here (the tools and tests compile without Torch's headers).
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <optional>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/training/learning_rate_schedule.h"
#include "pose_aware_depth/core/augment/photometric_augmentation.h"
#include "pose_aware_depth/core/geometry/pose_encoding.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"
#include "pose_aware_depth/inference/model_contract.h"

namespace pose_aware_depth {

class DatasetReader;
class DistributedSession;

// ---- training modes -------------------------------------------------------------------------------

/// The paper's training variants. vanilla: RGB; rs: vanilla + re-sampling by pitch-bin frequency;
/// cda: vanilla + crop augmentation; pda: vanilla + PDA (joint); naive: RGB + naive pose channels;
/// cpp: RGB + CPP; clip: RGB + CPP-Clip; both: CPP + PDA (joint); blind: the CPP map alone.
enum class TrainMode { kVanilla, kRs, kCda, kPda, kNaive, kCpp, kClip, kBoth, kBlind };

const char* trainModeName(TrainMode mode);
/// Throws InputError listing the valid names for an unknown one.
TrainMode parseTrainMode(const std::string& name);
std::vector<std::string> trainModeNames();
/// The pose encoding a model trained in this mode takes (vanilla, rs, cda, pda: none; both: cpp).
PoseEncoding trainModeEncoding(TrainMode mode);
bool trainModeUsesPda(TrainMode mode);         ///< pda, both
bool trainModeUsesCda(TrainMode mode);         ///< cda
bool trainModeUsesResampling(TrainMode mode);  ///< rs

// ---- training data --------------------------------------------------------------------------------

/// Frames for training or validation. load() is called from several worker threads at once.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  virtual std::size_t size() const = 0;
  /// The frame with its images: rgb CV_8UC3 (R, G, B), depth CV_32FC1 m (NaN invalid), intrinsics
  /// and true pose. Thread safe. Throws InputError naming the file for unreadable data.
  virtual RgbdSample load(std::size_t index) const = 0;
  /// The true pose without reading images (RS weights).
  virtual CameraPose truePose(std::size_t index) const = 0;
};

/// Frames held in memory (tests, or callers that generate data on the fly).
class InMemorySamples : public SampleSource {
 public:
  /// Each sample is checked with validateRgbdSample (InputError naming its index).
  explicit InMemorySamples(std::vector<RgbdSample> samples);
  std::size_t size() const override { return samples_.size(); }
  RgbdSample load(std::size_t index) const override;
  CameraPose truePose(std::size_t index) const override;

 private:
  std::vector<RgbdSample> samples_;
};

/// The frames of a frame list in a dataset folder (dataset_io.h), images decoded on demand.
class DatasetSamples : public SampleSource {
 public:
  /// ids must all be in the reader's frames.csv (InputError naming `list_name` and the id otherwise).
  DatasetSamples(std::shared_ptr<const DatasetReader> reader, const std::vector<std::int64_t>& ids,
                 const std::string& list_name);
  std::size_t size() const override { return indices_.size(); }
  RgbdSample load(std::size_t index) const override;
  CameraPose truePose(std::size_t index) const override;

 private:
  std::shared_ptr<const DatasetReader> reader_;
  std::vector<std::size_t> indices_;  ///< rows of frames.csv
};

/// Training and validation frames of one dataset folder, with what the contract records about them.
struct TrainingData {
  std::shared_ptr<const SampleSource> train;
  std::shared_ptr<const SampleSource> val;
  /// Written into the contract's training record as "dataset": folder name, id (from meta.json),
  /// meta.json digest, the lists' names inside the dataset folder with their digests (frameListDigest),
  /// frame counts. No absolute path: a shipped model does not say where it was trained.
  nlohmann::json record = nlohmann::json::object();
};

/// Opens DIR (frames.csv, meta.json) and the two frame lists. A list path that does not exist as
/// given is looked up relative to DIR (so "splits/train.txt" works from anywhere). Throws InputError
/// naming the folder or file: missing folder, unreadable frames.csv or meta.json, missing or bad list,
/// an id not in frames.csv, an empty list.
TrainingData openTrainingData(const std::string& data_dir, const std::string& train_list,
                              const std::string& val_list);

/// "fnv1a64:<hex>" over the ids in list order, one per line: equal digests = the same frame list.
std::string frameListDigest(const std::vector<std::int64_t>& ids);

/// The id recorded for a dataset: meta.json's "dataset_id" or "id" when present, otherwise
/// "<preset>-seed<seed>-<digest>" from what meta.json holds (digest = FNV-1a 64 of its canonical dump).
std::string datasetIdFromMeta(const nlohmann::json& meta);

// ---- options, progress, report --------------------------------------------------------------------

enum class TrainTask {
  kDepth,  ///< `padepth train`: N x C x H x W -> N x 1 x H x W normalised depth
  kPose,   ///< `padepth train-pose`: N x 3 x H x W RGB -> N x 3 (pitch rad, roll rad, height m)
};

/// Where the initial module comes from: an existing model (init_path), or a fresh one of our
/// architectures built by scripts/make_models.py.
struct ModelInit {
  std::string init_path;   ///< non-empty: start from this .pt (its contract must fit the task / mode)
  std::string arch = "unet";  ///< unet | unet_lite | compact | unet_gn (depth), posenet (pose); used when init_path is empty
  int base_width = 16;
  int poolings = 3;        ///< unet / unet_lite / compact / unet_gn
  int width = 160;         ///< model input size, pixels (sides divisible by 2^poolings)
  int height = 120;
  /// Interpreter and script; empty script = search: $PADEPTH_MAKE_MODELS, then
  /// <PADEPTH_SOURCE_DIR>/scripts/make_models.py, then <prefix>/share/pose_aware_depth/scripts/ next
  /// to the running executable's installation.
  std::string python = "/usr/bin/python3";
  std::string make_models_script;
};

struct TrainOptions {
  TrainTask task = TrainTask::kDepth;
  TrainMode mode = TrainMode::kCpp;  ///< depth only
  ModelInit model;
  int epochs = 10;             ///< >= 1
  int batch = 8;               ///< frames per optimiser step (PDA's joint scheme doubles the inputs)
  double lr = 1e-3;
  double beta1 = 0.5;
  double beta2 = 0.999;
  std::uint64_t seed = 0;      ///< shuffles, augmentations and (with --arch) the initial weights
  int threads = 0;             ///< LibTorch intra-op threads (process-wide); <= 0: one per core
  int workers = 2;             ///< data pipeline threads, >= 1
  int queue_batches = 4;       ///< batches prepared ahead at most, >= 1
  double flip_probability = 0.5;
  /// BatchNorm layers stay in eval mode while training: they normalise with the parent's running
  /// statistics and never update them, while their affine weights and every other layer train.
  /// For fine-tuning (--init) on few frames or small batches, where batch statistics are noisy and
  /// the running statistics would drift to them (docs/ROBOT_DATA.md, "Fine-tune"). No effect on GroupNorm models.
  bool freeze_bn = false;
  double pda_scale = 0.1;      ///< PDA half range s, rad (angles uniform in [-s, s])
  /// PDA's batch scheme. Joint (the paper's): each frame enters as its original and its warped view,
  /// so a batch of B frames holds 2B inputs and B distinct frames. Replace: each frame enters once,
  /// as its warped view with probability pda_prob, else as itself: B inputs, B distinct frames, at the
  /// cost of the vanilla scheme per step.
  bool pda_replace = false;
  double pda_prob = 0.5;       ///< replace scheme: probability that a frame is replaced by its warped view
  bool pose_pda = false;       ///< pose task: use PDA (joint) as well; depth: decided by the mode
  std::int64_t max_steps = 0;  ///< stop after this many optimiser steps in all (0: no limit)
  std::int64_t val_every = 0;  ///< validate every N steps (0: at the end of every epoch)
  std::string out;             ///< best model; the checkpoint is out + ".ckpt"
  bool resume = false;         ///< continue from out + ".ckpt" (InputError if absent or different)
  bool progress = false;       ///< progress bar on stderr (loss, samples/s, ETA)
  /// Learning rate of step k: lr * lr_schedule.factor(k); a cosine horizon of 0 becomes the planned
  /// steps (max_steps, else epochs x batches per epoch), fixed in the checkpoint.
  LrSchedule lr_schedule;
  /// Colour-only training augmentation (off by default).
  PhotometricOptions photometric;
  /// Depth task: the model's range and normalisation, written into its contract. Unset: the initial
  /// model's (make_models.py: [1, 10] m linear), or on --resume the checkpoint's (must agree if set).
  std::optional<DepthRange> depth_range;
  /// cpu | cuda | cuda:N ("cuda" = cuda:LOCAL_RANK under a launcher). CUDA needs a CUDA LibTorch
  /// (InputError naming the fix otherwise).
  std::string device = "cpu";
  /// Data-parallel training (distributed.h): this rank's session, or null for one process. Each rank
  /// trains on its shard of every global batch of batch x world size frames; gradients are all-reduced
  /// and averaged every step; validation is sharded and reduced; rank 0 alone writes out, the
  /// checkpoint and the progress bar. The constructor runs the setup handshake and broadcasts rank 0's
  /// parameters and buffers.
  std::shared_ptr<DistributedSession> distributed;
  /// Tests only: false skips the gradient all-reduce, so each rank steps on its own shard's gradient
  /// (the ranks drift apart; the distributed tests check that they can tell).
  bool average_gradients = true;
};

/// Handed to the stop callback after every optimiser step.
struct TrainProgress {
  int epoch = 0;                   ///< 0-based
  std::int64_t batch_in_epoch = 0; ///< batches done in this epoch
  std::int64_t batches_per_epoch = 0;
  std::int64_t step = 0;           ///< optimiser steps done in all
  std::int64_t total_steps = 0;    ///< planned in all
  double loss = 0.0;               ///< of the last step
};
/// Return true to interrupt: the trainer writes the checkpoint and returns (report.interrupted).
using StopCallback = std::function<bool(const TrainProgress&)>;

struct TrainReport {
  bool interrupted = false;     ///< stopped by the callback; resume from the checkpoint
  int epochs_done = 0;          ///< complete epochs
  std::int64_t steps = 0;       ///< optimiser steps done in all (also before a resume)
  std::int64_t steps_this_run = 0;
  std::int64_t skipped_steps = 0;  ///< batches without a single valid target pixel (no step taken)
  std::vector<double> step_losses;                          ///< this run, in order
  std::vector<std::pair<std::int64_t, double>> val_history; ///< (step, validation loss), this run
  double best_val_loss = 0.0;   ///< depth: L1 on normalised depth; pose: mean of |pitch|,|roll|,|height|
  /// Started from a model file (--init): its validation loss before the first step (NaN otherwise).
  double init_val_loss = std::numeric_limits<double>::quiet_NaN();
  std::int64_t best_step = -1;
  /// Pose task: per-output mean absolute validation errors of the best model.
  double best_val_pitch_deg = 0.0, best_val_roll_deg = 0.0, best_val_height_m = 0.0;
  double wall_s = 0.0;          ///< this run
  double optimiser_wait_s = 0.0;  ///< time the optimiser waited for the pipeline (training batches)
  double validation_s = 0.0;    ///< time spent validating
  double compute_s = 0.0;       ///< forward + backward + Adam
  double worker_busy_s = 0.0;   ///< summed over workers: load + augment + encode
  std::int64_t inputs_seen = 0; ///< model inputs trained on this run (2 per frame with PDA), this rank
  int world_size = 1;           ///< ranks of the data-parallel run (1: one process)
  int rank = 0;
  double communication_s = 0.0; ///< time in c10d collectives (gradients, counts, stop flag), this run
  std::uint64_t best_weights_digest = 0;  ///< FNV-1a 64 over the best model's parameters and buffers
  std::uint64_t last_weights_digest = 0;  ///< the same for the last weights
  std::string out_path;
  std::string checkpoint_path;
  nlohmann::json record;        ///< the training record written into the contract
};

/// One training run. Construction loads or creates the module, checks it against the task and mode,
/// and (with resume) reads the checkpoint; run() trains.
class Trainer {
 public:
  /// Throws InputError (ModelLoadError for model files) for bad options, a model whose contract does not
  /// fit (kind, or pose encoding vs mode: the message names both), or a checkpoint that does not match.
  /// `data` must hold non-empty train and val sources.
  Trainer(const TrainOptions& options, TrainingData data);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// Trains until the epochs (or max_steps) are done or `stop` returns true. Writes options.out (best)
  /// and the checkpoint.
  TrainReport run(const StopCallback& stop = {});

  /// The model's contract (input size, channels, encoding).
  const ModelContract& contract() const;
  /// Runs the trainer's module in eval mode under NoGradGuard on prepared inputs (count x C x H x W,
  /// as ModelInputBuilder writes them): depth gives count x H x W normalised depth, pose count x 3.
  /// best = true uses the best weights (those saved to options.out), false the last ones.
  void forward(const float* input, int count, float* output, bool best = true);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Convenience: openTrainingData + Trainer + run.
TrainReport trainFromFolder(const TrainOptions& options, const std::string& data_dir,
                            const std::string& train_list, const std::string& val_list,
                            const StopCallback& stop = {});

}  // namespace pose_aware_depth
