#pragma once
// Re-sampling (RS), the second baseline of "Camera Pose Matters" (Zhao et al., CVPR 2021): training frames
// are drawn with probability inversely proportional to the frequency of their pitch bin, so every pitch
// bin present in the training set is drawn equally often on average.
//
// Bins: pose_bins.h (pitch bins of kPitchBinDeg = 10 deg), always by the TRUE pose of each frame
// (CONVENTIONS.md "Depth targets, evaluation and binning"), also when the model is fed a noisy or
// estimated pose.
//
// Weights: with N frames, B non-empty pitch bins and n_b frames in bin b, frame i in bin b(i) gets
//   kSumOne  (default): w_i = 1 / (B n_b(i))   -- a probability distribution: sum 1, each bin 1 / B;
//   kMeanOne:           w_i = N / (B n_b(i))   -- sum N, mean 1: a drop-in per-sample loss weight.
// Both define the same sampling distribution; WeightedIndexSampler accepts either.
#include <cstddef>
#include <random>
#include <vector>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/synth/pose_sample.h"

namespace pose_aware_depth {

enum class WeightNormalisation { kSumOne, kMeanOne };

/// RS weights from each frame's true pitch (rad). Throws InputError for an empty list or a non-finite
/// pitch (the message names the index).
std::vector<double> pitchResamplingWeights(const std::vector<double>& true_pitch_rad,
                                           WeightNormalisation norm = WeightNormalisation::kSumOne);
/// The same from true poses (only the pitch is used).
std::vector<double> resamplingWeights(const std::vector<CameraPose>& true_poses,
                                      WeightNormalisation norm = WeightNormalisation::kSumOne);
/// The same from pose-pool rows.
std::vector<double> resamplingWeights(const std::vector<PoseSample>& pool,
                                      WeightNormalisation norm = WeightNormalisation::kSumOne);

/// Draws indices i in [0, N) with probability w_i / sum(w), with replacement, deterministically for a
/// given engine state: one engine output per draw (u = unitDraw(rng) * sum, the first i whose
/// cumulative weight exceeds u), identical on every platform. Zero-weight indices are never drawn.
class WeightedIndexSampler {
 public:
  /// Throws InputError for an empty list, a negative or non-finite weight (naming its index) or an
  /// all-zero list.
  explicit WeightedIndexSampler(const std::vector<double>& weights);

  std::size_t draw(std::mt19937_64& rng) const;
  std::vector<std::size_t> draw(std::mt19937_64& rng, std::size_t count) const;

  std::size_t size() const { return cumulative_.size(); }
  /// w_i / sum(w).
  double probability(std::size_t i) const;

 private:
  std::vector<double> weights_;
  std::vector<double> cumulative_;  ///< running sums of the weights
  std::size_t last_positive_ = 0;   ///< guard for u rounding up to the total
};

}  // namespace pose_aware_depth
