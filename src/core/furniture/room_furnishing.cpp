// The room composer (furnished_room.h): plan, openings, shell, furniture by part, people, lights and
// the proxy scene the cameras are placed in. Placement primitives: Furnisher (furnisher.h).
#include <algorithm>
#include <cmath>
#include <sstream>

#include "furnisher.h"
#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace furniture_detail {
namespace {

constexpr double kOverlapEps = 1e-4;  ///< boxes touching within this do not overlap, m
constexpr std::uint64_t kFurnishedSalt = 0x46524E5348524F4Dull;

bool overlaps(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  for (int i = 0; i < 3; ++i)
    if (a.max()[i] <= b.min()[i] + kOverlapEps || b.max()[i] <= a.min()[i] + kOverlapEps) return false;
  return true;
}

Eigen::Matrix3d turn(int q) {
  return Eigen::AngleAxisd(0.5 * M_PI * (((q % 4) + 4) % 4), Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace

Furnisher::Furnisher(const AssetLibrary& lib, const Plan& plan, const FurnitureParams& params, FurnishedRoom* room,
                     SceneRng* rng)
    : lib_(lib), plan_(plan), params_(params), room_(room), rng_(rng) {
  by_role_.resize(static_cast<std::size_t>(FurnitureRole::kCount));
  for (std::size_t i = 0; i < lib.models.size(); ++i)
    by_role_[static_cast<std::size_t>(lib.models[i].role)].push_back(static_cast<int>(i));
}

int Furnisher::pick(FurnitureRole role, std::initializer_list<const char*> prefer,
                    const std::function<bool(const CatalogueEntry&)>& accept) {
  const std::vector<int>& all = by_role_[static_cast<std::size_t>(role)];
  std::vector<int> candidates;
  std::vector<double> weights;
  double total = 0.0;
  for (int m : all) {
    const CatalogueEntry& e = entry(m);
    if (accept && !accept(e)) continue;
    double wgt = 1.0;
    for (const char* c : prefer)
      if (e.category == c) wgt = 4.0;
    candidates.push_back(m);
    weights.push_back(wgt);
    total += wgt;
  }
  if (candidates.empty()) return -1;
  double u = rng_->uniform() * total;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    u -= weights[i];
    if (u < 0.0) return candidates[i];
  }
  return candidates.back();
}

Eigen::AlignedBox3d Furnisher::boxAt(int model, double x, double y, double z, int q) const {
  const CatalogueEntry& e = entry(model);
  const bool odd = ((q % 4) + 4) % 2 == 1;
  const double hx = 0.5 * (odd ? e.depth_m : e.width_m), hy = 0.5 * (odd ? e.width_m : e.depth_m);
  return Eigen::AlignedBox3d(Eigen::Vector3d(x - hx, y - hy, z), Eigen::Vector3d(x + hx, y + hy, z + e.height_m));
}

bool Furnisher::isFree(const Eigen::AlignedBox3d& box, int model, int support) const {
  const bool rug = lib_.models[static_cast<std::size_t>(model)].role == FurnitureRole::kRug;
  if (box.max().z() > room_->ceiling_m - 0.01) return false;
  bool inside = false;
  for (const RoomPart& p : plan_.parts) {
    if (box.min().x() >= p.rect.min().x() - 1e-9 && box.max().x() <= p.rect.max().x() + 1e-9 &&
        box.min().y() >= p.rect.min().y() - 1e-9 && box.max().y() <= p.rect.max().y() + 1e-9) {
      inside = true;
      break;
    }
  }
  if (!inside) return false;
  for (std::size_t j = 0; j < room_->pieces.size(); ++j) {
    if (static_cast<int>(j) == support) continue;
    const bool other_rug = lib_.models[static_cast<std::size_t>(room_->pieces[j].model)].role == FurnitureRole::kRug;
    if (rug != other_rug) continue;
    if (overlaps(box, room_->pieces[j].bounds)) return false;
  }
  if (!rug)
    for (const auto& k : keep_out_)
      if (overlaps(box, k)) return false;
  return true;
}

int Furnisher::place(int model, double x, double y, double z, int q, int support) {
  if (model < 0) return -1;
  const Eigen::AlignedBox3d box = boxAt(model, x, y, z, q);
  if (!isFree(box, model, support)) return -1;
  PlacedPiece p;
  p.model = model;
  p.position = Eigen::Vector3d(x, y, z);
  p.quarter_turns = ((q % 4) + 4) % 4;
  p.bounds = box;
  p.support = support;
  room_->pieces.push_back(p);
  return static_cast<int>(room_->pieces.size()) - 1;
}

int Furnisher::turnsFacing(const Eigen::Vector2d& n) {
  // Turn q maps the front (local -y) to (0, -1), (1, 0), (0, 1), (-1, 0).
  if (std::abs(n.x()) > std::abs(n.y())) return n.x() > 0 ? 1 : 3;
  return n.y() < 0 ? 0 : 2;
}

int Furnisher::placeAgainstWall(int model, const WallSegment& w, double along, double z, double gap) {
  if (model < 0) return -1;
  const Eigen::Vector2d n = wallInward(w);
  const Eigen::Vector2d c = wallPoint(w, along) + n * (gap + 0.5 * entry(model).depth_m);
  return place(model, c.x(), c.y(), z, turnsFacing(n));
}

std::vector<int> Furnisher::wallsOfPart(int part) const {
  std::vector<int> out;
  const Eigen::AlignedBox2d& r = plan_.parts[static_cast<std::size_t>(part)].rect;
  for (std::size_t i = 0; i < plan_.walls.size(); ++i) {
    const WallSegment& w = plan_.walls[i];
    if (w.hi - w.lo < 0.5) continue;
    const Eigen::Vector2d mid = wallPoint(w, 0.5 * (w.lo + w.hi)) + 1e-3 * wallInward(w);
    if (r.contains(mid)) out.push_back(static_cast<int>(i));
  }
  return out;
}

int Furnisher::placeAlongWalls(int model, int part, int tries, double z) {
  if (model < 0) return -1;
  const std::vector<int> walls = wallsOfPart(part);
  if (walls.empty()) return -1;
  const double half = 0.5 * entry(model).width_m;
  for (int t = 0; t < tries; ++t) {
    const WallSegment& w = plan_.walls[static_cast<std::size_t>(walls[static_cast<std::size_t>(rng_->integer(0, static_cast<int>(walls.size()) - 1))])];
    if (w.hi - w.lo < 2.0 * half) continue;
    // Snap to a corner now and then: furniture in real rooms gathers there.
    double along = rng_->uniform(w.lo + half, w.hi - half);
    const double snap = rng_->uniform();
    if (snap < 0.2) along = w.lo + half + 0.01;
    else if (snap < 0.4) along = w.hi - half - 0.01;
    const int p = placeAgainstWall(model, w, along, z);
    if (p >= 0) return p;
  }
  return -1;
}

int Furnisher::placeOnFloor(int model, int part, int tries) {
  if (model < 0) return -1;
  const Eigen::AlignedBox2d& r = plan_.parts[static_cast<std::size_t>(part)].rect;
  for (int t = 0; t < tries; ++t) {
    const int q = rng_->integer(0, 3);
    const double x = rng_->uniform(r.min().x(), r.max().x()), y = rng_->uniform(r.min().y(), r.max().y());
    const int p = place(model, x, y, 0.0, q);
    if (p >= 0) return p;
  }
  return -1;
}

int Furnisher::placeOnSupport(int s, int count, std::initializer_list<const char*> prefer) {
  if (s < 0 || count <= 0) return 0;
  const PlacedPiece support = room_->pieces[static_cast<std::size_t>(s)];
  const FurnitureModel& sm = lib_.models[static_cast<std::size_t>(support.model)];
  if (sm.support_top_m <= 0.0) return 0;
  const double top_z = support.bounds.min().z() + sm.support_top_m;
  const double height = entry(support.model).height_m;
  // A surface inside the piece (a shelf) leaves less room above it than a table top does.
  const double max_h = sm.support_top_m < height - 0.02 ? std::min(0.3, height - sm.support_top_m - 0.02)
                                                          : std::min(0.6, room_->ceiling_m - top_z - 0.3);
  const double inset = 0.03;
  const Eigen::AlignedBox2d surface(
      Eigen::Vector2d(support.bounds.min().x() + inset, support.bounds.min().y() + inset),
      Eigen::Vector2d(support.bounds.max().x() - inset, support.bounds.max().y() - inset));
  int placed = 0;
  for (int i = 0; i < count; ++i) {
    const int q = support.quarter_turns;
    const bool odd = q % 2 == 1;
    const int model = pick(FurnitureRole::kSmallObject, prefer, [&](const CatalogueEntry& e) {
      const double ex = odd ? e.depth_m : e.width_m, ey = odd ? e.width_m : e.depth_m;
      return e.height_m <= max_h && e.height_m >= 0.02 && ex <= surface.sizes().x() && ey <= surface.sizes().y();
    });
    if (model < 0) break;
    const CatalogueEntry& e = entry(model);
    const double hx = 0.5 * (odd ? e.depth_m : e.width_m), hy = 0.5 * (odd ? e.width_m : e.depth_m);
    for (int t = 0; t < 6; ++t) {
      const double x = rng_->uniform(surface.min().x() + hx, surface.max().x() - hx);
      const double y = rng_->uniform(surface.min().y() + hy, surface.max().y() - hy);
      if (place(model, x, y, top_z, q, s) >= 0) {
        ++placed;
        break;
      }
    }
  }
  return placed;
}

}  // namespace furniture_detail

using furniture_detail::Furnisher;

const char* roomKindName(RoomKind kind) {
  switch (kind) {
    case RoomKind::kLiving: return "living";
    case RoomKind::kBedroom: return "bedroom";
    case RoomKind::kKitchen: return "kitchen";
    case RoomKind::kDining: return "dining";
    case RoomKind::kOffice: return "office";
    case RoomKind::kBathroom: return "bathroom";
  }
  return "unknown";
}

Eigen::Isometry3d PlacedPiece::worldFromLocal() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = furniture_detail::turn(quarter_turns);
  T.translation() = position;
  return T;
}

FurnishedRoom composeFurnishedRoom(const AssetLibrary& lib, std::uint64_t seed, int scene_id,
                                   const FurnitureParams& params) {
  validateFurnitureParams(params);
  if (scene_id < 0) throw InputError("furnished room: scene id must be >= 0");
  furniture_detail::SceneRng rng(scene_detail::hashKey(seed, static_cast<std::uint64_t>(scene_id),
                                                       furniture_detail::kFurnishedSalt));
  const furniture_detail::Plan plan = furniture_detail::drawPlan(params, &rng);
  FurnishedRoom room;
  room.seed = seed;
  room.scene_id = scene_id;
  room.ceiling_m = plan.ceiling_m;
  room.parts = plan.parts;
  Furnisher f(lib, plan, params, &room, &rng);
  furniture_detail::placeOpenings(&f);
  furniture_detail::buildShell(plan, &room, &rng);
  for (std::size_t i = 0; i < plan.parts.size(); ++i) furniture_detail::furnishPart(&f, static_cast<int>(i));
  if (rng.chance(params.people_probability)) {
    const int n = rng.integer(1, 2);
    for (int i = 0; i < n; ++i) {
      const int part = rng.integer(0, static_cast<int>(plan.parts.size()) - 1);
      f.placeOnFloor(f.pick(FurnitureRole::kPerson), part, 30);
    }
  }

  // Lights: one at the ceiling per part (under its ceiling lamp when it has one), the lamps' own
  // light sources, and daylight through every window.
  const float day = static_cast<float>(rng.uniform(0.6, 1.4));
  room.sky = Eigen::Vector3f(0.80f, 0.88f, 1.0f) * static_cast<float>(rng.uniform(0.8, 1.2));
  room.ambient = Eigen::Vector3f(0.10f, 0.10f, 0.11f) * static_cast<float>(rng.uniform(0.8, 1.3));
  std::vector<char> lit(plan.parts.size(), 0);
  for (const PlacedPiece& p : room.pieces) {
    const FurnitureModel& m = lib.models[static_cast<std::size_t>(p.model)];
    const CatalogueEntry& e = lib.entry(m);
    if (e.lights.empty()) continue;
    const Eigen::Isometry3d T = p.worldFromLocal();
    for (const CatalogueLight& cl : e.lights) {
      RoomLight l;
      l.position = T * cl.position_local;
      const Eigen::Vector3f warm(1.0f, 0.85f, 0.65f);
      l.intensity = warm.cwiseProduct(cl.colour.cwiseMax(0.5f)) * (m.role == FurnitureRole::kCeilingLamp ? 1.6f : 0.6f);
      l.falloff_m = m.role == FurnitureRole::kCeilingLamp ? 2.5 : 1.2;
      l.shadows = false;  // inside the lamp's shade
      room.lights.push_back(l);
    }
    if (m.role == FurnitureRole::kCeilingLamp) {
      for (std::size_t i = 0; i < plan.parts.size(); ++i)
        if (plan.parts[i].rect.contains(Eigen::Vector2d(p.position.x(), p.position.y()))) lit[i] = 1;
    }
  }
  for (const WallOpening& o : room.openings) {
    if (o.piece < 0) continue;
    const FurnitureModel& m = lib.models[static_cast<std::size_t>(room.pieces[static_cast<std::size_t>(o.piece)].model)];
    if (m.role != FurnitureRole::kWindow) continue;
    // Just inside the opening at its centre: daylight reaches the room through the window only.
    const WallSegment& w = plan.walls[static_cast<std::size_t>(o.wall)];
    const Eigen::Vector2d p = furniture_detail::wallPoint(w, 0.5 * (o.lo + o.hi)) + 0.05 * furniture_detail::wallInward(w);
    RoomLight l;
    l.position = Eigen::Vector3d(p.x(), p.y(), 0.5 * (o.z_lo + o.z_hi));
    const float area = static_cast<float>((o.hi - o.lo) * (o.z_hi - o.z_lo));
    l.intensity = Eigen::Vector3f(0.9f, 0.95f, 1.0f) * (0.9f * area * day);
    l.falloff_m = 2.5;
    room.lights.push_back(l);
  }
  for (std::size_t i = 0; i < plan.parts.size(); ++i) {
    if (lit[i]) continue;
    const Eigen::Vector2d c = plan.parts[i].rect.center();
    RoomLight l;
    l.position = Eigen::Vector3d(c.x(), c.y(), room.ceiling_m - 0.12);
    const float area = static_cast<float>(plan.parts[i].rect.volume());
    l.intensity = Eigen::Vector3f(1.0f, 0.93f, 0.82f) * (0.35f + 0.05f * area);
    l.falloff_m = 3.0;
    room.lights.push_back(l);
  }

  // The proxy scene: footprint, walls, piece boxes (rugs are part of the floor) and the lintels.
  Scene& s = room.proxy;
  s.dataset_seed = seed;
  s.scene_id = scene_id;
  s.ceiling_m = room.ceiling_m;
  s.floor_rects = plan.floor_rects;
  s.walls = plan.walls;
  s.materials.assign(1, Material{});
  for (const PlacedPiece& p : room.pieces) {
    if (lib.models[static_cast<std::size_t>(p.model)].role == FurnitureRole::kRug) continue;
    s.boxes.push_back({p.bounds, 0});
  }
  for (const furniture_detail::Doorway& d : plan.doorways) {
    s.boxes.push_back({Eigen::AlignedBox3d(Eigen::Vector3d(d.rect.min().x(), d.rect.min().y(), d.height_m),
                                           Eigen::Vector3d(d.rect.max().x(), d.rect.max().y(), room.ceiling_m)),
                       0});
  }
  return room;
}

}  // namespace pose_aware_depth
