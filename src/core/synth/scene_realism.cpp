// The room generator's realism options (SceneParams::realism): realistic materials, thin structures
// and clutter, each drawn from a stream of its own (reseed) after the base room; Builder::build draws
// the exposure option from its stream the same way.
#include <algorithm>
#include <cmath>
#include <vector>

#include "scene_builder.h"

namespace pose_aware_depth {
namespace scene_detail {

// ---- realism options (SceneParams::realism) ----------------------------------------------------

void Builder::reseed(int bit) {
  rng_ = SceneRng(scene_detail::hashKey(s_.dataset_seed, static_cast<std::uint64_t>(s_.scene_id), 0x2EA115ull,
                                        static_cast<std::uint64_t>(bit)));
}

/// Woven fabrics, speckled stone floors, low-frequency variation on painted walls and ceilings,
/// specular highlights on glazed tiles, varnished wood, metal and some objects.
void Builder::realisticMaterials() {
  reseed(kRealismMaterials);
  auto spec = [&](int i, double lo, double hi, double shin_lo, double shin_hi) {
    Material& m = s_.materials[static_cast<std::size_t>(i)];
    m.specular = static_cast<float>(rng_.uniform(lo, hi));
    m.shininess = static_cast<float>(rng_.uniform(shin_lo, shin_hi));
  };
  for (int i : {fabric_, fabric2_}) {
    Material& m = s_.materials[static_cast<std::size_t>(i)];
    if (rng_.chance(0.6)) {
      m.kind = TextureKind::kWeave;
      m.scale_m = rng_.uniform(0.01, 0.03);
    }
  }
  Material& floor = s_.materials[static_cast<std::size_t>(s_.floor_material)];
  if ((floor.kind == TextureKind::kChecker || floor.kind == TextureKind::kNoise) && rng_.chance(0.5)) {
    floor.kind = TextureKind::kSpeckle;
    floor.colour_b = (floor.colour_a * static_cast<float>(rng_.uniform(0.4, 1.6))).cwiseMin(1.0f);
    floor.scale_m = rng_.uniform(0.02, 0.06);
  }
  if (floor.kind == TextureKind::kTiles) spec(s_.floor_material, 0.15, 0.35, 40, 90);
  else if (floor.kind == TextureKind::kWood) spec(s_.floor_material, 0.05, 0.2, 20, 50);
  else if (floor.kind == TextureKind::kSpeckle) spec(s_.floor_material, 0.08, 0.25, 30, 70);
  for (int i : {wall_material_, accent_material_, s_.ceiling_material}) {
    Material& m = s_.materials[static_cast<std::size_t>(i)];
    if (m.kind == TextureKind::kPaint || m.kind == TextureKind::kNoise) {
      m.variation = static_cast<float>(rng_.uniform(0.12, 0.35));
    }
  }
  spec(wall_material_, 0.0, 0.04, 6, 12);
  for (int i : {wood_, wood2_, door_}) spec(i, 0.04, 0.18, 15, 40);
  spec(metal_, 0.3, 0.6, 50, 120);
  spec(painted_, 0.03, 0.15, 15, 40);
  for (int i : small_) {
    if (rng_.chance(0.5)) spec(i, 0.1, 0.35, 20, 80);
  }
}

/// A free-standing spot for a footprint (sx, sy) in the main room that fits (reserve); 12 tries.
bool Builder::placeFree(double sx, double sy, double wall_gap, double gap, Box2* f) {
  for (int attempt = 0; attempt < 12; ++attempt) {
    *f = freeFootprint(sx, sy, wall_gap);
    if (reserve(*f, gap)) return true;
  }
  return false;
}

/// Chairs and stools on thin legs (1.5-4 cm), floor lamps and coat stands on 1-2 cm poles.
void Builder::thinStructures() {
  reseed(kRealismThin);
  const double area = lx_ * ly_;
  const int n = std::max(1, static_cast<int>(std::lround(area / 8.0 * rng_.uniform(0.6, 1.4))));
  for (int k = 0; k < n; ++k) {
    const double pick = rng_.uniform();
    Box2 f;
    if (pick < 0.5) {  // chair: seat, four legs, a backrest on two posts
      const double w = rng_.uniform(0.38, 0.48), seat = rng_.uniform(0.42, 0.48), t = rng_.uniform(0.025, 0.05);
      const double leg = rng_.uniform(0.015, 0.04);
      if (!placeFree(w, w, 0.2, 0.15, &f)) continue;
      const int mat = rng_.chance(0.5) ? wood_ : (rng_.chance(0.5) ? metal_ : painted_);
      const int leg_mat = rng_.chance(0.5) ? metal_ : mat;
      addBox(f, seat - t, seat, rng_.chance(0.4) ? fabric_ : mat);
      for (int i = 0; i < 4; ++i) {
        const double x = (i & 1) ? f.max().x() - leg : f.min().x();
        const double y = (i & 2) ? f.max().y() - leg : f.min().y();
        addBox(Box2(V2(x, y), V2(x + leg, y + leg)), 0.0, seat - t, leg_mat);
      }
      const double back_h = rng_.uniform(0.3, 0.45);
      const int side = rng_.integer(0, 3);
      Box2 back = f;
      if (side == 0) back.max().x() = f.min().x() + leg;
      else if (side == 1) back.min().x() = f.max().x() - leg;
      else if (side == 2) back.max().y() = f.min().y() + leg;
      else back.min().y() = f.max().y() - leg;
      addBox(back, seat + back_h * 0.45, seat + back_h, mat);  // the backrest panel on its legs' posts
      for (int i = 0; i < 4; ++i) {
        const double x = (i & 1) ? f.max().x() - leg : f.min().x();
        const double y = (i & 2) ? f.max().y() - leg : f.min().y();
        const Box2 post(V2(x, y), V2(x + leg, y + leg));
        if (back.contains(post.center())) addBox(post, seat, seat + back_h * 0.45, leg_mat);
      }
    } else if (pick < 0.75) {  // stool: round seat on three or four thin legs
      const double r = rng_.uniform(0.14, 0.2), h = rng_.uniform(0.45, 0.75), leg_r = rng_.uniform(0.008, 0.018);
      if (!placeFree(2 * r, 2 * r, 0.2, 0.15, &f)) continue;
      const int mat = rng_.chance(0.5) ? wood_ : metal_;
      addCylinder(f.center(), r, h - 0.04, h, rng_.chance(0.5) ? fabric2_ : mat);
      const int legs = rng_.chance(0.5) ? 3 : 4;
      for (int i = 0; i < legs; ++i) {
        const double a = 6.283185307179586 * i / legs;
        const V2 c = f.center() + (r - leg_r - 0.01) * V2(std::cos(a), std::sin(a));
        addCylinder(c, leg_r, 0.0, h - 0.04, metal_);
      }
    } else {  // floor lamp or coat stand: a base disc, a thin pole, a shade or hooks
      const double h = rng_.uniform(1.4, 1.85), pole = rng_.uniform(0.008, 0.015);
      if (!placeFree(0.34, 0.34, 0.15, 0.15, &f)) continue;
      addCylinder(f.center(), rng_.uniform(0.12, 0.17), 0.0, 0.025, metal_);
      addCylinder(f.center(), pole, 0.025, h, metal_);
      if (rng_.chance(0.6)) addCylinder(f.center(), rng_.uniform(0.12, 0.2), h, h + rng_.uniform(0.18, 0.3), art_[1]);
      else addCylinder(f.center(), rng_.uniform(0.06, 0.1), h, h + 0.04, metal_);
    }
  }
}

/// Clutter: small things on the floor (boxes, books, shoes, bins, toys), often in the open where a
/// robot would meet them nearer than 1 m, and objects on every table-like top (tables, cabinets, beds).
void Builder::clutter() {
  reseed(kRealismClutter);
  const std::vector<SceneBox> tops = s_.boxes;  // before adding: only furniture tops get objects
  for (const SceneBox& b : tops) {
    const double z = b.box.max().z();
    const Eigen::Vector3d sz = b.box.sizes();
    if (z < 0.35 || z > 1.3 || sz.x() < 0.3 || sz.y() < 0.3) continue;
    if (!rng_.chance(0.6)) continue;
    const Box2 top(V2(b.box.min().x(), b.box.min().y()), V2(b.box.max().x(), b.box.max().y()));
    objectsOn(top, z, 4, 0.3);
  }
  const double area = lx_ * ly_;
  const int n = static_cast<int>(std::lround(area / 3.0 * rng_.uniform(0.5, 1.5)));
  for (int k = 0; k < n; ++k) {
    const bool cyl = rng_.chance(0.35);
    const double sx = cyl ? 0.0 : rng_.uniform(0.08, 0.45), sy = cyl ? 0.0 : rng_.uniform(0.08, 0.4);
    const double r = cyl ? rng_.uniform(0.05, 0.18) : 0.0;
    const double h = cyl ? rng_.uniform(0.1, 0.5) : rng_.uniform(0.03, 0.4);
    Box2 f;
    if (!placeFree(cyl ? 2 * r : sx, cyl ? 2 * r : sy, 0.03, 0.05, &f)) continue;
    if (cyl) addCylinder(f.center(), r, 0.0, h, smallMaterial());
    else addBox(f, 0.0, h, smallMaterial());
  }
}

}  // namespace scene_detail
}  // namespace pose_aware_depth
