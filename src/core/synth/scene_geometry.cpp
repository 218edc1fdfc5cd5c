// Queries on a generated scene: bounds, free space for cameras, ray casting.
#include <algorithm>
#include <cmath>
#include <limits>

#include "pose_aware_depth/core/synth/scene.h"
#include "scene_intersect.h"

namespace pose_aware_depth {

double sceneCeilingHeight(const Scene& scene) {
  return scene.empty_room ? scene.params.empty_room_ceiling_m : scene.ceiling_m;
}

Eigen::AlignedBox3d sceneFreeBounds(const Scene& scene) {
  const double c = sceneCeilingHeight(scene);
  if (scene.empty_room || scene.floor_rects.empty()) {
    return Eigen::AlignedBox3d(Eigen::Vector3d(-5.0, -5.0, 0.0), Eigen::Vector3d(5.0, 5.0, c));
  }
  Eigen::AlignedBox2d xy = scene.floor_rects.front();
  for (const auto& r : scene.floor_rects) xy.extend(r);
  return Eigen::AlignedBox3d(Eigen::Vector3d(xy.min().x(), xy.min().y(), 0.0),
                             Eigen::Vector3d(xy.max().x(), xy.max().y(), c));
}

namespace {

double distanceToWall(const WallSegment& w, double x, double y) {
  const double along = w.axis == 0 ? y : x;
  const double across = w.axis == 0 ? x : y;
  const double da = std::max({0.0, w.lo - along, along - w.hi});
  return std::hypot(across - w.coord, da);
}

double distanceToBox(const Eigen::AlignedBox3d& b, const Eigen::Vector3d& p) {
  if (b.contains(p)) return 0.0;
  return b.exteriorDistance(p);
}

double distanceToCylinder(const SceneCylinder& c, const Eigen::Vector3d& p) {
  const double dr = std::max(0.0, std::hypot(p.x() - c.centre.x(), p.y() - c.centre.y()) - c.radius);
  const double dz = std::max({0.0, c.z_min - p.z(), p.z() - c.z_max});
  return std::hypot(dr, dz);
}

}  // namespace

double distanceToNearestObstacle(const Scene& scene, const Eigen::Vector3d& p) {
  if (!p.allFinite() || p.z() < 0.0) return 0.0;
  double best = sceneCeilingHeight(scene) - p.z();
  if (best <= 0.0) return 0.0;
  if (scene.empty_room) return best;

  bool inside = false;
  for (const auto& r : scene.floor_rects) {
    if (r.contains(Eigen::Vector2d(p.x(), p.y()))) {
      inside = true;
      break;
    }
  }
  if (!inside) return 0.0;
  for (const auto& w : scene.walls) best = std::min(best, distanceToWall(w, p.x(), p.y()));
  for (const auto& b : scene.boxes) best = std::min(best, distanceToBox(b.box, p));
  for (const auto& cy : scene.cylinders) best = std::min(best, distanceToCylinder(cy, p));
  return std::max(best, 0.0);
}

double distanceToNearestSurface(const Scene& scene, const Eigen::Vector3d& p) {
  if (!p.allFinite() || p.z() <= 0.0) return 0.0;
  return std::min(p.z(), distanceToNearestObstacle(scene, p));
}

bool isCameraPositionFree(const Scene& scene, const Eigen::Vector3d& p_world, double clearance_m) {
  if (!(clearance_m >= 0.0)) clearance_m = 0.0;
  const double d = distanceToNearestSurface(scene, p_world);
  return d > 0.0 && d >= clearance_m;
}

SceneHit castRay(const Scene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                 double t_max) {
  using namespace scene_detail;
  SceneHit hit;
  if (!o.allFinite() || !d.allFinite() || d.isZero(0.0)) return hit;
  double best = t_max;
  Eigen::Vector3d n;
  int mat = -1;
  if (hitPlaneZ(0.0, o, d, &best, &n)) mat = scene.floor_material;
  if (hitPlaneZ(sceneCeilingHeight(scene), o, d, &best, &n)) mat = scene.ceiling_material;
  if (!scene.empty_room) {
    const Eigen::Vector3d inv = inverseDirection(d);
    for (const auto& w : scene.walls)
      if (hitWall(w, o, d, &best, &n)) mat = w.material;
    for (const auto& b : scene.boxes)
      if (hitBox(b.box, o, d, inv, &best, &n)) mat = b.material;
    for (const auto& c : scene.cylinders)
      if (hitCylinder(c, o, d, &best, &n)) mat = c.material;
  }
  if (mat >= 0) {
    hit.hit = true;
    hit.t = best;
    hit.normal = n;
    hit.material = mat;
  }
  return hit;
}

}  // namespace pose_aware_depth
