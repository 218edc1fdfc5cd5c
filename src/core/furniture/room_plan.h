#pragma once
// Private to core/furniture: floor plans and the room shell (walls with their openings, floor,
// ceiling, reveals, the outside seen through openings).
#include <vector>

#include <Eigen/Geometry>

#include "../synth/scene_rng.h"
#include "pose_aware_depth/core/furniture/furnished_room.h"

namespace pose_aware_depth {
namespace furniture_detail {

using scene_detail::SceneRng;

/// A doorway through the partition wall of a two-room plan: its floor rectangle (the wall's
/// thickness by the door's width) and the height of its lintel.
struct Doorway {
  Eigen::AlignedBox2d rect;
  double height_m = 2.05;
  int axis = 0;  ///< 0: the partition is a wall x = const (the doorway runs along x)
};

struct Plan {
  std::vector<RoomPart> parts;
  std::vector<Eigen::AlignedBox2d> floor_rects;  ///< parts, then doorways
  std::vector<Doorway> doorways;
  std::vector<WallSegment> walls;
  std::vector<char> exterior;  ///< per wall: openable to the outside (not a partition face or a jamb)
  double ceiling_m = 2.7;
};

/// The boundary of a union of axis-aligned rectangles as wall segments, each with the side of the
/// interior (inward_sign); collinear neighbours are merged. Order: walls x = const by (x, lo), then
/// walls y = const by (y, lo).
std::vector<WallSegment> footprintWalls(const std::vector<Eigen::AlignedBox2d>& rects);

/// Draws the plan: kind of plan, sizes, room kinds, ceiling.
Plan drawPlan(const FurnitureParams& params, SceneRng* rng);

/// The inward unit normal of a wall in the floor plane.
Eigen::Vector2d wallInward(const WallSegment& w);
/// The point `along` of wall w (along its axis of extent) in the floor plane.
Eigen::Vector2d wallPoint(const WallSegment& w, double along);

/// Shell quads of the plan and its openings (room->openings must be final): floor and ceiling per
/// floor rectangle, walls minus openings, reveals and the outside of exterior openings, the lintel
/// of each doorway. Materials per part are drawn here (room->shell_materials).
void buildShell(const Plan& plan, FurnishedRoom* room, SceneRng* rng);

}  // namespace furniture_detail
}  // namespace pose_aware_depth
