#pragma once
// Private to the trainer: the data pipeline (no Torch here, so this TU compiles quickly).
//
// A pass (one epoch's training batches, or one validation pass) is planned up front as a list of
// batches, each a list of SampleJobs. Worker threads take batch numbers in order, build whole batches
// (load, augment, encode) and put them into a reorder buffer; next() hands them out strictly in order.
// A worker never starts batch k before batch k - capacity has been handed out, so memory is bounded
// and the pipeline stays at most `capacity` batches ahead. Everything a batch holds is a pure function
// of its jobs (each job carries its own RNG key), hence independent of which worker built it and when.
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/core/augment/photometric_augmentation.h"
#include "pose_aware_depth/inference/trainer.h"

namespace pose_aware_depth {
namespace training {

/// splitmix64 finaliser: a well-mixed 64-bit value from any 64-bit input.
std::uint64_t mix64(std::uint64_t x);
/// Key for a stream identified by several integers (order matters).
std::uint64_t streamKey(std::uint64_t seed, std::uint64_t purpose, std::uint64_t a, std::uint64_t b = 0,
                        std::uint64_t c = 0);

enum Purpose : std::uint64_t { kOrderStream = 1, kResampleStream = 2, kSampleStream = 3, kPhotometricStream = 4 };

/// Fisher-Yates permutation of 0..n-1 with indexDraw (portable, unlike std::shuffle).
std::vector<std::size_t> shuffledOrder(std::size_t n, std::mt19937_64& rng);

struct SampleJob {
  std::size_t index = 0;       ///< into the SampleSource
  std::uint64_t rng_key = 0;   ///< seeds this sample's augmentation engine
  bool augment = false;        ///< training (flip, CDA / PDA) or validation (as is)
};
using BatchJobs = std::vector<SampleJob>;

struct AugmentConfig {
  double flip_probability = 0.5;
  bool cda = false;
  bool pda = false;            ///< joint: the original and the warped view both enter the batch
  double pda_scale = 0.1;
  /// Replace scheme instead of joint: one input per frame, the warped view with probability pda_prob.
  bool pda_replace = false;
  double pda_prob = 0.5;
  /// Colour-only, per model input (each PDA view on its own), keyed by the job's key and the view;
  /// its own stream, so switching it never changes the geometric draws.
  PhotometricOptions photometric;
  /// Depth targets: valid range and normalisation (the model contract's).
  DepthRange depth_range;
};

/// One batch, ready for the optimiser. Depth: target/mask count x H x W (target normalised, 0 where
/// the mask is 0). Pose: target count x 3 (pitch, roll, height), mask empty.
struct Batch {
  int count = 0;               ///< model inputs (2 per job with PDA during training)
  std::vector<float> input;    ///< count x C x H x W
  std::vector<float> target;
  std::vector<float> mask;
  std::int64_t valid_pixels = 0;
  int pose_outside_room = 0;   ///< inputs whose pose the CPP encoder found outside (0, C)
};

/// The inputs one job contributes (1, or 2 with PDA's joint scheme when augmenting).
int inputsPerJob(const SampleJob& job, const AugmentConfig& aug);

/// Builds one batch on the calling thread (what a worker does). builder must match spec.
void buildBatch(const SampleSource& source, const BatchJobs& jobs, const AugmentConfig& aug,
                TrainTask task, ModelInputBuilder& builder, Batch* out);

class BatchPipeline {
 public:
  /// Starts `workers` threads at once. The source must outlive the pipeline.
  BatchPipeline(const SampleSource& source, std::vector<BatchJobs> batches, const AugmentConfig& aug,
                TrainTask task, const ModelInputSpec& spec, int workers, int capacity);
  /// Stops the workers (after their current batch) and joins them.
  ~BatchPipeline();
  BatchPipeline(const BatchPipeline&) = delete;
  BatchPipeline& operator=(const BatchPipeline&) = delete;

  std::size_t size() const { return batches_.size(); }
  /// The next batch in order; false when all were handed out. Rethrows a worker's exception (the first
  /// one, for the batch it happened in). *waited_s gets the time spent blocked here.
  bool next(Batch* out, double* waited_s);
  /// Seconds the workers spent building batches so far (summed over workers).
  double busySeconds() const;

 private:
  void workerLoop();

  const SampleSource& source_;
  std::vector<BatchJobs> batches_;
  AugmentConfig aug_;
  TrainTask task_;
  ModelInputSpec spec_;
  int capacity_;

  mutable std::mutex mutex_;
  std::condition_variable ready_cv_;  ///< a batch was finished
  std::condition_variable space_cv_;  ///< the consumer took one (room to start another)
  std::size_t next_to_build_ = 0;
  std::size_t handed_out_ = 0;
  std::map<std::size_t, Batch> ready_;
  std::map<std::size_t, std::exception_ptr> failed_;
  bool stop_ = false;
  double busy_s_ = 0.0;
  std::vector<std::thread> threads_;
};

}  // namespace training
}  // namespace pose_aware_depth
