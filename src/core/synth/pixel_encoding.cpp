// Tables of the pixel encoder (pixel_encoding.h).
#include "pose_aware_depth/core/synth/pixel_encoding.h"

#include "scene_rng.h"

namespace pose_aware_depth {
namespace {

/// Linear [0, 1] -> 8-bit with a 2.2 gamma, quantised input (4096 steps), as floats for the noise path.
struct GammaLut {
  std::array<float, 4096> level;
  std::array<std::uint8_t, 4096> byte;
  GammaLut() {
    for (int i = 0; i < 4096; ++i) {
      level[i] = static_cast<float>(255.0 * std::pow(i / 4095.0, 1.0 / 2.2));
      byte[i] = static_cast<std::uint8_t>(std::lround(level[i]));
    }
  }
};

/// Standard normal quantiles at (i + 0.5) / 4096 (tails cut at about 3.5 sigma), by bisection on erfc
/// so the table is exact to double precision and identical on every run.
struct GaussTable {
  std::array<float, 4096> q;
  GaussTable() {
    for (int i = 0; i < 4096; ++i) {
      const double p = (i + 0.5) / 4096.0;
      double lo = -8.0, hi = 8.0;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double cdf = 0.5 * std::erfc(-mid / std::sqrt(2.0));
        (cdf < p ? lo : hi) = mid;
      }
      q[i] = static_cast<float>(0.5 * (lo + hi));
    }
  }
};

const GammaLut& gammaLut() {
  static const GammaLut lut;
  return lut;
}
const GaussTable& gaussTable() {
  static const GaussTable table;
  return table;
}

}  // namespace

PixelEncoder::PixelEncoder(double noise_sigma, std::uint64_t noise_key)
    : noisy_(noise_sigma > 0.0),
      sigma_(static_cast<float>(noise_sigma)),
      key_(noise_key),
      level_(gammaLut().level.data()),
      byte_(gammaLut().byte.data()),
      gauss_(gaussTable().q.data()) {}

std::uint64_t PixelEncoder::mixNoise(std::uint64_t pixel_index) const {
  return scene_detail::mix64(key_ ^ (pixel_index * 0xD6E8FEB86659FD93ull));
}

std::uint64_t renderNoiseKey(std::uint64_t dataset_seed, int scene_id, std::uint64_t frame_id) {
  return scene_detail::hashKey(dataset_seed, static_cast<std::uint64_t>(scene_id), frame_id, 0x5E4503ull);
}

}  // namespace pose_aware_depth
