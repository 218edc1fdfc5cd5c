#pragma once
// Private to the generator and renderer: ray / primitive intersections shared by castRay() and the
// renderer, so that depth from the renderer and from castRay are the same numbers.
//
// All functions test the ray o + t d for t in (kMinHitT, *best_t) and, on a closer hit, update
// *best_t, *normal (unit, facing the ray origin) and *material. d need not be unit length.
#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {
namespace scene_detail {

constexpr double kMinHitT = 1e-9;
/// Wall rectangles are widened by this along their extent so that rays through a corner or a seam
/// between two wall pieces cannot slip between them (closed rooms never give NaN depth).
constexpr double kWallSeamEps = 1e-7;

/// Horizontal plane z = h over the whole world. normal_up: the side the origin is on is implied by d.
inline bool hitPlaneZ(double h, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* best_t,
                      Eigen::Vector3d* normal) {
  if (d.z() == 0.0) return false;
  const double t = (h - o.z()) / d.z();
  if (!(t > kMinHitT) || !(t < *best_t)) return false;
  *best_t = t;
  *normal = Eigen::Vector3d(0.0, 0.0, d.z() < 0.0 ? 1.0 : -1.0);
  return true;
}

inline bool hitWall(const WallSegment& w, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                    double* best_t, Eigen::Vector3d* normal) {
  const int a = w.axis;
  const int b = 1 - a;
  if (d[a] == 0.0) return false;
  const double t = (w.coord - o[a]) / d[a];
  if (!(t > kMinHitT) || !(t < *best_t)) return false;
  const double s = o[b] + t * d[b];
  if (s < w.lo - kWallSeamEps || s > w.hi + kWallSeamEps) return false;
  *best_t = t;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[a] = d[a] > 0.0 ? -1.0 : 1.0;  // face the origin (walls are two-sided)
  *normal = n;
  return true;
}

/// Slab test. inv_d = 1 / d per component (inf for 0). A ray starting inside the box does not hit it
/// (cameras are never placed inside furniture).
inline bool hitBox(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                   const Eigen::Vector3d& inv_d, double* best_t, Eigen::Vector3d* normal) {
  double t_near = -1e300, t_far = 1e300;
  int near_axis = -1;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (o[i] < box.min()[i] || o[i] > box.max()[i]) return false;
      continue;
    }
    double t0 = (box.min()[i] - o[i]) * inv_d[i];
    double t1 = (box.max()[i] - o[i]) * inv_d[i];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      near_axis = i;
    }
    if (t1 < t_far) t_far = t1;
    if (t_near > t_far) return false;
  }
  if (near_axis < 0 || !(t_near > kMinHitT) || !(t_near < *best_t)) return false;
  *best_t = t_near;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[near_axis] = d[near_axis] > 0.0 ? -1.0 : 1.0;
  *normal = n;
  return true;
}

/// Solid vertical cylinder: side, top cap and bottom cap; only entering hits count.
inline bool hitCylinder(const SceneCylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                        double* best_t, Eigen::Vector3d* normal) {
  bool found = false;
  const double ox = o.x() - c.centre.x();
  const double oy = o.y() - c.centre.y();
  const double r2 = c.radius * c.radius;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 0.0) {
    const double b = ox * d.x() + oy * d.y();  // half of the usual b
    const double cc = ox * ox + oy * oy - r2;
    const double disc = b * b - a * cc;
    if (disc >= 0.0 && cc > 0.0) {  // cc > 0: origin outside the infinite cylinder
      const double t = (-b - std::sqrt(disc)) / a;
      if (t > kMinHitT && t < *best_t) {
        const double z = o.z() + t * d.z();
        if (z >= c.z_min && z <= c.z_max) {
          *best_t = t;
          const double hx = ox + t * d.x(), hy = oy + t * d.y();
          const double inv = 1.0 / std::sqrt(hx * hx + hy * hy);
          *normal = Eigen::Vector3d(hx * inv, hy * inv, 0.0);
          found = true;
        }
      }
    }
  }
  if (d.z() != 0.0) {
    const bool down = d.z() < 0.0;
    const double zc = down ? c.z_max : c.z_min;  // the cap the ray can enter through
    const bool origin_outside = down ? o.z() > c.z_max : o.z() < c.z_min;
    if (origin_outside) {
      const double t = (zc - o.z()) / d.z();
      if (t > kMinHitT && t < *best_t) {
        const double hx = ox + t * d.x(), hy = oy + t * d.y();
        if (hx * hx + hy * hy <= r2) {
          *best_t = t;
          *normal = Eigen::Vector3d(0.0, 0.0, down ? 1.0 : -1.0);
          found = true;
        }
      }
    }
  }
  return found;
}

inline Eigen::Vector3d inverseDirection(const Eigen::Vector3d& d) {
  Eigen::Vector3d inv;
  for (int i = 0; i < 3; ++i) inv[i] = d[i] != 0.0 ? 1.0 / d[i] : 0.0;  // 0 axes handled separately
  return inv;
}

}  // namespace scene_detail
}  // namespace pose_aware_depth
