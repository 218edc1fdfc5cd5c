// Procedural textures: value noise on an integer lattice keyed by the material's pattern seed.
#include <cmath>
#include <cstdint>

#include "pose_aware_depth/core/synth/render.h"

namespace pose_aware_depth {

namespace {

inline std::uint32_t hash2(std::int32_t x, std::int32_t y, std::uint32_t seed) {
  std::uint32_t h = seed ^ 0x9E3779B9u;
  h ^= static_cast<std::uint32_t>(x) * 0x85EBCA6Bu;
  h = (h ^ (h >> 13)) * 0xC2B2AE35u;
  h ^= static_cast<std::uint32_t>(y) * 0x27D4EB2Fu;
  h = (h ^ (h >> 15)) * 0x165667B1u;
  return h ^ (h >> 16);
}

inline float hashUnit(std::int32_t x, std::int32_t y, std::uint32_t seed) {
  return static_cast<float>(hash2(x, y, seed) >> 8) * (1.0f / 16777216.0f);
}

/// Lattice index of a coordinate, safe for any finite double (clamped far outside any room).
inline std::int32_t cell(double x) {
  const double f = std::floor(x);
  if (f < -1e9) return -1000000000;
  if (f > 1e9) return 1000000000;
  return static_cast<std::int32_t>(f);
}

/// Smooth value noise in [0, 1).
float valueNoise(double x, double y, std::uint32_t seed) {
  const std::int32_t ix = cell(x), iy = cell(y);
  const float fx = static_cast<float>(x - std::floor(x)), fy = static_cast<float>(y - std::floor(y));
  const float sx = fx * fx * (3.0f - 2.0f * fx), sy = fy * fy * (3.0f - 2.0f * fy);
  const float a = hashUnit(ix, iy, seed), b = hashUnit(ix + 1, iy, seed);
  const float c = hashUnit(ix, iy + 1, seed), d = hashUnit(ix + 1, iy + 1, seed);
  const float top = a + (b - a) * sx, bottom = c + (d - c) * sx;
  return top + (bottom - top) * sy;
}

float fbm(double x, double y, std::uint32_t seed) {
  return 0.55f * valueNoise(x, y, seed) + 0.3f * valueNoise(2.03 * x, 2.03 * y, seed + 17u) +
         0.15f * valueNoise(4.1 * x, 4.1 * y, seed + 31u);
}

inline Eigen::Vector3f mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float f) {
  return a + (b - a) * f;
}

}  // namespace

namespace {

Eigen::Vector3f baseAlbedo(const Material& m, double s, double t) {
  const double scale = m.scale_m > 1e-6 ? m.scale_m : 1e-6;
  switch (m.kind) {
    case TextureKind::kPaint: {
      const float n = valueNoise(s / 0.6, t / 0.6, m.pattern_seed);
      return m.colour_a * (0.94f + 0.12f * n);
    }
    case TextureKind::kWood: {
      // Planks five grain periods wide along s; grain rings run along t, wobbled by noise.
      const double plank_w = scale * 5.0;
      const std::int32_t plank = cell(s / plank_w);
      const float plank_tint = 0.85f + 0.3f * hashUnit(plank, 7, m.pattern_seed);
      const double u = s / scale + 4.0 * hashUnit(plank, 3, m.pattern_seed);
      const double w = u + 0.9 * valueNoise(u * 0.25, t / (scale * 10.0), m.pattern_seed + 5u);
      const float ring = static_cast<float>(0.5 + 0.5 * std::sin(6.283185307179586 * w));
      const float seam = (s / plank_w - std::floor(s / plank_w)) < 0.03 ? 0.55f : 1.0f;
      return mix(m.colour_a, m.colour_b, ring * ring * ring) * (plank_tint * seam);
    }
    case TextureKind::kTiles: {
      const double u = s / scale, v = t / scale;
      const double fu = u - std::floor(u), fv = v - std::floor(v);
      const double edge = std::fmin(std::fmin(fu, 1.0 - fu), std::fmin(fv, 1.0 - fv));
      if (edge < 0.035) return m.colour_b;
      const float tint = 0.9f + 0.2f * hashUnit(cell(u), cell(v), m.pattern_seed);
      return m.colour_a * tint;
    }
    case TextureKind::kStripes: {
      const double u = s / scale;
      return (u - std::floor(u)) < 0.5 ? m.colour_a : m.colour_b;
    }
    case TextureKind::kNoise:
      return mix(m.colour_a, m.colour_b, fbm(s / scale, t / scale, m.pattern_seed));
    case TextureKind::kChecker: {
      const std::int32_t k = cell(s / scale) + cell(t / scale);
      return (k & 1) ? m.colour_b : m.colour_a;
    }
    case TextureKind::kWeave: {
      // Warp and weft threads: in each cell one direction lies on top (alternating like a plain
      // weave), its thread profile a raised sine; slight per-thread tint.
      const double u = s / scale, v = t / scale;
      const std::int32_t iu = cell(u), iv = cell(v);
      const bool warp_on_top = ((iu + iv) & 1) == 0;
      const double f = warp_on_top ? u - std::floor(u) : v - std::floor(v);
      const float profile = static_cast<float>(0.75 + 0.25 * std::sin(3.141592653589793 * f));
      const float tint = 0.92f + 0.16f * hashUnit(warp_on_top ? iu : iv, warp_on_top ? 1 : 2, m.pattern_seed);
      return (warp_on_top ? m.colour_a : m.colour_b) * (profile * tint);
    }
    case TextureKind::kSpeckle: {
      // Chips of about scale_m: value noise at 1 / scale thresholded into colour_b chips and darker
      // specks, over a faintly mottled base.
      const float n = valueNoise(s / scale, t / scale, m.pattern_seed);
      const float fine = valueNoise(3.7 * s / scale, 3.7 * t / scale, m.pattern_seed + 11u);
      if (n > 0.78f) return m.colour_b;
      if (fine > 0.86f) return m.colour_a * 0.45f;
      return m.colour_a * (0.93f + 0.1f * fine);
    }
  }
  return m.colour_a;
}

}  // namespace

Eigen::Vector3f materialAlbedo(const Material& m, double s, double t) {
  const Eigen::Vector3f a = baseAlbedo(m, s, t);
  if (m.variation <= 0.0f) return a;
  // Low-frequency variation (uneven paint, dirt): period ~2.5 m, its own noise lattice.
  const float n = 0.65f * valueNoise(s / 2.5, t / 2.5, m.pattern_seed + 101u) +
                  0.35f * valueNoise(s / 0.9, t / 0.9, m.pattern_seed + 211u);
  return (a * (1.0f + m.variation * (n - 0.5f))).cwiseMin(1.0f);
}

}  // namespace pose_aware_depth
