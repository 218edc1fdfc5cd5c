#pragma once
// Private to the generator and renderer: a small portable RNG (SplitMix64) and hash helpers, so that
// scenes and sensor noise are bit-identical on every platform and standard library (std::
// distributions are implementation-defined) and every draw is keyed by (seed, scene, frame, ...).
#include <cstdint>

#include "../base/splitmix_rng.h"

namespace pose_aware_depth {
namespace scene_detail {

using rng_detail::mix64;
using rng_detail::unitFromBits;

/// Hash of a key sequence (the generator's salt); different orders give different values.
inline std::uint64_t hashKey(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0,
                             std::uint64_t d = 0) {
  return rng_detail::saltedHash(0x5851F42D4C957F2Dull, a, b, c, d);
}

using SceneRng = rng_detail::SplitMixRng;

}  // namespace scene_detail
}  // namespace pose_aware_depth
