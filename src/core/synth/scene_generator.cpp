// makeScene: the procedural room generator.
//
// Layout of a room (all axis-aligned, world z up, floor z = 0):
//  1. ceiling height and a main rectangle centred on the origin;
//  2. alcoves / doorway niches recessed into the walls (a doorway niche has a lintel above a door
//     height and a door panel on its back wall), and the wall segments that close the footprint;
//  3. furniture on the floor: tables with objects on them, chairs, beds, shelves with books, cabinets,
//     sofas, round tables, pillars, plants, lamps, bins (scene_furniture.cpp);
//  4. things on the walls: pictures, wall shelves, panels;
//  5. materials (procedural textures) and lights.
// Every draw comes from one SceneRng seeded by hash(dataset seed, scene id), in a fixed order, so a
// scene is a pure function of its arguments. This file holds the room itself (steps 1, 2, 4 and 5);
// the furniture is in scene_furniture.cpp, the realism options in scene_realism.cpp, and the Builder
// they share in scene_builder.h.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "scene_builder.h"
#include "scene_materials.h"
#include "scene_rng.h"

namespace pose_aware_depth {

namespace {

using scene_detail::Builder;
using scene_detail::SceneRng;
using scene_detail::V3;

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

}  // namespace

namespace scene_detail {

Side mainSide(int side, double lx, double ly) {
  switch (side) {
    case 0: return Side{0, -lx / 2, -ly / 2, ly / 2, +1};
    case 1: return Side{0, lx / 2, -ly / 2, ly / 2, -1};
    case 2: return Side{1, -ly / 2, -lx / 2, lx / 2, +1};
    default: return Side{1, ly / 2, -lx / 2, lx / 2, -1};
  }
}

Box3 boxFrom(const Box2& f, double z0, double z1) {
  return Box3(V3(f.min().x(), f.min().y(), z0), V3(f.max().x(), f.max().y(), z1));
}

Box2 againstWall(const Side& s, double a, double along, double depth, double gap) {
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

void Builder::build() {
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

int Builder::addMaterial(const Material& m) {
  s_.materials.push_back(m);
  return static_cast<int>(s_.materials.size()) - 1;
}

int Builder::addMaterial(scene_detail::MaterialRole role) {
  return addMaterial(scene_detail::drawMaterial(role, &rng_));
}

void Builder::makeRoomMaterials() {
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

void Builder::makeAlcovesAndWalls() {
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
void Builder::makeSkirting() {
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

// ---- things on the walls ---------------------------------------------------------------------

void Builder::makeWallItems() {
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

// ---- lights ------------------------------------------------------------------------------------

void Builder::makeLights() {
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

}  // namespace scene_detail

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
