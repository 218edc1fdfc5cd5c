#pragma once
// Private to the core: one portable random number generator (SplitMix64; Steele, Lea, Flood 2014)
// with our own uniform, normal and integer transforms. std:: distributions are implementation-
// defined, so generated scenes, pose pools and sensor noise would differ between standard libraries;
// every draw is keyed by a hash of (seed, stream, index...), which also makes results independent of
// the thread count. The generator (scene_rng.h) and the pose presets (pose_rng.h) use it under their
// own hash salts, so the same key in the two never gives the same numbers.
#include <cmath>
#include <cstdint>

namespace pose_aware_depth {
namespace rng_detail {

/// SplitMix64 finaliser: a good 64-bit mixing function.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Order-sensitive hash of up to four keys under a salt.
inline std::uint64_t saltedHash(std::uint64_t salt, std::uint64_t a, std::uint64_t b, std::uint64_t c,
                                std::uint64_t d) {
  std::uint64_t h = mix64(a ^ salt);
  h = mix64(h ^ b);
  h = mix64(h ^ c);
  return mix64(h ^ d);
}

/// Uniform double in [0, 1) from the top 53 bits.
inline double unitFromBits(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }

class SplitMixRng {
 public:
  explicit SplitMixRng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return unitFromBits(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller; one value per call, the partner is dropped so the stream position
  /// is a simple function of the number of calls).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]: log finite
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  double normal(double mean, double sd) { return mean + sd * normal(); }
  /// Integer in [lo, hi] (inclusive); the slight modulo bias is irrelevant for layout choices.
  int integer(int lo, int hi) {
    if (hi <= lo) return lo;
    return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool chance(double p) { return uniform() < p; }

 private:
  std::uint64_t state_;
};

}  // namespace rng_detail
}  // namespace pose_aware_depth
