#pragma once
// Rooms furnished with catalogue models: floor plans (a rectangle, an L shape, or two rooms joined by
// a doorway through a partition wall), textured walls, floor and ceiling, windows and doors from the
// catalogues in the walls, and furniture placed by role and catalogue size (furniture_role.h). A room
// is a pure function of (seed, scene id, params, library): regenerated on demand, never stored.
//
// World frame as scene.h: z up, floor z = 0, metres. Pieces stand upright and turn about z by
// multiples of 90 degrees (their world bounds are then exact axis-aligned boxes).
//
// FurnishedRoom::proxy is the same room as a procedural Scene (scene.h): the footprint, its walls and
// every piece's bounding box. Cameras are placed and checked against it by the pose presets and
// trajectories exactly as in procedural rooms (isCameraPositionFree), so they keep clear of the
// furniture's boxes.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pose_aware_depth/core/furniture/asset_library.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {

struct FurnitureParams {
  /// Scales the number of optional pieces (storage, floor objects, plants, objects on supports,
  /// wall items); 0 leaves only the pieces that define a room (bed, sofa, table, kitchen run), 1 the
  /// default, up to 3.
  double density = 1.0;
  double min_ceiling_m = 2.4;  ///< ceiling height drawn per room in [min, max]
  double max_ceiling_m = 3.0;
  double min_room_side_m = 3.0;  ///< sides of each rectangle of the plan drawn in [min, max]
  double max_room_side_m = 6.5;
  double l_shape_fraction = 0.3;    ///< share of L-shaped plans
  double two_rooms_fraction = 0.3;  ///< share of two rooms joined by a doorway; the rest are rectangles
  double people_probability = 0.35; ///< chance that a room has 1-2 standing people
  double max_windows_per_wall = 2.0;
};

/// Throws InputError naming the first parameter out of range.
void validateFurnitureParams(const FurnitureParams& params);

/// Every FurnitureParams field by name ("density", "min_ceiling_m", ...), for metadata that records
/// the rooms (pose pools, meta.json).
struct FurnitureParamField {
  const char* name;
  double FurnitureParams::*field;
};
const std::vector<FurnitureParamField>& furnitureParamFields();

enum class RoomKind { kLiving = 0, kBedroom, kKitchen, kDining, kOffice, kBathroom };
const char* roomKindName(RoomKind kind);

/// One rectangle of the plan and what it is furnished as.
struct RoomPart {
  Eigen::AlignedBox2d rect;
  RoomKind kind = RoomKind::kLiving;
};

/// An opening in a proxy wall (RoomPart walls: FurnishedRoom::proxy.walls[wall]): along the wall from
/// lo to hi, z from z_lo to z_hi. Exterior openings (windows, doors) get reveals 0.2 m deep and the
/// outside beyond them; the doorway between two rooms is the gap of the partition wall itself.
struct WallOpening {
  int wall = 0;
  double lo = 0.0, hi = 0.0;
  double z_lo = 0.0, z_hi = 0.0;
  int piece = -1;  ///< the window or door model in it (index into pieces), -1: none
};

/// A planar rectangle of the room shell: corner + s * edge_s + t * edge_t, s, t in [0, 1]. Its normal
/// edge_s x edge_t faces the interior. `material` indexes shell_materials (procedural, scene.h);
/// texture coordinates are s |edge_s|, t |edge_t| in metres. `outside`: the view through a window or
/// door (rendered in sky colours, with invalid depth).
struct ShellQuad {
  Eigen::Vector3d corner = Eigen::Vector3d::Zero();
  Eigen::Vector3d edge_s = Eigen::Vector3d::UnitX();
  Eigen::Vector3d edge_t = Eigen::Vector3d::UnitY();
  int material = 0;
  bool outside = false;
};

struct PlacedPiece {
  int model = -1;  ///< index into AssetLibrary::models
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< the local frame's origin (bottom centre), world
  int quarter_turns = 0;  ///< yaw = quarter_turns * 90 deg about z (0..3); local -y (front) then faces
  Eigen::AlignedBox3d bounds;  ///< world bounding box of the catalogue size
  int support = -1;            ///< piece it stands on (objects on tables and shelves), -1: the floor / a wall
  /// Local -> world transform (rotation about z, then translation).
  Eigen::Isometry3d worldFromLocal() const;
};

/// Point light. Irradiance at distance d: intensity / (1 + (d / falloff_m)^2), times the cosine;
/// `shadows`: shadow rays test it (off for lights inside a lamp's shade).
struct RoomLight {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3f intensity = Eigen::Vector3f::Ones();  ///< linear RGB
  double falloff_m = 2.5;
  bool shadows = true;
};

struct FurnishedRoom {
  std::uint64_t seed = 0;
  int scene_id = 0;
  double ceiling_m = 2.7;
  std::vector<RoomPart> parts;
  Scene proxy;  ///< footprint, walls and piece boxes as a procedural scene (cameras, trajectories)
  std::vector<WallOpening> openings;
  std::vector<ShellQuad> shell;
  std::vector<Material> shell_materials;
  std::vector<PlacedPiece> pieces;
  std::vector<RoomLight> lights;
  Eigen::Vector3f ambient = Eigen::Vector3f::Constant(0.12f);  ///< linear RGB, scaled by ambient occlusion
  Eigen::Vector3f sky = Eigen::Vector3f(0.85f, 0.9f, 1.0f);      ///< linear RGB seen through openings
};

/// The room of (seed, scene_id). InputError for invalid params or scene_id < 0; a library that lacks
/// a role gives rooms without those pieces, never an error.
FurnishedRoom composeFurnishedRoom(const AssetLibrary& library, std::uint64_t seed, int scene_id,
                                   const FurnitureParams& params = {});

/// Models used by the room (indices into library.models, sorted, without repeats).
std::vector<int> modelsUsed(const FurnishedRoom& room);

}  // namespace pose_aware_depth
