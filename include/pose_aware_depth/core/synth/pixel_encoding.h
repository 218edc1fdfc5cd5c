#pragma once
// The renderers' last step: linear RGB -> 8-bit through a 2.2 gamma (input quantised to 4096 steps),
// with optional Gaussian sensor noise per pixel and channel. The noise of pixel i comes from a hash of
// (noise key, i), never from a shared RNG, so images are byte-identical for any thread count. Shared by
// the procedural renderer (render.h) and the furnished-room renderer, so both have one look.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace pose_aware_depth {

class PixelEncoder {
 public:
  /// noise_sigma in 8-bit levels (0: none); noise_key from renderNoiseKey().
  PixelEncoder(double noise_sigma, std::uint64_t noise_key);

  /// Writes px[0..2] (R, G, B) for the linear colour (clamped to [0, 1]) of pixel `pixel_index`
  /// (row * width + column).
  void encode(const Eigen::Vector3f& linear, std::uint64_t pixel_index, std::uint8_t* px) const {
    std::array<int, 3> idx;
    for (int c = 0; c < 3; ++c) {
      const float x = std::min(std::max(linear[c], 0.0f), 1.0f);
      idx[c] = static_cast<int>(x * 4095.0f + 0.5f);
    }
    if (!noisy_) {
      for (int c = 0; c < 3; ++c) px[c] = byte_[idx[c]];
      return;
    }
    const std::uint64_t h = mixNoise(pixel_index);
    for (int c = 0; c < 3; ++c) {
      const float g = gauss_[(h >> (12 * c)) & 4095u];
      const float val = std::nearbyint(level_[idx[c]] + sigma_ * g);
      px[c] = static_cast<std::uint8_t>(std::min(255.0f, std::max(0.0f, val)));
    }
  }

 private:
  std::uint64_t mixNoise(std::uint64_t pixel_index) const;
  bool noisy_;
  float sigma_;
  std::uint64_t key_;
  const float* level_;         ///< 4096 gamma-encoded levels as floats (0..255)
  const std::uint8_t* byte_;   ///< the same rounded to bytes
  const float* gauss_;         ///< 4096 standard normal quantiles
};

/// The noise key of a frame: a hash of the scene's seed and id and the frame id.
std::uint64_t renderNoiseKey(std::uint64_t dataset_seed, int scene_id, std::uint64_t frame_id);

}  // namespace pose_aware_depth
