#pragma once
// Private to core/furniture: places catalogue pieces into a planned room without overlaps. Every
// placement is tested against the pieces already placed (axis-aligned world boxes; rugs form their
// own layer under everything, an object on a support may touch that support), the keep-out zones in
// front of doors and windows, and must lie inside one rectangle of the plan.
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "room_plan.h"

namespace pose_aware_depth {
namespace furniture_detail {

class Furnisher {
 public:
  Furnisher(const AssetLibrary& lib, const Plan& plan, const FurnitureParams& params, FurnishedRoom* room,
            SceneRng* rng);

  const AssetLibrary& lib() const { return lib_; }
  const Plan& plan() const { return plan_; }
  FurnishedRoom& room() { return *room_; }
  SceneRng& rng() { return *rng_; }
  const FurnitureParams& params() const { return params_; }
  const CatalogueEntry& entry(int model) const { return lib_.entry(lib_.models[static_cast<std::size_t>(model)]); }

  /// A random model of `role` (categories in `prefer` weigh 4x), or -1 when none passes `accept`.
  int pick(FurnitureRole role, std::initializer_list<const char*> prefer = {},
           const std::function<bool(const CatalogueEntry&)>& accept = nullptr);

  /// World box of a model at (x, y) bottom z with quarter turns q.
  Eigen::AlignedBox3d boxAt(int model, double x, double y, double z, int q) const;
  /// True when the box is free: inside one plan rectangle (unless on_wall_outside), clear of every
  /// placed piece (except `support` and, for rugs, non-rugs), and of the keep-outs.
  bool isFree(const Eigen::AlignedBox3d& box, int model, int support = -1) const;
  /// Places the model if the spot is free; returns its piece index or -1.
  int place(int model, double x, double y, double z, int q, int support = -1);

  /// Against wall w (back to it, front facing the room) at `along` of the wall, bottom at z
  /// (elevation); `gap` from the wall. Returns the piece or -1.
  int placeAgainstWall(int model, const WallSegment& w, double along, double z, double gap = 0.01);
  /// Up to `tries` random positions along the walls of part `part`; returns the piece or -1.
  int placeAlongWalls(int model, int part, int tries, double z = 0.0);
  /// Free floor spot in part `part` (any of the four turns), `tries` draws; returns the piece or -1.
  int placeOnFloor(int model, int part, int tries);
  /// Objects put on the support piece at its surface; returns how many were placed.
  int placeOnSupport(int support_piece, int count, std::initializer_list<const char*> prefer);

  /// Keep-out box (no piece may intersect it).
  void keepOut(const Eigen::AlignedBox3d& box) { keep_out_.push_back(box); }
  /// Walls of part `part` (indices into plan().walls) that bound it from the inside.
  std::vector<int> wallsOfPart(int part) const;
  /// Quarter turns that make a piece's front face the inward normal of w.
  static int turnsFacing(const Eigen::Vector2d& direction);

 private:
  const AssetLibrary& lib_;
  const Plan& plan_;
  FurnitureParams params_;
  FurnishedRoom* room_;
  SceneRng* rng_;
  std::vector<Eigen::AlignedBox3d> keep_out_;
  std::vector<std::vector<int>> by_role_;
};

/// Windows and exterior doors in the plan's exterior walls (pieces and room->openings), with keep-outs.
void placeOpenings(Furnisher* f);
/// The furniture of one part by its room kind.
void furnishPart(Furnisher* f, int part);

}  // namespace furniture_detail
}  // namespace pose_aware_depth
