#pragma once
// Portable draws from std::mt19937_64 for the augmentations and the RS sampler.
//
// std::uniform_real_distribution and std::uniform_int_distribution are implementation-defined (libstdc++
// and libc++ give different numbers for the same engine state), whereas std::mt19937_64's output sequence
// is fixed by the standard. These helpers turn engine output into values by fixed formulas, so a seed gives
// the same augmentation on every platform and standard library. Each call consumes a documented number of
// engine outputs, so callers can reason about the stream.
#include <cstdint>
#include <random>

namespace pose_aware_depth {

/// Uniform double in [0, 1) from the top 53 bits of one engine output.
inline double unitDraw(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Uniform double in [lo, hi) (lo when lo == hi); one engine output.
inline double uniformDraw(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * unitDraw(rng);
}

/// Uniform integer in [0, n) without modulo bias (rejection of the top partial block; on average
/// just over one engine output). n = 0 returns 0 without consuming anything.
inline std::uint64_t indexDraw(std::mt19937_64& rng, std::uint64_t n) {
  if (n == 0) return 0;
  // The largest multiple of n that fits in 2^64 is 2^64 - (2^64 mod n); -n % n == 2^64 mod n.
  const std::uint64_t reject_from = 0 - ((0 - n) % n);
  for (;;) {
    const std::uint64_t x = rng();
    if (reject_from == 0 || x < reject_from) return x % n;
  }
}

}  // namespace pose_aware_depth
