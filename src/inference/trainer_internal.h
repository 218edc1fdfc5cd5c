#pragma once
// Private to the trainer: Trainer::Impl and the helpers that more than one of the trainer's translation
// units calls. The trainer is split by concern (trainer.cpp: construction and the run loop;
// trainer_step.cpp: the epoch plan, the optimiser step and validation; trainer_checkpoint.cpp: module
// state, the training record and the checkpoint; trainer_model_init.cpp: the initial model and the
// option checks; trainer_distributed.cpp: the data-parallel hooks), and this header is what they share.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/optim/adam.h>
#include <torch/script.h>

#include "pose_aware_depth/core/training/resampling_weights.h"
#include "pose_aware_depth/inference/trainer.h"
#include "distributed_group.h"
#include "training_pipeline.h"

namespace pose_aware_depth {

namespace trainer_internal {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Defined in trainer.cpp.
std::string firstLine(const std::string& s);
std::string hex64(std::uint64_t v);
std::string rangeText(const DepthRange& r);

/// The trainer runs TorchScript in the plain interpreter (graph executor optimisation off, for this
/// thread only: the flag is thread-local). The profiling executor would spend its first runs profiling
/// and compiling, and run a differently optimised graph from then on, so a resumed run (a fresh module)
/// would take a different code path from an uninterrupted one at the same step. Without fusion on CPU
/// the optimised graph is no faster for these convolutional models.
using PlainInterpreter = torch::jit::GraphOptimizerEnabledGuard;

/// The pipeline's batches live in host memory; they are wrapped with this and moved to the training
/// device (a no-op on the CPU).
const torch::TensorOptions kHostFloat = torch::TensorOptions().dtype(torch::kFloat32);

// Module state (trainer_checkpoint.cpp).
std::vector<torch::Tensor> stateTensors(const torch::jit::Module& m);
std::vector<torch::Tensor> snapshot(const torch::jit::Module& m);
void restore(torch::jit::Module& m, const std::vector<torch::Tensor>& state, const std::string& what);
std::uint64_t digest(const std::vector<torch::Tensor>& state);

// The initial model and the option checks (trainer_model_init.cpp).
std::string makeInitialModel(const TrainOptions& o, std::string* tmp_dir, nlohmann::json* init_record);
void checkModule(torch::jit::Module& module, const ModelContract& c, const TrainOptions& o,
                 const std::string& path, const torch::Device& device);
void validateOptions(const TrainOptions& o);

struct ValResult {
  double loss = 0.0;
  nlohmann::json metrics;
  double pitch_deg = 0.0, roll_deg = 0.0, height_m = 0.0;
};

}  // namespace trainer_internal

struct Trainer::Impl {
  TrainOptions opt;
  TrainingData data;
  ModelContract contract;
  torch::jit::Module module;
  std::vector<torch::Tensor> params;
  std::unique_ptr<torch::optim::Adam> adam;
  std::vector<torch::Tensor> best_state;
  nlohmann::json init_record;
  std::string ckpt_path;
  ModelInputSpec spec;
  training::AugmentConfig aug;
  std::unique_ptr<WeightedIndexSampler> rs;
  int threads = 1;
  LrSchedule schedule;              ///< opt.lr_schedule with its cosine horizon resolved
  torch::Device device{torch::kCPU};  ///< replaced by --device in the constructor
  /// Data parallel (null: one process). rank / world describe the run either way.
  DistributedSession::Impl* dist = nullptr;
  int rank = 0;
  int world = 1;

  // Bookkeeping, all in the checkpoint. Random streams need none: every one is keyed by (seed, epoch,
  // frame, draw), so the position (epoch, batch_in_epoch) is the whole RNG state.
  int epoch = 0;                    ///< current (0-based)
  std::int64_t batch_in_epoch = 0;  ///< batches of `epoch` already trained
  std::int64_t step = 0;
  std::int64_t skipped = 0;
  double best_val = std::numeric_limits<double>::infinity();
  std::int64_t best_step = -1;
  int best_epoch = -1;              ///< 1-based epoch of the best validation
  nlohmann::json best_metrics;
  std::int64_t last_val_step = -1;
  double wall_before_s = 0.0;       ///< wall time of earlier runs (before a resume)

  /// Frames per optimiser step over all ranks.
  std::int64_t globalBatch() const { return static_cast<std::int64_t>(opt.batch) * world; }
  std::int64_t batchesPerEpoch() const {
    return (static_cast<std::int64_t>(data.train->size()) + globalBatch() - 1) / globalBatch();
  }
  nlohmann::json fingerprint() const;
  nlohmann::json record(bool complete, double wall_s) const;
  std::vector<training::BatchJobs> epochPlan(int e) const;
  std::vector<training::BatchJobs> valPlan() const;
  trainer_internal::ValResult validate();
  double trainStep(training::Batch& b, bool* skipped_step);
  void saveBest(bool complete, double wall_s);
  void writeCheckpoint(double wall_s);
  void loadCheckpoint();
  void forward(const float* input, int count, float* output);
  /// module.train(), then (freeze_bn) every BatchNorm layer back to eval mode; returns how many.
  int trainMode();
  // Data parallel (trainer_distributed.cpp).
  void joinGroup();
  nlohmann::json distributedRecord() const;
  void syncGradients(torch::Tensor* loss_share);
  void syncBuffers();
  bool anyRank(bool flag, const char* what);
  void reduceSums(double* values, int n, const char* what);
  bool writer() const { return rank == 0; }
};

}  // namespace pose_aware_depth
