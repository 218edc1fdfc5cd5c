// makeScene: the procedural room generator.
//
// Layout of a room (all axis-aligned, world z up, floor z = 0):
//  1. ceiling height and a main rectangle centred on the origin;
//  2. alcoves / doorway niches recessed into the walls (a doorway niche has a lintel above a door
//     height and a door panel on its back wall), and the wall segments that close the footprint;
//  3. furniture on the floor: tables with objects on them, chairs, beds, shelves with books, cabinets,
//     sofas, round tables, pillars, plants, lamps, bins (furniture.cpp-style builders below);
//  4. things on the walls: pictures, wall shelves, panels;
//  5. materials (procedural textures) and lights.
// Every draw comes from one SceneRng seeded by hash(dataset seed, scene id), in a fixed order, so a
// scene is a pure function of its arguments.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "scene_materials.h"
#include "scene_rng.h"

namespace pose_aware_depth {

namespace {

using scene_detail::SceneRng;
using Box2 = Eigen::AlignedBox2d;
using Box3 = Eigen::AlignedBox3d;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;

void validateParams(const SceneParams& p, int scene_id) {
  std::ostringstream s;
  if (scene_id < 0) {
    s << "scene_id " << scene_id << " must be >= 0";
  } else if (!(p.min_ceiling_m > 0.0) || !(p.max_ceiling_m >= p.min_ceiling_m) ||
             !std::isfinite(p.max_ceiling_m)) {
    s << "ceiling range [" << p.min_ceiling_m << ", " << p.max_ceiling_m
      << "] m must satisfy 0 < min <= max (finite)";
  } else if (!(p.empty_room_ceiling_m > 0.0) || !std::isfinite(p.empty_room_ceiling_m)) {
    s << "empty_room_ceiling_m " << p.empty_room_ceiling_m << " must be finite and > 0";
  } else if (!(p.min_room_side_m >= 2.0) || !(p.max_room_side_m >= p.min_room_side_m) ||
             !std::isfinite(p.max_room_side_m)) {
    s << "room side range [" << p.min_room_side_m << ", " << p.max_room_side_m
      << "] m must satisfy 2 <= min <= max (finite)";
  } else if (p.max_alcoves < 0 || p.max_wall_items < 0 || !(p.furniture_per_10m2 >= 0.0) ||
             !std::isfinite(p.furniture_per_10m2)) {
    s << "max_alcoves, max_wall_items and furniture_per_10m2 must be >= 0";
  } else if (p.realism < 0 || (p.realism & ~kRealismAllScene) != 0) {
    s << "realism " << p.realism << " must be a combination of the SceneRealism bits (0.." << kRealismAllScene << ")";
  }
  if (!s.str().empty()) throw InputError("scene parameters: " + s.str());
}

/// One of the four walls of the main rectangle: 0: x = -lx/2, 1: x = +lx/2, 2: y = -ly/2, 3: y = +ly/2.
struct Side {
  int axis;         ///< the wall is at coordinate `coord` along this axis
  double coord;
  double lo, hi;    ///< extent along the other horizontal axis
  int inward_sign;  ///< room side along `axis`
};

Side mainSide(int side, double lx, double ly) {
  switch (side) {
    case 0: return Side{0, -lx / 2, -ly / 2, ly / 2, +1};
    case 1: return Side{0, lx / 2, -ly / 2, ly / 2, -1};
    case 2: return Side{1, -ly / 2, -lx / 2, lx / 2, +1};
    default: return Side{1, ly / 2, -lx / 2, lx / 2, -1};
  }
}

/// A 3D box from a footprint rectangle and a z range.
Box3 boxFrom(const Box2& f, double z0, double z1) {
  return Box3(V3(f.min().x(), f.min().y(), z0), V3(f.max().x(), f.max().y(), z1));
}

/// Footprint of a piece standing against wall `s`: `along` centred at position a along the wall,
/// `depth` into the room, starting `gap` from the wall.
Box2 againstWall(const Side& s, double a, double along, double depth, double gap = 0.0) {
  const double c0 = s.coord + s.inward_sign * gap;
  const double c1 = s.coord + s.inward_sign * (gap + depth);
  const double lo = std::min(c0, c1), hi = std::max(c0, c1);
  if (s.axis == 0) return Box2(V2(lo, a - along / 2), V2(hi, a + along / 2));
  return Box2(V2(a - along / 2, lo), V2(a + along / 2, hi));
}

bool overlaps2(const Box2& a, const Box2& b, double gap) {
  for (int i = 0; i < 2; ++i) {
    if (a.max()[i] + gap <= b.min()[i] || b.max()[i] + gap <= a.min()[i]) return false;
  }
  return true;
}

bool overlaps3(const Box3& a, const Box3& b) {
  for (int i = 0; i < 3; ++i) {
    if (a.max()[i] <= b.min()[i] || b.max()[i] <= a.min()[i]) return false;
  }
  return true;
}

class Builder {
 public:
  Builder(Scene* scene, SceneRng* rng) : s_(*scene), rng_(*rng) {}

  void build() {
    const SceneParams& p = s_.params;
    s_.ceiling_m = rng_.uniform(p.min_ceiling_m, p.max_ceiling_m);
    lx_ = rng_.uniform(p.min_room_side_m, p.max_room_side_m);
    ly_ = rng_.uniform(p.min_room_side_m, p.max_room_side_m);
    main_ = Box2(V2(-lx_ / 2, -ly_ / 2), V2(lx_ / 2, ly_ / 2));
    s_.floor_rects.push_back(main_);

    makeRoomMaterials();
    makeAlcovesAndWalls();
    makeSkirting();
    makeFurniture();
    makeWallItems();
    makeLights();
    // Realism options come last, each from a stream of its own, so the base room above is the same
    // with them on or off and one option never shifts another's draws.
    const int bits = s_.params.realism;
    if (bits & kRealismMaterials) realisticMaterials();
    if (bits & kRealismExposure) {
      reseed(kRealismExposure);
      s_.exposure = static_cast<float>(std::exp(rng_.uniform(std::log(0.6), std::log(1.6))));
    }
    if (bits & kRealismThin) thinStructures();
    if (bits & kRealismClutter) clutter();
  }

 private:
  struct Alcove {
    int side;
    double a0, a1;  ///< extent along the wall
    double depth;
    bool doorway;
  };

  int addMaterial(const Material& m) {
    s_.materials.push_back(m);
    return static_cast<int>(s_.materials.size()) - 1;
  }
  int addMaterial(scene_detail::MaterialRole role) {
    return addMaterial(scene_detail::drawMaterial(role, &rng_));
  }

  void makeRoomMaterials() {
    using scene_detail::MaterialRole;
    s_.floor_material = addMaterial(MaterialRole::kFloor);
    s_.ceiling_material = addMaterial(MaterialRole::kCeiling);
    wall_material_ = addMaterial(MaterialRole::kWall);
    accent_side_ = rng_.chance(0.5) ? rng_.integer(0, 3) : -1;
    accent_material_ = addMaterial(MaterialRole::kAccentWall);
    wood_ = addMaterial(MaterialRole::kWood);
    wood2_ = addMaterial(MaterialRole::kWood);
    fabric_ = addMaterial(MaterialRole::kFabric);
    fabric2_ = addMaterial(MaterialRole::kFabric);
    painted_ = addMaterial(MaterialRole::kPainted);
    metal_ = addMaterial(MaterialRole::kMetal);
    for (int i = 0; i < 5; ++i) small_.push_back(addMaterial(MaterialRole::kObject));
    for (int i = 0; i < 3; ++i) art_.push_back(addMaterial(MaterialRole::kArt));
    door_ = addMaterial(MaterialRole::kWood);
  }

  int sideWallMaterial(int side) const { return side == accent_side_ ? accent_material_ : wall_material_; }

  void makeAlcovesAndWalls() {
    const int n = rng_.integer(0, s_.params.max_alcoves);
    for (int k = 0; k < n; ++k) {
      for (int attempt = 0; attempt < 8; ++attempt) {
        Alcove al;
        al.side = rng_.integer(0, 3);
        const Side sd = mainSide(al.side, lx_, ly_);
        const double len = sd.hi - sd.lo;
        al.doorway = rng_.chance(0.5);
        const double max_w = std::min(al.doorway ? 1.4 : 2.6, len - 1.2);
        if (max_w < 0.9) continue;
        const double w = rng_.uniform(0.9, max_w);
        const double c = rng_.uniform(sd.lo + 0.6 + w / 2, sd.hi - 0.6 - w / 2);
        al.a0 = c - w / 2;
        al.a1 = c + w / 2;
        al.depth = al.doorway ? rng_.uniform(0.8, 2.0) : rng_.uniform(0.4, 1.3);
        bool clash = false;
        for (const Alcove& o : alcoves_) {
          if (o.side == al.side && al.a0 < o.a1 + 0.4 && o.a0 < al.a1 + 0.4) clash = true;
        }
        if (clash) continue;
        alcoves_.push_back(al);
        break;
      }
    }
    // Main walls, split around the alcove openings.
    for (int side = 0; side < 4; ++side) {
      const Side sd = mainSide(side, lx_, ly_);
      std::vector<std::pair<double, double>> gaps;
      for (const Alcove& al : alcoves_)
        if (al.side == side) gaps.emplace_back(al.a0, al.a1);
      std::sort(gaps.begin(), gaps.end());
      double from = sd.lo;
      for (const auto& g : gaps) {
        s_.walls.push_back(WallSegment{sd.axis, sd.coord, from, g.first, sd.inward_sign,
                                       sideWallMaterial(side)});
        from = g.second;
      }
      s_.walls.push_back(
          WallSegment{sd.axis, sd.coord, from, sd.hi, sd.inward_sign, sideWallMaterial(side)});
    }
    // Each alcove: its floor rectangle, two side walls, a back wall; doorways get a lintel and a door.
    for (const Alcove& al : alcoves_) {
      const Side sd = mainSide(al.side, lx_, ly_);
      const int out = -sd.inward_sign;  // direction away from the main room
      const double back = sd.coord + out * al.depth;
      const int b = 1 - sd.axis;
      const double c0 = std::min(sd.coord, back), c1 = std::max(sd.coord, back);
      Box2 rect;
      if (sd.axis == 0) rect = Box2(V2(c0, al.a0), V2(c1, al.a1));
      else rect = Box2(V2(al.a0, c0), V2(al.a1, c1));
      s_.floor_rects.push_back(rect);
      const int mat = al.doorway ? wall_material_ : sideWallMaterial(al.side);
      s_.walls.push_back(WallSegment{b, al.a0, c0, c1, +1, mat});
      s_.walls.push_back(WallSegment{b, al.a1, c0, c1, -1, mat});
      s_.walls.push_back(WallSegment{sd.axis, back, al.a0, al.a1, sd.inward_sign, mat});
      if (al.doorway) {
        const double door_h = std::min(rng_.uniform(2.0, 2.2), s_.ceiling_m - 0.15);
        const double thick = 0.15;
        const double l0 = std::min(sd.coord, sd.coord + out * thick);
        const double l1 = std::max(sd.coord, sd.coord + out * thick);
        Box2 lintel = sd.axis == 0 ? Box2(V2(l0, al.a0), V2(l1, al.a1)) : Box2(V2(al.a0, l0), V2(al.a1, l1));
        s_.boxes.push_back(SceneBox{boxFrom(lintel, door_h, s_.ceiling_m), wall_material_});
        // Door leaf: a thin panel standing on the back wall.
        const double dw = std::min(0.9, al.a1 - al.a0 - 0.1);
        const double mid = (al.a0 + al.a1) / 2;
        const Side back_side{sd.axis, back, al.a0, al.a1, sd.inward_sign};
        const Box2 leaf = againstWall(back_side, mid, dw, 0.04);
        s_.boxes.push_back(SceneBox{boxFrom(leaf, 0.0, std::min(door_h - 0.02, 2.05)), door_});
      }
    }
  }

  /// Skirting boards along every wall piece: a thin dark strip at the floor line, a common real cue.
  void makeSkirting() {
    if (!rng_.chance(0.7)) return;
    const int mat = rng_.chance(0.5) ? wood2_ : painted_;
    const double h = rng_.uniform(0.05, 0.12), t = 0.012;
    for (const WallSegment& w : std::vector<WallSegment>(s_.walls)) {
      if (w.hi - w.lo < 1e-6) continue;
      const double c0 = w.coord, c1 = w.coord + w.inward_sign * t;
      const double lo = std::min(c0, c1), hi = std::max(c0, c1);
      const Box2 f = w.axis == 0 ? Box2(V2(lo, w.lo), V2(hi, w.hi)) : Box2(V2(w.lo, lo), V2(w.hi, hi));
      addBox(f, 0.0, h, mat);
    }
  }

  // ---- furniture -------------------------------------------------------------------------------

  /// Reserves a footprint (with a walking gap to what is there); false when it does not fit.
  bool reserve(const Box2& f, double gap) {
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

  void addBox(const Box2& f, double z0, double z1, int mat) { s_.boxes.push_back(SceneBox{boxFrom(f, z0, z1), mat}); }
  void addBox(const Box3& b, int mat) { s_.boxes.push_back(SceneBox{b, mat}); }
  void addCylinder(const V2& c, double r, double z0, double z1, int mat) {
    s_.cylinders.push_back(SceneCylinder{c, r, z0, z1, mat});
  }
  int smallMaterial() { return small_[rng_.integer(0, static_cast<int>(small_.size()) - 1)]; }

  /// Scatters small objects (books, boxes, cups, vases) on a horizontal surface `top` at height z.
  void objectsOn(const Box2& top, double z, int max_count, double max_height) {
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
  Box2 freeFootprint(double sx, double sy, double wall_gap) {
    const double x0 = main_.min().x() + wall_gap + sx / 2, x1 = main_.max().x() - wall_gap - sx / 2;
    const double y0 = main_.min().y() + wall_gap + sy / 2, y1 = main_.max().y() - wall_gap - sy / 2;
    const V2 c(x1 > x0 ? rng_.uniform(x0, x1) : 0.0, y1 > y0 ? rng_.uniform(y0, y1) : 0.0);
    return Box2(c - V2(sx / 2, sy / 2), c + V2(sx / 2, sy / 2));
  }

  /// Picks a main wall and a position along it for a piece `along` wide; the side index is returned.
  Box2 wallFootprint(double along, double depth, int* side_out, double gap = 0.0) {
    const int side = rng_.integer(0, 3);
    const Side sd = mainSide(side, lx_, ly_);
    const double lo = sd.lo + along / 2 + 0.05, hi = sd.hi - along / 2 - 0.05;
    const double a = hi > lo ? rng_.uniform(lo, hi) : (sd.lo + sd.hi) / 2;
    *side_out = side;
    return againstWall(sd, a, along, depth, gap);
  }

  bool table(bool against_wall) {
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

  void chairBeside(const Box2& table) {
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

  bool bed() {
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

  bool shelf() {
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

  bool cabinet() {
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

  bool sofa() {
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

  bool roundTable() {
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

  bool pillar() {
    const bool round = rng_.chance(0.6);
    const double r = rng_.uniform(0.15, 0.35);
    const Box2 f = freeFootprint(2 * r, 2 * r, 0.8);
    if (!reserve(f, 0.6)) return false;
    if (round) addCylinder(f.center(), r, 0.0, s_.ceiling_m, wall_material_);
    else addBox(f, 0.0, s_.ceiling_m, wall_material_);
    return true;
  }

  bool plant() {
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

  bool lamp() {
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

  bool bin() {
    int side = -1;
    const double r = rng_.uniform(0.1, 0.18);
    const Box2 f = wallFootprint(2 * r, 2 * r, &side, 0.02);
    if (!reserve(f, 0.1)) return false;
    addCylinder(f.center(), r, 0.0, rng_.uniform(0.25, 0.45), smallMaterial());
    return true;
  }

  void rug() {
    // A thin box on the floor: texture contrast and a second floor level.
    const double sx = rng_.uniform(1.0, std::min(3.0, lx_ - 1.0)), sy = rng_.uniform(1.0, std::min(2.5, ly_ - 1.0));
    const Box2 f = freeFootprint(sx, sy, 0.3);
    addBox(f, 0.0, 0.012, fabric2_);
  }

  void makeFurniture() {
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

  // ---- things on the walls ---------------------------------------------------------------------

  void makeWallItems() {
    const int n = rng_.integer(0, s_.params.max_wall_items);
    std::vector<Box3> items;
    for (int k = 0; k < n; ++k) {
      for (int attempt = 0; attempt < 6; ++attempt) {
        const int side = rng_.integer(0, 3);
        const Side sd = mainSide(side, lx_, ly_);
        const double kind = rng_.uniform();
        double w, h, depth, z0;
        int mat;
        bool shelf = false;
        if (kind < 0.55) {  // picture
          w = rng_.uniform(0.3, 1.3);
          h = rng_.uniform(0.25, 0.9);
          depth = rng_.uniform(0.02, 0.05);
          z0 = rng_.uniform(1.0, 1.7);
          mat = art_[rng_.integer(0, static_cast<int>(art_.size()) - 1)];
        } else if (kind < 0.8) {  // wall shelf
          w = rng_.uniform(0.5, 1.4);
          h = 0.03;
          depth = rng_.uniform(0.18, 0.3);
          z0 = rng_.uniform(1.1, 1.8);
          mat = rng_.chance(0.5) ? wood_ : painted_;
          shelf = true;
        } else {  // flat panel (screen, board)
          w = rng_.uniform(0.8, 1.6);
          h = w * rng_.uniform(0.5, 0.65);
          depth = 0.06;
          z0 = rng_.uniform(0.9, 1.4);
          mat = rng_.chance(0.5) ? metal_ : art_[0];
        }
        if (z0 + h > s_.ceiling_m - 0.1) continue;
        const double lo = sd.lo + w / 2 + 0.1, hi = sd.hi - w / 2 - 0.1;
        if (hi <= lo) continue;
        const double a = rng_.uniform(lo, hi);
        const Box3 b = boxFrom(againstWall(sd, a, w, depth), z0, z0 + h);
        bool clash = false;
        // Not over an alcove opening (it would hang in the air), not into furniture or other items.
        for (const Alcove& al : alcoves_) {
          if (al.side == side && a + w / 2 > al.a0 - 0.05 && a - w / 2 < al.a1 + 0.05) clash = true;
        }
        Box3 keep_out = b;
        keep_out.max().z() += shelf ? 0.35 : 0.0;  // room for the objects on a shelf
        for (const SceneBox& o : s_.boxes)
          if (overlaps3(keep_out, o.box)) clash = true;
        for (const SceneCylinder& c : s_.cylinders) {
          const Box3 cb(V3(c.centre.x() - c.radius, c.centre.y() - c.radius, c.z_min),
                        V3(c.centre.x() + c.radius, c.centre.y() + c.radius, c.z_max));
          if (overlaps3(keep_out, cb)) clash = true;
        }
        for (const Box3& o : items)
          if (overlaps3(keep_out, o)) clash = true;
        if (clash) continue;
        items.push_back(keep_out);
        addBox(b, mat);
        if (shelf) {
          const Box2 top(V2(b.min().x(), b.min().y()), V2(b.max().x(), b.max().y()));
          objectsOn(top, b.max().z(), 3, 0.3);
        }
        break;
      }
    }
  }

  // ---- realism options (SceneParams::realism) ----------------------------------------------------

  void reseed(int bit) {
    rng_ = SceneRng(scene_detail::hashKey(s_.dataset_seed, static_cast<std::uint64_t>(s_.scene_id), 0x2EA115ull,
                                          static_cast<std::uint64_t>(bit)));
  }

  /// Woven fabrics, speckled stone floors, low-frequency variation on painted walls and ceilings,
  /// specular highlights on glazed tiles, varnished wood, metal and some objects.
  void realisticMaterials() {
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
  bool placeFree(double sx, double sy, double wall_gap, double gap, Box2* f) {
    for (int attempt = 0; attempt < 12; ++attempt) {
      *f = freeFootprint(sx, sy, wall_gap);
      if (reserve(*f, gap)) return true;
    }
    return false;
  }

  /// Chairs and stools on thin legs (1.5-4 cm), floor lamps and coat stands on 1-2 cm poles.
  void thinStructures() {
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
  void clutter() {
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

  // ---- lights ------------------------------------------------------------------------------------

  void makeLights() {
    const int n = rng_.integer(1, 3);
    const double area = lx_ * ly_;
    // Warm or cool white; total power grows with the room so big rooms are not dim.
    const double warm = rng_.uniform(-1.0, 1.0);
    const Eigen::Vector3f tint(static_cast<float>(1.0 + 0.08 * warm), 1.0f,
                               static_cast<float>(1.0 - 0.1 * warm));
    for (int k = 0; k < n; ++k) {
      PointLight l;
      l.position = V3(rng_.uniform(-0.35, 0.35) * lx_, rng_.uniform(-0.35, 0.35) * ly_,
                      s_.ceiling_m - rng_.uniform(0.2, 0.6));
      const double power = rng_.uniform(0.7, 1.1) * std::sqrt(area / 20.0) * 1.4 / n;
      l.intensity = tint * static_cast<float>(power);
      l.falloff_m = rng_.uniform(2.5, 4.0);
      s_.lights.push_back(l);
    }
    s_.ambient = Eigen::Vector3f::Constant(static_cast<float>(rng_.uniform(0.18, 0.32)));
  }

  Scene& s_;
  SceneRng& rng_;
  double lx_ = 0, ly_ = 0;
  Box2 main_;
  std::vector<Alcove> alcoves_;
  std::vector<Box2> footprints_;
  double occupied_area_ = 0.0;
  int wall_material_ = 0, accent_material_ = 0, accent_side_ = -1;
  int wood_ = 0, wood2_ = 0, fabric_ = 0, fabric2_ = 0, painted_ = 0, metal_ = 0, door_ = 0;
  std::vector<int> small_, art_;
};

}  // namespace

Scene makeScene(std::uint64_t dataset_seed, int scene_id, const SceneParams& params) {
  validateParams(params, scene_id);
  Scene scene;
  scene.dataset_seed = dataset_seed;
  scene.scene_id = scene_id;
  scene.params = params;
  scene.empty_room = params.empty_room;
  SceneRng rng(scene_detail::hashKey(dataset_seed, static_cast<std::uint64_t>(scene_id), 0x5CE4Eull));
  if (scene.empty_room) {
    using scene_detail::MaterialRole;
    scene.ceiling_m = params.empty_room_ceiling_m;
    scene.materials.push_back(scene_detail::drawMaterial(MaterialRole::kFloor, &rng));
    scene.materials.push_back(scene_detail::drawMaterial(MaterialRole::kCeiling, &rng));
    scene.floor_material = 0;
    scene.ceiling_material = 1;
    PointLight l;
    l.position = V3(0.0, 0.0, scene.ceiling_m - 0.3);
    l.falloff_m = 4.0;
    scene.lights.push_back(l);
    return scene;
  }
  Builder(&scene, &rng).build();
  return scene;
}

}  // namespace pose_aware_depth
