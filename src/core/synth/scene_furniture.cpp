// The room generator's furniture (part 3 of the layout in scene_generator.cpp): footprints reserved
// with walking gaps, tables with chairs, beds, shelves with books, cabinets, sofas, round tables, pillars,
// plants, lamps, bins, a rug, and small objects on their tops.
#include <algorithm>
#include <cmath>
#include <vector>

#include "scene_builder.h"

namespace pose_aware_depth {
namespace scene_detail {

// ---- furniture -------------------------------------------------------------------------------

/// Reserves a footprint (with a walking gap to what is there); false when it does not fit.
bool Builder::reserve(const Box2& f, double gap) {
  if (f.min().x() < main_.min().x() - 1e-9 || f.max().x() > main_.max().x() + 1e-9 ||
      f.min().y() < main_.min().y() - 1e-9 || f.max().y() > main_.max().y() + 1e-9)
    return false;
  for (const Box2& o : footprints_)
    if (overlaps2(f, o, gap)) return false;
  // Keep the mouths of alcoves and doorways clear.
  for (const Alcove& al : alcoves_) {
    const Side sd = mainSide(al.side, lx_, ly_);
    const Box2 mouth = againstWall(sd, (al.a0 + al.a1) / 2, al.a1 - al.a0, 0.8);
    if (overlaps2(f, mouth, 0.0)) return false;
  }
  footprints_.push_back(f);
  occupied_area_ += f.sizes().prod();
  return true;
}

/// Scatters small objects (books, boxes, cups, vases) on a horizontal surface `top` at height z.
void Builder::objectsOn(const Box2& top, double z, int max_count, double max_height) {
  const int n = rng_.integer(0, max_count);
  std::vector<Box2> placed;
  for (int k = 0; k < n; ++k) {
    for (int attempt = 0; attempt < 5; ++attempt) {
      const bool cyl = rng_.chance(0.45);
      const double sx = cyl ? 0.0 : rng_.uniform(0.08, 0.35);
      const double sy = cyl ? 0.0 : rng_.uniform(0.08, 0.3);
      const double r = cyl ? rng_.uniform(0.03, 0.11) : 0.0;
      const double hx = cyl ? r : sx / 2, hy = cyl ? r : sy / 2;
      if (top.sizes().x() < 2 * hx + 0.04 || top.sizes().y() < 2 * hy + 0.04) continue;
      const V2 c(rng_.uniform(top.min().x() + hx + 0.02, top.max().x() - hx - 0.02),
                 rng_.uniform(top.min().y() + hy + 0.02, top.max().y() - hy - 0.02));
      const Box2 f(c - V2(hx, hy), c + V2(hx, hy));
      bool clash = false;
      for (const Box2& o : placed)
        if (overlaps2(f, o, 0.01)) clash = true;
      if (clash) continue;
      placed.push_back(f);
      const double h = rng_.uniform(0.04, max_height);
      if (cyl) addCylinder(c, r, z, z + h, smallMaterial());
      else addBox(f, z, z + h, smallMaterial());
      break;
    }
  }
}

/// A random position for a free-standing footprint of size (sx, sy) inside the main room.
Box2 Builder::freeFootprint(double sx, double sy, double wall_gap) {
  const double x0 = main_.min().x() + wall_gap + sx / 2, x1 = main_.max().x() - wall_gap - sx / 2;
  const double y0 = main_.min().y() + wall_gap + sy / 2, y1 = main_.max().y() - wall_gap - sy / 2;
  const V2 c(x1 > x0 ? rng_.uniform(x0, x1) : 0.0, y1 > y0 ? rng_.uniform(y0, y1) : 0.0);
  return Box2(c - V2(sx / 2, sy / 2), c + V2(sx / 2, sy / 2));
}

/// Picks a main wall and a position along it for a piece `along` wide; the side index is returned.
Box2 Builder::wallFootprint(double along, double depth, int* side_out, double gap) {
  const int side = rng_.integer(0, 3);
  const Side sd = mainSide(side, lx_, ly_);
  const double lo = sd.lo + along / 2 + 0.05, hi = sd.hi - along / 2 - 0.05;
  const double a = hi > lo ? rng_.uniform(lo, hi) : (sd.lo + sd.hi) / 2;
  *side_out = side;
  return againstWall(sd, a, along, depth, gap);
}

bool Builder::table(bool against_wall) {
  double sx = rng_.uniform(0.7, 1.8), sy = rng_.uniform(0.6, 1.0);
  if (rng_.chance(0.5)) std::swap(sx, sy);
  const double h = rng_.uniform(0.68, 0.78);
  int side = -1;
  const Box2 f = against_wall ? wallFootprint(std::max(sx, sy), std::min(sx, sy), &side)
                              : freeFootprint(sx, sy, 0.5);
  if (!reserve(f, 0.45)) return false;
  const int mat = rng_.chance(0.7) ? wood_ : painted_;
  const double top_t = rng_.uniform(0.03, 0.06);
  addBox(f, h - top_t, h, mat);
  const double leg = rng_.uniform(0.04, 0.07), inset = 0.03;
  for (int i = 0; i < 4; ++i) {
    const double x = (i & 1) ? f.max().x() - inset - leg : f.min().x() + inset;
    const double y = (i & 2) ? f.max().y() - inset - leg : f.min().y() + inset;
    addBox(Box2(V2(x, y), V2(x + leg, y + leg)), 0.0, h - top_t, rng_.chance(0.3) ? metal_ : mat);
  }
  objectsOn(f, h, 4, 0.35);
  // Chairs beside free-standing tables.
  if (!against_wall) {
    const int chairs = rng_.integer(0, 2);
    for (int k = 0; k < chairs; ++k) chairBeside(f);
  }
  return true;
}

void Builder::chairBeside(const Box2& table) {
  const double w = rng_.uniform(0.4, 0.5);
  const int where = rng_.integer(0, 3);
  const V2 c = table.center();
  V2 pos;
  switch (where) {
    case 0: pos = V2(table.min().x() - 0.1 - w / 2, c.y()); break;
    case 1: pos = V2(table.max().x() + 0.1 + w / 2, c.y()); break;
    case 2: pos = V2(c.x(), table.min().y() - 0.1 - w / 2); break;
    default: pos = V2(c.x(), table.max().y() + 0.1 + w / 2); break;
  }
  const Box2 f(pos - V2(w / 2, w / 2), pos + V2(w / 2, w / 2));
  // Chairs may stand close to their table: reserve against everything else with a small gap.
  if (!reserve(f, 0.05)) return;
  const double seat = rng_.uniform(0.42, 0.48);
  const int mat = rng_.chance(0.5) ? wood2_ : painted_;
  addBox(f, seat - 0.04, seat, mat);
  const double leg = 0.035;
  for (int i = 0; i < 4; ++i) {
    const double x = (i & 1) ? f.max().x() - leg : f.min().x();
    const double y = (i & 2) ? f.max().y() - leg : f.min().y();
    addBox(Box2(V2(x, y), V2(x + leg, y + leg)), 0.0, seat - 0.04, mat);
  }
  // Back rest on the side away from the table.
  Box2 back = f;
  const double t = 0.04;
  switch (where) {
    case 0: back = Box2(f.min(), V2(f.min().x() + t, f.max().y())); break;
    case 1: back = Box2(V2(f.max().x() - t, f.min().y()), f.max()); break;
    case 2: back = Box2(f.min(), V2(f.max().x(), f.min().y() + t)); break;
    default: back = Box2(V2(f.min().x(), f.max().y() - t), f.max()); break;
  }
  addBox(back, seat, seat + rng_.uniform(0.35, 0.5), mat);
}

bool Builder::bed() {
  const double length = rng_.uniform(1.9, 2.15), width = rng_.uniform(0.9, 1.8);
  int side = -1;
  const Box2 f = wallFootprint(width, length, &side);
  if (!reserve(f, 0.5)) return false;
  const double base = rng_.uniform(0.25, 0.4), mattress = rng_.uniform(0.15, 0.25);
  addBox(f, 0.0, base, wood_);
  addBox(f, base, base + mattress, fabric_);
  // Headboard against the wall, pillow near it.
  const Side sd = mainSide(side, lx_, ly_);
  const double a = sd.axis == 0 ? f.center().y() : f.center().x();
  addBox(againstWall(sd, a, width, 0.06), 0.0, base + mattress + rng_.uniform(0.3, 0.6), wood_);
  addBox(againstWall(sd, a, width * 0.8, 0.35, 0.1), base + mattress, base + mattress + 0.12, fabric2_);
  if (rng_.chance(0.6)) {  // bedside cabinet
    const double cw = rng_.uniform(0.35, 0.5);
    const double off = width / 2 + 0.05 + cw / 2;
    const Box2 c = againstWall(sd, a + (rng_.chance(0.5) ? off : -off), cw, 0.4);
    if (reserve(c, 0.02)) {
      const double ch = rng_.uniform(0.45, 0.6);
      addBox(c, 0.0, ch, painted_);
      objectsOn(c, ch, 2, 0.4);
    }
  }
  return true;
}

bool Builder::shelf() {
  const double w = rng_.uniform(0.6, 1.6), d = rng_.uniform(0.28, 0.42);
  const double h = std::min(rng_.uniform(1.2, 2.2), s_.ceiling_m - 0.1);
  int side = -1;
  const Box2 f = wallFootprint(w, d, &side);
  if (!reserve(f, 0.4)) return false;
  const Side sd = mainSide(side, lx_, ly_);
  const double a = sd.axis == 0 ? f.center().y() : f.center().x();
  const int mat = rng_.chance(0.6) ? wood_ : painted_;
  const double t = 0.025;
  addBox(againstWall(sd, a, w, t), 0.0, h, mat);                      // back
  addBox(againstWall(sd, a - w / 2 + t / 2, t, d), 0.0, h, mat);      // sides
  addBox(againstWall(sd, a + w / 2 - t / 2, t, d), 0.0, h, mat);
  const int boards = std::max(2, static_cast<int>(h / rng_.uniform(0.3, 0.45)));
  for (int i = 0; i <= boards; ++i) {
    const double z = i * (h - t) / boards;
    addBox(againstWall(sd, a, w - 2 * t, d - t, t), z, z + t, mat);
    if (i < boards) {  // books on this board
      const double gap = (h - t) / boards - t;
      double u = a - w / 2 + t + 0.01;
      while (u < a + w / 2 - t - 0.05 && rng_.chance(0.85)) {
        const double bw = rng_.uniform(0.1, 0.35);
        const double end = std::min(u + bw, a + w / 2 - t - 0.01);
        if (rng_.chance(0.75)) {
          const double bh = std::min(gap - 0.02, rng_.uniform(0.15, 0.3));
          if (bh > 0.03)
            addBox(againstWall(sd, (u + end) / 2, end - u, rng_.uniform(0.15, d - t - 0.02), t),
                   z + t, z + t + bh, smallMaterial());
        }
        u = end + rng_.uniform(0.0, 0.1);
      }
    }
  }
  return true;
}

bool Builder::cabinet() {
  const double w = rng_.uniform(0.6, 1.8), d = rng_.uniform(0.4, 0.6), h = rng_.uniform(0.5, 1.1);
  int side = -1;
  const Box2 f = wallFootprint(w, d, &side);
  if (!reserve(f, 0.4)) return false;
  const int mat = rng_.chance(0.5) ? wood2_ : painted_;
  addBox(f, 0.08, h, mat);
  // Plinth set back a little, so the cabinet does not read as one flat block.
  Box2 plinth = f;
  plinth.min() += V2(0.03, 0.03);
  plinth.max() -= V2(0.03, 0.03);
  addBox(plinth, 0.0, 0.08, metal_);
  objectsOn(f, h, 3, 0.45);
  return true;
}

bool Builder::sofa() {
  const double w = rng_.uniform(1.4, 2.4), d = rng_.uniform(0.8, 1.0);
  int side = -1;
  const Box2 f = wallFootprint(w, d, &side, rng_.uniform(0.0, 0.3));
  if (!reserve(f, 0.5)) return false;
  const Side sd = mainSide(side, lx_, ly_);
  const double a = sd.axis == 0 ? f.center().y() : f.center().x();
  const double gap = std::abs((sd.axis == 0 ? (sd.inward_sign > 0 ? f.min().x() : f.max().x())
                                            : (sd.inward_sign > 0 ? f.min().y() : f.max().y())) -
                              sd.coord);
  const double seat = rng_.uniform(0.38, 0.46), arm = 0.18;
  addBox(f, 0.0, seat, fabric_);
  addBox(againstWall(sd, a, w, 0.2, gap), seat, seat + rng_.uniform(0.35, 0.5), fabric_);
  addBox(againstWall(sd, a - w / 2 + arm / 2, arm, d, gap), seat, seat + 0.2, fabric_);
  addBox(againstWall(sd, a + w / 2 - arm / 2, arm, d, gap), seat, seat + 0.2, fabric_);
  if (rng_.chance(0.5))  // cushion
    addBox(againstWall(sd, a + rng_.uniform(-w / 4, w / 4), 0.45, 0.18, gap + 0.2), seat, seat + 0.4,
           fabric2_);
  return true;
}

bool Builder::roundTable() {
  const double r = rng_.uniform(0.3, 0.6);
  const Box2 f = freeFootprint(2 * r, 2 * r, 0.5);
  if (!reserve(f, 0.45)) return false;
  const double h = rng_.uniform(0.45, 0.76);
  const int mat = rng_.chance(0.6) ? wood_ : painted_;
  addCylinder(f.center(), r, h - 0.04, h, mat);
  addCylinder(f.center(), rng_.uniform(0.03, 0.06), 0.0, h - 0.04, metal_);
  addCylinder(f.center(), rng_.uniform(0.15, 0.25), 0.0, 0.03, metal_);
  const double q = r / std::sqrt(2.0);
  objectsOn(Box2(f.center() - V2(q, q), f.center() + V2(q, q)), h, 3, 0.3);
  return true;
}

bool Builder::pillar() {
  const bool round = rng_.chance(0.6);
  const double r = rng_.uniform(0.15, 0.35);
  const Box2 f = freeFootprint(2 * r, 2 * r, 0.8);
  if (!reserve(f, 0.6)) return false;
  if (round) addCylinder(f.center(), r, 0.0, s_.ceiling_m, wall_material_);
  else addBox(f, 0.0, s_.ceiling_m, wall_material_);
  return true;
}

bool Builder::plant() {
  const double r = rng_.uniform(0.12, 0.25);
  const bool by_wall = rng_.chance(0.6);
  int side = -1;
  const Box2 f = by_wall ? wallFootprint(2 * r, 2 * r, &side, 0.1) : freeFootprint(2 * r, 2 * r, 0.4);
  if (!reserve(f, 0.3)) return false;
  const double pot = rng_.uniform(0.25, 0.5);
  addCylinder(f.center(), r, 0.0, pot, smallMaterial());
  addCylinder(f.center(), r * rng_.uniform(1.0, 1.3), pot, pot + rng_.uniform(0.3, 0.9), fabric2_);
  return true;
}

bool Builder::lamp() {
  const bool by_wall = rng_.chance(0.7);
  int side = -1;
  const Box2 f = by_wall ? wallFootprint(0.4, 0.4, &side, 0.05) : freeFootprint(0.4, 0.4, 0.4);
  if (!reserve(f, 0.3)) return false;
  const double h = std::min(rng_.uniform(1.3, 1.8), s_.ceiling_m - 0.4);
  addCylinder(f.center(), 0.15, 0.0, 0.03, metal_);
  addCylinder(f.center(), 0.015, 0.03, h, metal_);
  addCylinder(f.center(), rng_.uniform(0.14, 0.2), h, h + rng_.uniform(0.2, 0.3), art_[0]);
  return true;
}

bool Builder::bin() {
  int side = -1;
  const double r = rng_.uniform(0.1, 0.18);
  const Box2 f = wallFootprint(2 * r, 2 * r, &side, 0.02);
  if (!reserve(f, 0.1)) return false;
  addCylinder(f.center(), r, 0.0, rng_.uniform(0.25, 0.45), smallMaterial());
  return true;
}

void Builder::rug() {
  // A thin box on the floor: texture contrast and a second floor level.
  const double sx = rng_.uniform(1.0, std::min(3.0, lx_ - 1.0)), sy = rng_.uniform(1.0, std::min(2.5, ly_ - 1.0));
  const Box2 f = freeFootprint(sx, sy, 0.3);
  addBox(f, 0.0, 0.012, fabric2_);
}

void Builder::makeFurniture() {
  const double area = lx_ * ly_;
  const double mean = s_.params.furniture_per_10m2 * area / 10.0;
  const int n = static_cast<int>(std::lround(mean * rng_.uniform(0.6, 1.4)));
  if (n > 0 && rng_.chance(0.5)) rug();
  for (int k = 0; k < n; ++k) {
    if (occupied_area_ > 0.4 * area) break;
    const double pick = rng_.uniform();
    // A few placement attempts per piece; each attempt draws a new size and position.
    for (int attempt = 0; attempt < 4; ++attempt) {
      bool placed;
      if (pick < 0.18) placed = table(false);
      else if (pick < 0.26) placed = table(true);
      else if (pick < 0.36) placed = bed();
      else if (pick < 0.50) placed = shelf();
      else if (pick < 0.62) placed = cabinet();
      else if (pick < 0.70) placed = sofa();
      else if (pick < 0.77) placed = roundTable();
      else if (pick < 0.81) placed = pillar();
      else if (pick < 0.89) placed = plant();
      else if (pick < 0.95) placed = lamp();
      else placed = bin();
      if (placed) break;
    }
  }
}

}  // namespace scene_detail
}  // namespace pose_aware_depth
