// The room composer on a library of box models (furniture_fixtures.h): plans of every kind, pieces
// that never overlap (rugs are a floor layer; an object may touch the piece it stands on), floor
// pieces on the floor, objects on supports at their surface and inside their footprint, wall pieces
// against a wall, openings inside their wall, the same room for the same seed, and cameras of the
// pose presets clear of every piece.
#include <set>

#include <gtest/gtest.h>

#include "furniture_fixtures.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_room.h"
#include "pose_aware_depth/core/synth/pose_presets.h"

namespace pose_aware_depth {
namespace {

using furniture_test::roomLibrary;

bool overlap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b, double eps) {
  for (int i = 0; i < 3; ++i)
    if (a.max()[i] <= b.min()[i] + eps || b.max()[i] <= a.min()[i] + eps) return false;
  return true;
}

FurnitureRole roleOf(const AssetLibrary& lib, const PlacedPiece& p) {
  return lib.models[static_cast<std::size_t>(p.model)].role;
}

TEST(FurnishedRoom, PiecesNeverOverlapAndStandOnTheFloorOrASupport) {
  const AssetLibrary lib = roomLibrary();
  const int kRooms = 60;
  int pieces = 0, on_supports = 0, wall_pieces = 0, openings = 0;
  std::set<std::size_t> plan_kinds;  // floor rectangles: 1 rectangle, 2 (L), 3 (two rooms + doorway)
  std::set<RoomKind> kinds;
  for (int id = 0; id < kRooms; ++id) {
    const FurnishedRoom room = composeFurnishedRoom(lib, 7, id);
    plan_kinds.insert(room.proxy.floor_rects.size());
    for (const RoomPart& p : room.parts) kinds.insert(p.kind);
    const double c = room.ceiling_m;
    std::set<int> in_openings;
    for (const WallOpening& o : room.openings) {
      ++openings;
      ASSERT_GE(o.wall, 0);
      const WallSegment& w = room.proxy.walls[static_cast<std::size_t>(o.wall)];
      EXPECT_GE(o.lo, w.lo - 1e-9) << "room " << id;
      EXPECT_LE(o.hi, w.hi + 1e-9) << "room " << id;
      EXPECT_GE(o.z_lo, 0.0);
      EXPECT_LE(o.z_hi, c);
      in_openings.insert(o.piece);
    }
    for (std::size_t i = 0; i < room.pieces.size(); ++i) {
      const PlacedPiece& p = room.pieces[i];
      const FurnitureRole role = roleOf(lib, p);
      const Eigen::AlignedBox3d& b = p.bounds;
      ++pieces;
      EXPECT_LE(b.max().z(), c + 1e-9) << "room " << id << " piece " << i;
      EXPECT_GE(b.min().z(), -1e-12) << "room " << id << " piece " << i;
      if (role == FurnitureRole::kWindow || role == FurnitureRole::kDoor) {
        EXPECT_TRUE(in_openings.count(static_cast<int>(i))) << "room " << id << ": a window or door outside an opening";
        continue;
      }
      // Inside one rectangle of the plan.
      bool inside = false;
      for (const RoomPart& part : room.parts)
        inside = inside || (b.min().x() >= part.rect.min().x() - 1e-9 && b.max().x() <= part.rect.max().x() + 1e-9 &&
                            b.min().y() >= part.rect.min().y() - 1e-9 && b.max().y() <= part.rect.max().y() + 1e-9);
      EXPECT_TRUE(inside) << "room " << id << " piece " << i << " leaves the plan";
      if (p.support >= 0) {
        ++on_supports;
        ASSERT_LT(p.support, static_cast<int>(i));
        const PlacedPiece& s = room.pieces[static_cast<std::size_t>(p.support)];
        const double top = lib.models[static_cast<std::size_t>(s.model)].support_top_m;
        ASSERT_GT(top, 0.0);
        EXPECT_NEAR(b.min().z(), s.bounds.min().z() + top, 1e-9) << "room " << id << " piece " << i;
        EXPECT_GE(b.min().x(), s.bounds.min().x() - 1e-9);
        EXPECT_LE(b.max().x(), s.bounds.max().x() + 1e-9);
        EXPECT_GE(b.min().y(), s.bounds.min().y() - 1e-9);
        EXPECT_LE(b.max().y(), s.bounds.max().y() + 1e-9);
      } else if (role == FurnitureRole::kWallItem || role == FurnitureRole::kWallCabinet) {
        ++wall_pieces;
        EXPECT_NEAR(b.min().z(), lib.entry(lib.models[static_cast<std::size_t>(p.model)]).elevation_m, 1e-9);
        // Its back 1 cm from a wall.
        bool against = false;
        for (const WallSegment& w : room.proxy.walls) {
          const double face = w.inward_sign > 0 ? b.min()[w.axis] : b.max()[w.axis];
          const int a = 1 - w.axis;
          if (std::abs(face - w.coord) < 0.0101 && b.min()[a] >= w.lo - 1e-9 && b.max()[a] <= w.hi + 1e-9) against = true;
        }
        EXPECT_TRUE(against) << "room " << id << ": wall piece " << i << " is not against a wall";
      } else if (role == FurnitureRole::kCeilingLamp) {
        EXPECT_NEAR(b.max().z(), c, 0.02) << "room " << id;
      } else {
        EXPECT_EQ(b.min().z(), 0.0) << "room " << id << " piece " << i << " (" << furnitureRoleName(role) << ")";
      }
      for (std::size_t j = 0; j < i; ++j) {
        const PlacedPiece& q = room.pieces[j];
        if ((role == FurnitureRole::kRug) != (roleOf(lib, q) == FurnitureRole::kRug)) continue;
        if (p.support == static_cast<int>(j) || q.support == static_cast<int>(i)) continue;
        EXPECT_FALSE(overlap(b, q.bounds, 1e-6)) << "room " << id << ": pieces " << j << " and " << i << " overlap";
      }
    }
  }
  // Every plan kind and room kind occurs, and the rooms are furnished.
  EXPECT_EQ(plan_kinds, (std::set<std::size_t>{1, 2, 3}));
  EXPECT_EQ(kinds.size(), 6u);
  EXPECT_GT(pieces, 15 * kRooms);
  EXPECT_GT(on_supports, kRooms);
  EXPECT_GT(wall_pieces, kRooms);
  EXPECT_GT(openings, kRooms);
}

TEST(FurnishedRoom, SameSeedSameRoomOtherSeedOtherRoom) {
  const AssetLibrary lib = roomLibrary();
  const FurnishedRoom a = composeFurnishedRoom(lib, 3, 11), b = composeFurnishedRoom(lib, 3, 11);
  const FurnishedRoom c = composeFurnishedRoom(lib, 4, 11);
  ASSERT_EQ(a.pieces.size(), b.pieces.size());
  for (std::size_t i = 0; i < a.pieces.size(); ++i) {
    EXPECT_EQ(a.pieces[i].model, b.pieces[i].model);
    EXPECT_EQ(a.pieces[i].position, b.pieces[i].position);
    EXPECT_EQ(a.pieces[i].quarter_turns, b.pieces[i].quarter_turns);
  }
  ASSERT_EQ(a.shell.size(), b.shell.size());
  for (std::size_t i = 0; i < a.shell.size(); ++i) EXPECT_EQ(a.shell[i].corner, b.shell[i].corner);
  EXPECT_EQ(a.ceiling_m, b.ceiling_m);
  EXPECT_NE(a.ceiling_m, c.ceiling_m);
}

TEST(FurnishedRoom, PosePresetCamerasKeepClearOfEveryPiece) {
  const AssetLibrary lib = roomLibrary();
  const PosePreset preset = posePreset("uniform");
  const std::vector<PoseSample> rows = generatePosePoolIn(
      preset, 90, 5, [&](int s) { return composeFurnishedRoom(lib, 5, s).proxy; }, 2);
  ASSERT_EQ(rows.size(), 90u);
  for (const PoseSample& r : rows) {
    const FurnishedRoom room = composeFurnishedRoom(lib, 5, r.scene_id);
    EXPECT_TRUE(isCameraPositionFree(room.proxy, r.position, preset.clearance_m)) << r.id;
    for (const PlacedPiece& p : room.pieces) {
      if (roleOf(lib, p) == FurnitureRole::kRug) continue;
      EXPECT_GE(p.bounds.exteriorDistance(r.position), preset.clearance_m - 1e-9) << r.id;
    }
  }
}

TEST(FurnishedRoom, RejectsBadParams) {
  const AssetLibrary lib = roomLibrary();
  FurnitureParams p;
  p.density = 4.0;
  EXPECT_THROW(composeFurnishedRoom(lib, 1, 0, p), InputError);
  p = FurnitureParams{};
  p.min_ceiling_m = 3.0;
  p.max_ceiling_m = 2.5;
  EXPECT_THROW(composeFurnishedRoom(lib, 1, 0, p), InputError);
  EXPECT_THROW(composeFurnishedRoom(lib, 1, -1), InputError);
  // Density 0 keeps the pieces that make the room and drops the optional ones.
  p = FurnitureParams{};
  p.density = 0.0;
  std::size_t sparse = 0, dense = 0;
  for (int id = 0; id < 20; ++id) {
    sparse += composeFurnishedRoom(lib, 1, id, p).pieces.size();
    dense += composeFurnishedRoom(lib, 1, id).pieces.size();
  }
  EXPECT_LT(sparse, dense / 2);
  EXPECT_GT(sparse, 20u);
}

}  // namespace
}  // namespace pose_aware_depth
