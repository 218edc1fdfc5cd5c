// Material palettes per surface role. Colours are linear RGB albedo; they are drawn in HSV (perceptual
// enough for variety) and converted with a square as a cheap sRGB -> linear approximation.
#include <algorithm>
#include <cmath>

#include "scene_materials.h"

namespace pose_aware_depth {
namespace scene_detail {

namespace {

Eigen::Vector3f hsvLinear(double h, double s, double v) {
  h = h - std::floor(h);
  const double c = v * s;
  const double hp = h * 6.0;
  const double x = c * (1.0 - std::abs(std::fmod(hp, 2.0) - 1.0));
  double r = 0, g = 0, b = 0;
  if (hp < 1) { r = c; g = x; }
  else if (hp < 2) { r = x; g = c; }
  else if (hp < 3) { g = c; b = x; }
  else if (hp < 4) { g = x; b = c; }
  else if (hp < 5) { r = x; b = c; }
  else { r = c; b = x; }
  const double m = v - c;
  auto lin = [](double e) { return static_cast<float>(e * e); };
  return Eigen::Vector3f(lin(r + m), lin(g + m), lin(b + m));
}

Eigen::Vector3f scaled(const Eigen::Vector3f& c, double f) {
  return (c * static_cast<float>(f)).cwiseMin(1.0f);
}

}  // namespace

Material drawMaterial(MaterialRole role, SceneRng* rng) {
  SceneRng& r = *rng;
  Material m;
  m.pattern_seed = static_cast<std::uint32_t>(r.next() >> 32);
  switch (role) {
    case MaterialRole::kFloor: {
      const double pick = r.uniform();
      if (pick < 0.4) {  // parquet / planks
        m.kind = TextureKind::kWood;
        m.colour_a = hsvLinear(r.uniform(0.05, 0.11), r.uniform(0.35, 0.7), r.uniform(0.45, 0.85));
        m.colour_b = scaled(m.colour_a, r.uniform(0.45, 0.75));
        m.scale_m = r.uniform(0.12, 0.25);
      } else if (pick < 0.7) {
        m.kind = TextureKind::kTiles;
        m.colour_a = hsvLinear(r.uniform(), r.uniform(0.0, 0.3), r.uniform(0.5, 0.95));
        m.colour_b = scaled(m.colour_a, r.uniform(0.4, 0.7));
        m.scale_m = r.uniform(0.25, 0.6);
      } else if (pick < 0.85) {  // carpet
        m.kind = TextureKind::kNoise;
        m.colour_a = hsvLinear(r.uniform(), r.uniform(0.1, 0.6), r.uniform(0.3, 0.75));
        m.colour_b = scaled(m.colour_a, r.uniform(0.6, 0.85));
        m.scale_m = r.uniform(0.05, 0.2);
      } else {
        m.kind = TextureKind::kChecker;
        m.colour_a = hsvLinear(r.uniform(), r.uniform(0.0, 0.2), r.uniform(0.7, 0.95));
        m.colour_b = hsvLinear(r.uniform(), r.uniform(0.0, 0.3), r.uniform(0.15, 0.45));
        m.scale_m = r.uniform(0.3, 0.5);
      }
      break;
    }
    case MaterialRole::kCeiling:
      m.kind = r.chance(0.8) ? TextureKind::kPaint : TextureKind::kTiles;
      m.colour_a = hsvLinear(r.uniform(0.05, 0.2), r.uniform(0.0, 0.08), r.uniform(0.85, 0.98));
      m.colour_b = scaled(m.colour_a, 0.8);
      m.scale_m = r.uniform(0.5, 0.7);
      break;
    case MaterialRole::kWall:
      m.kind = r.chance(0.75) ? TextureKind::kPaint : TextureKind::kNoise;
      m.colour_a = hsvLinear(r.uniform(), r.uniform(0.0, 0.35), r.uniform(0.6, 0.95));
      m.colour_b = scaled(m.colour_a, r.uniform(0.8, 0.92));
      m.scale_m = r.uniform(0.3, 0.8);
      break;
    case MaterialRole::kAccentWall: {
      const double pick = r.uniform();
      m.kind = pick < 0.45 ? TextureKind::kStripes : (pick < 0.7 ? TextureKind::kTiles : TextureKind::kPaint);
      m.colour_a = hsvLinear(r.uniform(), r.uniform(0.2, 0.7), r.uniform(0.4, 0.9));
      m.colour_b = hsvLinear(r.uniform(), r.uniform(0.0, 0.5), r.uniform(0.5, 0.95));
      m.scale_m = m.kind == TextureKind::kStripes ? r.uniform(0.08, 0.4) : r.uniform(0.15, 0.35);
      break;
    }
    case MaterialRole::kWood:
      m.kind = TextureKind::kWood;
      m.colour_a = hsvLinear(r.uniform(0.04, 0.12), r.uniform(0.3, 0.75), r.uniform(0.3, 0.85));
      m.colour_b = scaled(m.colour_a, r.uniform(0.5, 0.8));
      m.scale_m = r.uniform(0.02, 0.08);
      break;
    case MaterialRole::kFabric:
      m.kind = r.chance(0.7) ? TextureKind::kNoise : TextureKind::kStripes;
      m.colour_a = hsvLinear(r.uniform(), r.uniform(0.2, 0.8), r.uniform(0.3, 0.9));
      m.colour_b = scaled(m.colour_a, r.uniform(0.55, 0.85));
      m.scale_m = r.uniform(0.03, 0.15);
      break;
    case MaterialRole::kPainted:
      m.kind = TextureKind::kPaint;
      m.colour_a = hsvLinear(r.uniform(), r.uniform(0.0, 0.6), r.uniform(0.3, 0.95));
      m.colour_b = m.colour_a;
      m.scale_m = 0.5;
      break;
    case MaterialRole::kMetal:
      m.kind = TextureKind::kNoise;
      m.colour_a = hsvLinear(r.uniform(), r.uniform(0.0, 0.1), r.uniform(0.15, 0.6));
      m.colour_b = scaled(m.colour_a, 0.85);
      m.scale_m = 0.02;
      break;
    case MaterialRole::kObject: {
      const double pick = r.uniform();
      m.kind = pick < 0.5 ? TextureKind::kPaint : (pick < 0.8 ? TextureKind::kStripes : TextureKind::kChecker);
      m.colour_a = hsvLinear(r.uniform(), r.uniform(0.3, 0.9), r.uniform(0.3, 0.95));
      m.colour_b = hsvLinear(r.uniform(), r.uniform(0.2, 0.9), r.uniform(0.2, 0.95));
      m.scale_m = r.uniform(0.02, 0.08);
      break;
    }
    case MaterialRole::kArt: {
      const double pick = r.uniform();
      m.kind = pick < 0.4 ? TextureKind::kNoise : (pick < 0.7 ? TextureKind::kStripes : TextureKind::kChecker);
      m.colour_a = hsvLinear(r.uniform(), r.uniform(0.3, 1.0), r.uniform(0.4, 1.0));
      m.colour_b = hsvLinear(r.uniform(), r.uniform(0.3, 1.0), r.uniform(0.1, 0.9));
      m.scale_m = r.uniform(0.04, 0.2);
      break;
    }
  }
  return m;
}

}  // namespace scene_detail
}  // namespace pose_aware_depth
