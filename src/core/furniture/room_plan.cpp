// Floor plans and the room shell (room_plan.h).
#include "room_plan.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "../synth/scene_materials.h"

namespace pose_aware_depth {
namespace furniture_detail {

namespace {

constexpr double kPartition = 0.12;  ///< partition wall thickness between two rooms, m
constexpr double kReveal = 0.2;      ///< depth of window and door reveals (the outer wall's thickness), m

bool insideAny(const std::vector<Eigen::AlignedBox2d>& rects, double x, double y) {
  for (const auto& r : rects)
    if (x > r.min().x() && x < r.max().x() && y > r.min().y() && y < r.max().y()) return true;
  return false;
}

RoomKind drawKind(SceneRng* rng, double area) {
  const double u = rng->uniform();
  if (area < 14.0 && u < 0.4) return RoomKind::kBathroom;
  if (u < 0.3) return RoomKind::kLiving;
  if (u < 0.5) return RoomKind::kBedroom;
  if (u < 0.68) return RoomKind::kKitchen;
  if (u < 0.84) return RoomKind::kDining;
  return RoomKind::kOffice;
}

/// Adds the quad of a rectangle on the plane of wall w: along in [a0, a1], z in [z0, z1], facing
/// the wall's interior side, or the opposite side when `flip`.
void wallQuad(const WallSegment& w, double a0, double a1, double z0, double z1, int material, bool outside,
              double offset, std::vector<ShellQuad>* out) {
  if (!(a1 - a0 > 1e-9) || !(z1 - z0 > 1e-9)) return;
  const Eigen::Vector2d n = wallInward(w);
  // Along-axis direction d with d x z = n: for n = +x, d = +y (y x z = x).
  const Eigen::Vector2d d(-n.y(), n.x());
  const bool forward = (w.axis == 0 ? d.y() : d.x()) > 0.0;
  ShellQuad q;
  const double start = forward ? a0 : a1;
  const Eigen::Vector2d p = wallPoint(w, start) - offset * n;
  q.corner = Eigen::Vector3d(p.x(), p.y(), z0);
  q.edge_s = Eigen::Vector3d(d.x(), d.y(), 0.0) * (a1 - a0);
  q.edge_t = Eigen::Vector3d(0.0, 0.0, z1 - z0);
  q.material = material;
  q.outside = outside;
  out->push_back(q);
}

/// The rectangle [x0, x1] x [y0, y1] at height z, facing up or down.
void horizontalQuad(double x0, double x1, double y0, double y1, double z, bool up, int material,
                    std::vector<ShellQuad>* out) {
  ShellQuad q;
  q.corner = Eigen::Vector3d(x0, up ? y0 : y1, z);
  q.edge_s = Eigen::Vector3d(x1 - x0, 0.0, 0.0);
  q.edge_t = Eigen::Vector3d(0.0, up ? y1 - y0 : y0 - y1, 0.0);
  q.material = material;
  out->push_back(q);
}

}  // namespace

Eigen::Vector2d wallInward(const WallSegment& w) {
  return w.axis == 0 ? Eigen::Vector2d(w.inward_sign, 0.0) : Eigen::Vector2d(0.0, w.inward_sign);
}

Eigen::Vector2d wallPoint(const WallSegment& w, double along) {
  return w.axis == 0 ? Eigen::Vector2d(w.coord, along) : Eigen::Vector2d(along, w.coord);
}

std::vector<WallSegment> footprintWalls(const std::vector<Eigen::AlignedBox2d>& rects) {
  std::vector<double> xs, ys;
  for (const auto& r : rects) {
    xs.push_back(r.min().x());
    xs.push_back(r.max().x());
    ys.push_back(r.min().y());
    ys.push_back(r.max().y());
  }
  auto unique = [](std::vector<double>* v) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  };
  unique(&xs);
  unique(&ys);
  std::vector<WallSegment> out;
  if (xs.size() < 2 || ys.size() < 2) return out;
  const std::size_t nx = xs.size() - 1, ny = ys.size() - 1;
  std::vector<char> in(nx * ny);
  for (std::size_t i = 0; i < nx; ++i)
    for (std::size_t j = 0; j < ny; ++j)
      in[i * ny + j] = insideAny(rects, 0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1]));
  auto cell = [&](long i, long j) -> int {
    if (i < 0 || j < 0 || i >= static_cast<long>(nx) || j >= static_cast<long>(ny)) return 0;
    return in[static_cast<std::size_t>(i) * ny + static_cast<std::size_t>(j)];
  };
  // Walls along `axis` = const at every grid line of that axis: runs of cell borders with the inside
  // on the same side, merged. axis 0: x = xs[line] between cells (line - 1, j) and (line, j).
  for (int axis = 0; axis < 2; ++axis) {
    const std::vector<double>& lines = axis == 0 ? xs : ys;
    const std::vector<double>& along = axis == 0 ? ys : xs;
    const std::size_t n_along = along.size() - 1;
    for (std::size_t line = 0; line < lines.size(); ++line) {
      int run_sign = 0;
      double run_lo = 0.0;
      for (std::size_t k = 0; k <= n_along; ++k) {
        int sign = 0;
        if (k < n_along) {
          const long l = static_cast<long>(line), kk = static_cast<long>(k);
          const int before = axis == 0 ? cell(l - 1, kk) : cell(kk, l - 1);
          const int after = axis == 0 ? cell(l, kk) : cell(kk, l);
          if (before != after) sign = after ? 1 : -1;
        }
        if (sign != run_sign) {
          if (run_sign != 0) out.push_back({axis, lines[line], run_lo, along[k], run_sign, 0});
          run_sign = sign;
          run_lo = k < n_along ? along[k] : 0.0;
        }
      }
    }
  }
  return out;
}

Plan drawPlan(const FurnitureParams& params, SceneRng* rng) {
  SceneRng& r = *rng;
  Plan plan;
  plan.ceiling_m = r.uniform(params.min_ceiling_m, params.max_ceiling_m);
  const double lo = params.min_room_side_m, hi = params.max_room_side_m;
  const double u = r.uniform();
  if (u < params.two_rooms_fraction) {
    // Two rooms side by side along x, the same depth, a partition wall with a doorway between them.
    const double depth = r.uniform(lo, hi);
    const double w1 = r.uniform(lo, hi), w2 = r.uniform(lo, hi);
    const Eigen::AlignedBox2d a(Eigen::Vector2d(-w1, -0.5 * depth), Eigen::Vector2d(0.0, 0.5 * depth));
    const Eigen::AlignedBox2d b(Eigen::Vector2d(kPartition, -0.5 * depth), Eigen::Vector2d(kPartition + w2, 0.5 * depth));
    plan.parts.push_back({a, drawKind(&r, w1 * depth)});
    plan.parts.push_back({b, drawKind(&r, w2 * depth)});
    const double door_w = r.uniform(0.8, 1.0);
    const double y0 = r.uniform(-0.5 * depth + 0.3, 0.5 * depth - 0.3 - door_w);
    Doorway d;
    d.rect = Eigen::AlignedBox2d(Eigen::Vector2d(0.0, y0), Eigen::Vector2d(kPartition, y0 + door_w));
    d.height_m = std::min(2.05, plan.ceiling_m - 0.2);
    d.axis = 0;
    plan.doorways.push_back(d);
  } else if (u < params.two_rooms_fraction + params.l_shape_fraction) {
    // A main rectangle and a wing along one of its sides, flush with one end: an L.
    const double w = r.uniform(lo, hi), dp = r.uniform(lo, hi);
    const Eigen::AlignedBox2d main(Eigen::Vector2d(-0.5 * w, -0.5 * dp), Eigen::Vector2d(0.5 * w, 0.5 * dp));
    const int side = r.integer(0, 3);  // +x, -x, +y, -y
    const double along = (side < 2 ? dp : w);
    const double wing_w = r.uniform(std::min(1.8, 0.7 * along), 0.7 * along);
    const double wing_d = r.uniform(1.6, std::max(1.7, 0.6 * hi));
    const bool at_low_end = r.chance(0.5);
    Eigen::AlignedBox2d wing;
    if (side < 2) {
      const double x0 = side == 0 ? 0.5 * w : -0.5 * w - wing_d;
      const double y0 = at_low_end ? -0.5 * dp : 0.5 * dp - wing_w;
      wing = Eigen::AlignedBox2d(Eigen::Vector2d(x0, y0), Eigen::Vector2d(x0 + wing_d, y0 + wing_w));
    } else {
      const double y0 = side == 2 ? 0.5 * dp : -0.5 * dp - wing_d;
      const double x0 = at_low_end ? -0.5 * w : 0.5 * w - wing_w;
      wing = Eigen::AlignedBox2d(Eigen::Vector2d(x0, y0), Eigen::Vector2d(x0 + wing_w, y0 + wing_d));
    }
    const RoomKind kind = drawKind(&r, w * dp);
    plan.parts.push_back({main, kind});
    // The wing is a nook of the same room: a dining corner of a living room or kitchen, else alike.
    const RoomKind wing_kind = (kind == RoomKind::kLiving || kind == RoomKind::kKitchen) && r.chance(0.6)
                                   ? RoomKind::kDining
                                   : kind;
    plan.parts.push_back({wing, wing_kind});
  } else {
    const double w = r.uniform(lo, hi), dp = r.uniform(lo, hi);
    const Eigen::AlignedBox2d main(Eigen::Vector2d(-0.5 * w, -0.5 * dp), Eigen::Vector2d(0.5 * w, 0.5 * dp));
    plan.parts.push_back({main, drawKind(&r, w * dp)});
  }
  for (const RoomPart& p : plan.parts) plan.floor_rects.push_back(p.rect);
  for (const Doorway& d : plan.doorways) plan.floor_rects.push_back(d.rect);
  plan.walls = footprintWalls(plan.floor_rects);
  for (const WallSegment& w : plan.walls) {
    // Partition faces and jambs lie on the partition's lines (x = 0 or x = kPartition in two-room plans).
    bool partition = false;
    if (!plan.doorways.empty() && w.axis == 0 && (std::abs(w.coord) < 1e-9 || std::abs(w.coord - kPartition) < 1e-9))
      partition = true;
    if (!plan.doorways.empty() && w.axis == 1 && w.hi - w.lo <= kPartition + 1e-9) partition = true;
    plan.exterior.push_back(partition ? 0 : 1);
  }
  return plan;
}

void buildShell(const Plan& plan, FurnishedRoom* room, SceneRng* rng) {
  using scene_detail::drawMaterial;
  using scene_detail::MaterialRole;
  room->shell.clear();
  room->shell_materials.clear();
  auto add = [&](const Material& m) {
    room->shell_materials.push_back(m);
    return static_cast<int>(room->shell_materials.size()) - 1;
  };
  const int ceiling_mat = add(drawMaterial(MaterialRole::kCeiling, rng));
  std::vector<int> floor_mat, wall_mat;
  for (const RoomPart& p : plan.parts) {
    // A nook shares the floor and walls of the room it opens from (the part before it) in an L plan.
    const bool nook = plan.doorways.empty() && &p != &plan.parts.front();
    if (nook && rng->chance(0.7)) {
      floor_mat.push_back(floor_mat.front());
      wall_mat.push_back(wall_mat.front());
      continue;
    }
    Material f = drawMaterial(MaterialRole::kFloor, rng);
    if (p.kind == RoomKind::kBathroom || p.kind == RoomKind::kKitchen) {
      if (f.kind != TextureKind::kTiles && rng->chance(0.7)) {
        f.kind = TextureKind::kTiles;
        f.scale_m = rng->uniform(0.2, 0.45);
      }
    }
    floor_mat.push_back(add(f));
    wall_mat.push_back(add(drawMaterial(rng->chance(0.2) ? MaterialRole::kAccentWall : MaterialRole::kWall, rng)));
  }
  const double c = plan.ceiling_m;
  auto partOf = [&](double x, double y) {
    for (std::size_t i = 0; i < plan.parts.size(); ++i)
      if (plan.parts[i].rect.contains(Eigen::Vector2d(x, y))) return static_cast<int>(i);
    return 0;
  };
  for (std::size_t i = 0; i < plan.floor_rects.size(); ++i) {
    const Eigen::AlignedBox2d& r = plan.floor_rects[i];
    const int part = i < plan.parts.size() ? static_cast<int>(i) : partOf(r.min().x() - 1e-3, r.center().y());
    horizontalQuad(r.min().x(), r.max().x(), r.min().y(), r.max().y(), 0.0, true, floor_mat[part], &room->shell);
    horizontalQuad(r.min().x(), r.max().x(), r.min().y(), r.max().y(), c, false, ceiling_mat, &room->shell);
  }
  for (std::size_t wi = 0; wi < plan.walls.size(); ++wi) {
    const WallSegment& w = plan.walls[wi];
    const Eigen::Vector2d mid = wallPoint(w, 0.5 * (w.lo + w.hi)) + 1e-3 * wallInward(w);
    const int mat = wall_mat[partOf(mid.x(), mid.y())];
    std::vector<const WallOpening*> holes;
    for (const WallOpening& o : room->openings)
      if (o.wall == static_cast<int>(wi)) holes.push_back(&o);
    std::sort(holes.begin(), holes.end(), [](const WallOpening* a, const WallOpening* b) { return a->lo < b->lo; });
    // Full-height strips between the openings, and the wall below and above each opening.
    double a = w.lo;
    for (const WallOpening* o : holes) {
      wallQuad(w, a, o->lo, 0.0, c, mat, false, 0.0, &room->shell);
      wallQuad(w, o->lo, o->hi, 0.0, o->z_lo, mat, false, 0.0, &room->shell);
      wallQuad(w, o->lo, o->hi, o->z_hi, c, mat, false, 0.0, &room->shell);
      a = o->hi;
      // Reveals: sill, head and the two sides, kReveal deep into the outer wall, then the outside.
      const Eigen::Vector2d n = wallInward(w);
      const Eigen::Vector2d d(-n.y(), n.x());
      const bool forward = (w.axis == 0 ? d.y() : d.x()) > 0.0;
      const Eigen::Vector2d p0 = wallPoint(w, o->lo), p1 = wallPoint(w, o->hi);
      const Eigen::Vector3d out3(-n.x(), -n.y(), 0.0);
      const Eigen::Vector3d along3 = forward ? Eigen::Vector3d(d.x(), d.y(), 0.0) : Eigen::Vector3d(-d.x(), -d.y(), 0.0);
      const double len = o->hi - o->lo;
      ShellQuad q;
      q.material = mat;
      // Sill (faces up): s along the wall, t outward; along3 x out3 must be +z, else swap.
      const Eigen::Vector3d base_lo(p0.x(), p0.y(), 0.0);
      const bool along_then_out = along3.cross(out3).z() > 0.0;
      q.corner = base_lo + Eigen::Vector3d(0, 0, o->z_lo);
      q.edge_s = along_then_out ? Eigen::Vector3d(along3 * len) : Eigen::Vector3d(out3 * kReveal);
      q.edge_t = along_then_out ? Eigen::Vector3d(out3 * kReveal) : Eigen::Vector3d(along3 * len);
      room->shell.push_back(q);
      q.corner = base_lo + Eigen::Vector3d(0, 0, o->z_hi);  // head (faces down)
      std::swap(q.edge_s, q.edge_t);
      room->shell.push_back(q);
      // Sides: at lo facing +along, at hi facing -along; edges outward and up.
      const Eigen::Vector3d up(0.0, 0.0, o->z_hi - o->z_lo);
      for (int side = 0; side < 2; ++side) {
        const Eigen::Vector3d facing = side == 0 ? along3 : Eigen::Vector3d(-along3);
        const Eigen::Vector2d pp = side == 0 ? p0 : p1;
        q.corner = Eigen::Vector3d(pp.x(), pp.y(), o->z_lo);
        const bool out_then_up = (out3 * kReveal).cross(up).dot(facing) > 0.0;
        q.edge_s = out_then_up ? Eigen::Vector3d(out3 * kReveal) : up;
        q.edge_t = out_then_up ? up : Eigen::Vector3d(out3 * kReveal);
        room->shell.push_back(q);
      }
      wallQuad(w, o->lo, o->hi, o->z_lo, o->z_hi, mat, true, kReveal, &room->shell);
    }
    wallQuad(w, a, w.hi, 0.0, c, mat, false, 0.0, &room->shell);
  }
  // Doorway lintels: the wall above the door on both faces of the partition and its underside.
  for (const Doorway& d : plan.doorways) {
    const double x0 = d.rect.min().x(), x1 = d.rect.max().x(), y0 = d.rect.min().y(), y1 = d.rect.max().y();
    const int mat_a = wall_mat[partOf(x0 - 1e-3, 0.5 * (y0 + y1))];
    const int mat_b = wall_mat[partOf(x1 + 1e-3, 0.5 * (y0 + y1))];
    wallQuad(WallSegment{0, x0, y0, y1, -1, 0}, y0, y1, d.height_m, c, mat_a, false, 0.0, &room->shell);
    wallQuad(WallSegment{0, x1, y0, y1, 1, 0}, y0, y1, d.height_m, c, mat_b, false, 0.0, &room->shell);
    horizontalQuad(x0, x1, y0, y1, d.height_m, false, mat_a, &room->shell);
  }
}

}  // namespace furniture_detail
}  // namespace pose_aware_depth
