#pragma once
// Private to the pose presets, trajectories and IMU simulation: a portable RNG (SplitMix64) with
// our own uniform and normal transforms. std:: distributions are implementation-defined, so they
// would make pools differ between standard libraries; every draw here is keyed by (seed, stream,
// index), which also makes results independent of the thread count.
#include <cstdint>

#include "../base/splitmix_rng.h"

namespace pose_aware_depth {
namespace pose_detail {

using rng_detail::mix64;

/// Order-sensitive hash of a key sequence (the pose presets' salt).
inline std::uint64_t hashKey(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0, std::uint64_t d = 0) {
  return rng_detail::saltedHash(0xA0761D6478BD642Full, a, b, c, d);
}

/// Stream tags, so that the same (seed, index) in different uses gives unrelated numbers.
enum : std::uint64_t {
  kStreamPoolRow = 0x506F6F6C526F7731ull,    // one pose-pool row
  kStreamTrajectory = 0x5472616A65637431ull, // trajectory planning
  kStreamImuNoise = 0x496D754E6F697331ull,   // one IMU sample's noise
};

using PoseRng = rng_detail::SplitMixRng;

}  // namespace pose_detail
}  // namespace pose_aware_depth
