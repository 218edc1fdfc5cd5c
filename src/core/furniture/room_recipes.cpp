// What goes into each kind of room (furnisher.h): openings in the exterior walls, then per part the
// pieces that make it a living room, bedroom, kitchen, dining room, office or bathroom, then lamps,
// wall items, floor objects and the objects on every support. Optional pieces scale with
// FurnitureParams::density.
#include <algorithm>
#include <cmath>

#include "furnisher.h"

namespace pose_aware_depth {
namespace furniture_detail {
namespace {

constexpr double kRevealMid = 0.1;  ///< windows and doors sit in the middle of the 0.2 m reveal

/// A count drawn around base * density (its fractional part is a probability).
int optional(Furnisher* f, double base) {
  const double v = base * f->params().density;
  return static_cast<int>(std::floor(v + f->rng().uniform()));
}

Eigen::Vector2d frontOf(const PlacedPiece& p) {
  const Eigen::Vector3d v = p.worldFromLocal().linear() * Eigen::Vector3d(0.0, -1.0, 0.0);
  return Eigen::Vector2d(std::round(v.x()), std::round(v.y()));
}

const char* const kLiving = "Living room";
const char* const kBedroom = "Bedroom";
const char* const kKitchen = "Kitchen";
const char* const kBathroom = "Bathroom";
const char* const kOffice = "Office";
const char* const kLights = "Lights";

/// A table somewhere in the open part of the room, with chairs on its sides facing it.
int tableWithChairs(Furnisher* f, int part, double chair_probability) {
  const Eigen::AlignedBox2d& r = f->plan().parts[static_cast<std::size_t>(part)].rect;
  const double room_min = std::min(r.sizes().x(), r.sizes().y());
  const int table = f->pick(FurnitureRole::kTable, {kLiving}, [&](const CatalogueEntry& e) {
    return std::max(e.width_m, e.depth_m) < r.sizes().maxCoeff() - 1.6 && std::min(e.width_m, e.depth_m) < room_min - 1.6;
  });
  if (table < 0) return -1;
  const int q = f->rng().integer(0, 1);
  int t = -1;
  for (int tries = 0; tries < 12 && t < 0; ++tries) {
    const Eigen::AlignedBox3d b = f->boxAt(table, 0.0, 0.0, 0.0, q);
    const double sx = std::max(0.0, 0.5 * (r.sizes().x() - b.sizes().x()) - 0.8);
    const double sy = std::max(0.0, 0.5 * (r.sizes().y() - b.sizes().y()) - 0.8);
    t = f->place(table, r.center().x() + f->rng().uniform(-sx, sx), r.center().y() + f->rng().uniform(-sy, sy), 0.0, q);
  }
  if (t < 0) return -1;
  const int chair = f->pick(FurnitureRole::kChair, {kLiving, kKitchen});
  if (chair < 0 || !f->rng().chance(chair_probability)) return t;
  const PlacedPiece tp = f->room().pieces[static_cast<std::size_t>(t)];
  const Eigen::Vector3d c = tp.bounds.center();
  const Eigen::Vector3d half = 0.5 * tp.bounds.sizes();
  const CatalogueEntry& ce = f->entry(chair);
  const Eigen::Vector2d dirs[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (const Eigen::Vector2d& n : dirs) {
    const double side_len = 2.0 * (n.x() != 0.0 ? half.y() : half.x());
    const double out = n.x() != 0.0 ? half.x() : half.y();
    int count = static_cast<int>(std::floor(side_len / std::max(0.55, ce.width_m + 0.1)));
    if (side_len < 1.0) count = f->rng().chance(0.6) ? 1 : 0;
    for (int i = 0; i < count; ++i) {
      const double along = (i + 0.5) / count * side_len - 0.5 * side_len;
      const Eigen::Vector2d tangent(-n.y(), n.x());
      const Eigen::Vector2d p = Eigen::Vector2d(c.x(), c.y()) + n * (out + 0.5 * ce.depth_m + 0.03) + tangent * along;
      f->place(chair, p.x(), p.y(), 0.0, Furnisher::turnsFacing(-n));
    }
  }
  return t;
}

/// A desk against a wall and a chair in front of it facing the desk.
int deskWithChair(Furnisher* f, int part) {
  const int desk = f->pick(FurnitureRole::kTable, {kOffice}, [](const CatalogueEntry& e) { return e.depth_m <= 0.95; });
  const int d = f->placeAlongWalls(desk, part, 30);
  if (d < 0) return -1;
  const int chair = f->pick(FurnitureRole::kChair, {kOffice});
  if (chair < 0) return d;
  const PlacedPiece dp = f->room().pieces[static_cast<std::size_t>(d)];
  const Eigen::Vector2d n = frontOf(dp);
  const Eigen::Vector2d p = Eigen::Vector2d(dp.position.x(), dp.position.y()) +
                            n * (0.5 * f->entry(desk).depth_m + 0.5 * f->entry(chair).depth_m + 0.05);
  f->place(chair, p.x(), p.y(), 0.0, Furnisher::turnsFacing(-n));
  return d;
}

/// Pieces beside a piece against a wall (bedside tables beside a bed), flush with the same wall.
void besideAlongWall(Furnisher* f, int piece, int model, bool both_sides) {
  if (piece < 0 || model < 0) return;
  const PlacedPiece p = f->room().pieces[static_cast<std::size_t>(piece)];
  const Eigen::Vector2d n = frontOf(p);
  const Eigen::Vector2d t(-n.y(), n.x());
  const CatalogueEntry& pe = f->entry(p.model);
  const CatalogueEntry& me = f->entry(model);
  for (int side = 0; side < (both_sides ? 2 : 1); ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    const Eigen::Vector2d c = Eigen::Vector2d(p.position.x(), p.position.y()) + n * (0.5 * me.depth_m - 0.5 * pe.depth_m) +
                              t * s * (0.5 * pe.width_m + 0.5 * me.width_m + 0.03);
    f->place(model, c.x(), c.y(), 0.0, p.quarter_turns);
  }
}

/// Kitchen units side by side along one wall of the part, from one of its ends, and wall cabinets
/// above some of them.
void kitchenRun(Furnisher* f, int part) {
  const std::vector<int> walls = f->wallsOfPart(part);
  if (walls.empty()) return;
  int best = walls.front();
  for (int w : walls)
    if (f->plan().walls[w].hi - f->plan().walls[w].lo > f->plan().walls[best].hi - f->plan().walls[best].lo) best = w;
  std::vector<int> runs = {best};
  if (f->rng().chance(0.5) && walls.size() > 1) runs.push_back(walls[static_cast<std::size_t>(f->rng().integer(0, static_cast<int>(walls.size()) - 1))]);
  for (int wi : runs) {
    const WallSegment& w = f->plan().walls[static_cast<std::size_t>(wi)];
    const bool from_lo = f->rng().chance(0.5);
    double cursor = 0.02;
    for (int i = 0; i < 12 && cursor < w.hi - w.lo - 0.3; ++i) {
      const int unit = f->pick(FurnitureRole::kKitchenUnit, {kKitchen}, [](const CatalogueEntry& e) { return e.depth_m <= 0.8; });
      if (unit < 0) return;
      const double uw = f->entry(unit).width_m;
      const double along = from_lo ? w.lo + cursor + 0.5 * uw : w.hi - cursor - 0.5 * uw;
      const int p = f->placeAgainstWall(unit, w, along, 0.0);
      if (p < 0) {
        cursor += 0.35;  // an opening or a piece is in the way: skip past it
        continue;
      }
      cursor += uw + 0.005;
      if (f->entry(unit).height_m < 1.2 && f->rng().chance(0.5)) {
        const int cab = f->pick(FurnitureRole::kWallCabinet, {kKitchen},
                                [&](const CatalogueEntry& e) { return e.width_m <= uw + 0.05 && e.elevation_m >= 1.2; });
        if (cab >= 0) f->placeAgainstWall(cab, w, along, f->entry(cab).elevation_m);
      }
    }
  }
}

}  // namespace

void placeOpenings(Furnisher* f) {
  const Plan& plan = f->plan();
  FurnishedRoom& room = f->room();
  SceneRng& rng = f->rng();
  const double c = room.ceiling_m;
  auto opening_free = [&](int wall, double lo, double hi) {
    for (const WallOpening& o : room.openings)
      if (o.wall == wall && lo < o.hi + 0.3 && hi > o.lo - 0.3) return false;
    return true;
  };
  auto put = [&](int model, int wi, double along, double z) {
    const WallSegment& w = plan.walls[static_cast<std::size_t>(wi)];
    const CatalogueEntry& e = f->entry(model);
    const double half = 0.5 * e.width_m;
    if (along - half < w.lo + 0.25 || along + half > w.hi - 0.25 || !opening_free(wi, along - half, along + half))
      return false;
    // The model's wall section (its catalogue wall distance and thickness, or its middle) goes into
    // the middle of the reveal; its front faces the room.
    const double y_wall = (e.wall_thickness_m > 0.0 && e.wall_distance_m >= 0.0)
                              ? 0.5 * e.depth_m - (e.wall_distance_m + 0.5 * e.wall_thickness_m)
                              : 0.0;
    const Eigen::Vector2d n = wallInward(w);
    const Eigen::Vector2d p = wallPoint(w, along) - n * (kRevealMid - y_wall);
    PlacedPiece piece;
    piece.model = model;
    piece.position = Eigen::Vector3d(p.x(), p.y(), z);
    piece.quarter_turns = Furnisher::turnsFacing(n);
    piece.bounds = f->boxAt(model, p.x(), p.y(), z, piece.quarter_turns);
    room.pieces.push_back(piece);
    WallOpening o;
    o.wall = wi;
    o.lo = along - half;
    o.hi = along + half;
    o.z_lo = z;
    o.z_hi = z + e.height_m;
    o.piece = static_cast<int>(room.pieces.size()) - 1;
    room.openings.push_back(o);
    // Nothing stands in front of a door; nothing taller than the sill in front of a window.
    const double depth = z < 0.05 ? 1.0 : 0.6;
    const Eigen::Vector2d a = wallPoint(w, o.lo), b = wallPoint(w, o.hi) + n * depth;
    f->keepOut(Eigen::AlignedBox3d(Eigen::Vector3d(std::min(a.x(), b.x()), std::min(a.y(), b.y()), o.z_lo),
                                   Eigen::Vector3d(std::max(a.x(), b.x()), std::max(a.y(), b.y()), o.z_hi)));
    return true;
  };
  std::vector<int> exterior;
  for (std::size_t i = 0; i < plan.walls.size(); ++i)
    if (plan.exterior[i] && plan.walls[i].hi - plan.walls[i].lo >= 1.4) exterior.push_back(static_cast<int>(i));
  if (!exterior.empty() && rng.chance(0.5)) {
    const int wi = exterior[static_cast<std::size_t>(rng.integer(0, static_cast<int>(exterior.size()) - 1))];
    const WallSegment& w = plan.walls[static_cast<std::size_t>(wi)];
    const int door = f->pick(FurnitureRole::kDoor, {}, [&](const CatalogueEntry& e) {
      return e.height_m <= c - 0.1 && e.width_m <= w.hi - w.lo - 0.6;
    });
    if (door >= 0) {
      const double half = 0.5 * f->entry(door).width_m;
      put(door, wi, rng.uniform(w.lo + 0.3 + half, w.hi - 0.3 - half), 0.0);
    }
  }
  for (int wi : exterior) {
    const WallSegment& w = plan.walls[static_cast<std::size_t>(wi)];
    const int n = rng.integer(0, static_cast<int>(std::floor(f->params().max_windows_per_wall)));
    for (int k = 0; k < n; ++k) {
      const int win = f->pick(FurnitureRole::kWindow, {}, [&](const CatalogueEntry& e) {
        return e.elevation_m + e.height_m <= c - 0.05 && e.width_m <= w.hi - w.lo - 0.6 && e.height_m >= 0.5;
      });
      if (win < 0) break;
      const double half = 0.5 * f->entry(win).width_m;
      for (int t = 0; t < 4; ++t)
        if (put(win, wi, rng.uniform(w.lo + 0.3 + half, w.hi - 0.3 - half), f->entry(win).elevation_m)) break;
    }
  }
  // Both sides of every doorway stay clear.
  for (const Doorway& d : plan.doorways) {
    f->keepOut(Eigen::AlignedBox3d(Eigen::Vector3d(d.rect.min().x() - 0.9, d.rect.min().y() - 0.1, 0.0),
                                   Eigen::Vector3d(d.rect.max().x() + 0.9, d.rect.max().y() + 0.1, d.height_m)));
  }
}

void furnishPart(Furnisher* f, int part) {
  const RoomPart& rp = f->plan().parts[static_cast<std::size_t>(part)];
  SceneRng& rng = f->rng();
  const std::size_t first_piece = f->room().pieces.size();
  int table_for_lamp = -1;
  switch (rp.kind) {
    case RoomKind::kLiving: {
      const int sofa = f->placeAlongWalls(f->pick(FurnitureRole::kSofa, {kLiving}), part, 40);
      if (sofa >= 0) {
        const PlacedPiece sp = f->room().pieces[static_cast<std::size_t>(sofa)];
        const Eigen::Vector2d n = frontOf(sp);
        const int ct = f->pick(FurnitureRole::kCoffeeTable, {kLiving},
                               [&](const CatalogueEntry& e) { return e.width_m <= f->entry(sp.model).width_m; });
        if (ct >= 0) {
          const Eigen::Vector2d c = Eigen::Vector2d(sp.position.x(), sp.position.y()) +
                                    n * (0.5 * f->entry(sp.model).depth_m + rng.uniform(0.35, 0.5) + 0.5 * f->entry(ct).depth_m);
          const int t = f->place(ct, c.x(), c.y(), 0.0, sp.quarter_turns);
          if (t >= 0) {
            table_for_lamp = t;
            if (rng.chance(0.6)) f->place(f->pick(FurnitureRole::kRug), c.x(), c.y(), 0.0, sp.quarter_turns);
            const int arm = f->pick(FurnitureRole::kArmchair, {kLiving});
            for (int i = 0, n_arm = optional(f, 1.0); i < n_arm && arm >= 0; ++i) {
              const Eigen::Vector2d side = (i == 0 ? 1.0 : -1.0) * Eigen::Vector2d(-n.y(), n.x());
              const Eigen::Vector2d a = c + side * (0.5 * f->entry(ct).width_m + 0.35 + 0.5 * f->entry(arm).depth_m);
              f->place(arm, a.x(), a.y(), 0.0, Furnisher::turnsFacing(-side));
            }
          }
        }
        if (rng.chance(0.5 * f->params().density)) besideAlongWall(f, sofa, f->pick(FurnitureRole::kFloorLamp), false);
      }
      for (int i = 0, n = optional(f, 1.5); i < n; ++i)
        f->placeAlongWalls(f->pick(FurnitureRole::kStorage, {kLiving}), part, 20);
      for (int i = 0, n = optional(f, 0.6); i < n; ++i)
        f->placeAlongWalls(f->pick(FurnitureRole::kArmchair, {kLiving}), part, 15);
      break;
    }
    case RoomKind::kBedroom: {
      const int bed = f->placeAlongWalls(f->pick(FurnitureRole::kBed, {kBedroom}), part, 40);
      if (bed >= 0 && rng.chance(0.8))
        besideAlongWall(f, bed, f->pick(FurnitureRole::kStorage, {kBedroom}, [](const CatalogueEntry& e) {
          return e.height_m <= 0.75 && std::max(e.width_m, e.depth_m) <= 0.7;
        }), rng.chance(0.7));
      for (int i = 0, n = optional(f, 1.3); i < n; ++i)
        f->placeAlongWalls(f->pick(FurnitureRole::kStorage, {kBedroom}), part, 20);
      if (rng.chance(0.4)) f->placeOnFloor(f->pick(FurnitureRole::kRug), part, 10);
      if (rng.chance(0.3 * f->params().density)) deskWithChair(f, part);
      break;
    }
    case RoomKind::kKitchen:
      kitchenRun(f, part);
      if (rng.chance(0.6)) table_for_lamp = tableWithChairs(f, part, 0.9);
      break;
    case RoomKind::kDining:
      table_for_lamp = tableWithChairs(f, part, 1.0);
      for (int i = 0, n = optional(f, 1.0); i < n; ++i)
        f->placeAlongWalls(f->pick(FurnitureRole::kStorage, {kLiving}), part, 20);
      break;
    case RoomKind::kOffice:
      deskWithChair(f, part);
      if (rng.chance(0.4 * f->params().density)) deskWithChair(f, part);
      for (int i = 0, n = optional(f, 1.5); i < n; ++i)
        f->placeAlongWalls(f->pick(FurnitureRole::kStorage, {kOffice, kLiving}), part, 20);
      break;
    case RoomKind::kBathroom:
      for (int i = 0, n = 2 + optional(f, 1.5); i < n; ++i)
        f->placeAlongWalls(f->pick(FurnitureRole::kBathroomUnit, {kBathroom}), part, 25);
      break;
  }
  // Everywhere: plants, floor objects, a ceiling lamp, wall items, then objects on every support.
  for (int i = 0, n = optional(f, rp.kind == RoomKind::kBathroom ? 0.3 : 1.2); i < n; ++i)
    f->placeAlongWalls(f->pick(FurnitureRole::kPlant), part, 15);
  for (int i = 0, n = optional(f, rp.kind == RoomKind::kBathroom ? 0.3 : 1.0); i < n; ++i) {
    const int m = f->pick(FurnitureRole::kFloorObject);
    if (f->placeAlongWalls(m, part, 10) < 0) f->placeOnFloor(m, part, 10);
  }
  if (rng.chance(0.6)) {
    const Eigen::Vector2d c = table_for_lamp >= 0
                                  ? Eigen::Vector2d(f->room().pieces[static_cast<std::size_t>(table_for_lamp)].position.head<2>())
                                  : Eigen::Vector2d(rp.rect.center());
    const int lamp = f->pick(FurnitureRole::kCeilingLamp, {}, [&](const CatalogueEntry& e) {
      return f->room().ceiling_m - e.height_m >= 1.95;
    });
    if (lamp >= 0) f->place(lamp, c.x(), c.y(), f->room().ceiling_m - f->entry(lamp).height_m - 0.011, rng.integer(0, 3));
  }
  const char* wall_pref = rp.kind == RoomKind::kBathroom ? kBathroom : kLights;
  for (int i = 0, n = optional(f, 2.0); i < n; ++i) {
    const int m = f->pick(FurnitureRole::kWallItem, {wall_pref, "Miscellaneous"}, [&](const CatalogueEntry& e) {
      return e.elevation_m + e.height_m <= f->room().ceiling_m - 0.05;
    });
    if (m >= 0) f->placeAlongWalls(m, part, 10, f->entry(m).elevation_m);
  }
  const char* small_pref = rp.kind == RoomKind::kKitchen || rp.kind == RoomKind::kDining ? kKitchen
                           : rp.kind == RoomKind::kBathroom                              ? kBathroom
                           : rp.kind == RoomKind::kOffice                                ? kOffice
                           : rp.kind == RoomKind::kBedroom                               ? kBedroom
                                                                                         : kLiving;
  const std::size_t last_piece = f->room().pieces.size();
  for (std::size_t i = first_piece; i < last_piece; ++i) {
    const PlacedPiece& p = f->room().pieces[i];
    if (p.support >= 0 || f->lib().models[static_cast<std::size_t>(p.model)].support_top_m <= 0.0) continue;
    f->placeOnSupport(static_cast<int>(i), optional(f, 1.6), {small_pref, kLights});
  }
}

}  // namespace furniture_detail
}  // namespace pose_aware_depth
