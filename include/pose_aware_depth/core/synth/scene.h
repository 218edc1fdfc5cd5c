#pragma once
// Procedural indoor scenes (the synthetic stand-in for InteriorNet). World frame: z up, floor z = 0,
// metres. A scene is a pure function of (dataset seed, scene id, parameters): regenerated on demand,
// never stored.
//
// OWNER: generator (issue 3). This interface is shared with the pose presets and trajectories
// (which place cameras) and the renderer (render.h); extend the structs, keep these functions.
//
// Geometry (kept simple so the ray cast is fast):
//  - the room footprint is a rectilinear polygon: a main rectangle plus rectangular alcoves /
//    doorway niches recessed into its walls (Scene::floor_rects, whose union is the interior);
//  - floor z = 0 and a flat ceiling z = ceiling_m over the whole footprint;
//  - walls: vertical axis-aligned rectangles from z = 0 to the ceiling (Scene::walls), which close
//    the footprint, so every ray from a camera inside the room hits something;
//  - furniture, objects on tables, things on walls and door lintels: axis-aligned boxes and vertical
//    cylinders (Scene::boxes, Scene::cylinders);
//  - each surface has a procedural Material; a few point lights plus ambient light it.
// With SceneParams::empty_room only the infinite floor z = 0 and the infinite ceiling
// z = empty_room_ceiling_m exist (the CPP encoder's room, CONVENTIONS.md).
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pose_aware_depth {

struct SceneParams {
  double min_ceiling_m = 2.4;   ///< ceiling height is drawn per room in [min, max]
  double max_ceiling_m = 3.6;
  /// Empty room: only an infinite floor (z = 0) and ceiling (z = empty_room_ceiling_m), no walls, no
  /// furniture. Used to tie the renderer to the CPP encoder.
  bool empty_room = false;
  double empty_room_ceiling_m = 3.0;

  double min_room_side_m = 3.5;  ///< main rectangle side lengths drawn in [min, max]
  double max_room_side_m = 8.0;
  int max_alcoves = 3;           ///< 0..max alcoves / doorway niches recessed into the walls
  /// Furniture pieces (tables, beds, shelves, cabinets, chairs, round tables, pillars, ...) per
  /// 10 m^2 of floor; the actual count is drawn around this and limited by free space.
  double furniture_per_10m2 = 2.5;
  int max_wall_items = 6;        ///< pictures, wall shelves, panels hung on the walls
  /// Sim-to-real realism options (bits of SceneRealism; 0 = today's look, byte-identical). Everything
  /// they add is drawn from a stream of its own after the base room, so the base room is unchanged.
  int realism = 0;
};

/// Bits of SceneParams::realism (`padepth synth --realism`).
enum SceneRealism : int {
  kRealismMaterials = 1,  ///< more materials: woven fabric, speckled stone floors, painted walls with
                          ///< low-frequency variation, specular highlights on glazed / varnished / metal
  kRealismClutter = 2,    ///< small objects on the floor and on tables, cabinets, beds
  kRealismThin = 4,       ///< thin structures: chairs and stools on 1.5-4 cm legs, floor lamps, poles
  kRealismExposure = 8,   ///< exposure differences between rooms (Scene::exposure, 0.6-1.6 x)
  kRealismAllScene = 15,
};

/// Procedural surface pattern; colours are linear RGB albedo in [0, 1].
enum class TextureKind : std::uint8_t {
  kPaint = 0,    ///< flat colour with faint low-frequency mottling
  kWood = 1,     ///< grain rings along one face axis, two colours
  kTiles = 2,    ///< square tiles of size scale_m with grout lines (colour_b), slight per-tile tint
  kStripes = 3,  ///< stripes of period scale_m alternating colour_a / colour_b
  kNoise = 4,    ///< fractal value noise blending colour_a and colour_b (carpet, stone)
  kChecker = 5,  ///< checkerboard of period scale_m
  kWeave = 6,    ///< woven fabric: two thread directions of period scale_m, colour_a / colour_b
  kSpeckle = 7,  ///< speckled stone (terrazzo): colour_a with chips of colour_b and a third tone
};

struct Material {
  TextureKind kind = TextureKind::kPaint;
  Eigen::Vector3f colour_a = Eigen::Vector3f(0.7f, 0.7f, 0.7f);  ///< linear RGB, [0, 1]
  Eigen::Vector3f colour_b = Eigen::Vector3f(0.4f, 0.4f, 0.4f);  ///< second colour of the pattern
  double scale_m = 0.5;         ///< pattern period (tile size, stripe period, grain spacing), m
  std::uint32_t pattern_seed = 0;  ///< seeds the pattern's noise (different per material)
  /// Low-frequency variation of the albedo (uneven paint, stains): x (1 + variation (n - 0.5)) with n
  /// value noise of period ~2.5 m; 0 = none (the default look).
  float variation = 0.0f;
  /// Specular (Blinn-Phong) highlight strength of the point lights, added to the diffuse colour;
  /// 0 = matte (the default look).
  float specular = 0.0f;
  float shininess = 32.0f;  ///< Blinn-Phong exponent
};

/// A vertical wall rectangle at x = coord (axis 0) or y = coord (axis 1), spanning [lo, hi] along the
/// other horizontal axis and z from 0 to the ceiling. inward_sign (+1 / -1) is the sign of the room
/// side along the wall's axis (the normal facing into the room is inward_sign * e_axis).
struct WallSegment {
  int axis = 0;
  double coord = 0.0;
  double lo = 0.0;
  double hi = 0.0;
  int inward_sign = 1;
  int material = 0;  ///< index into Scene::materials
};

/// Solid axis-aligned box (furniture part, object, wall item, lintel).
struct SceneBox {
  Eigen::AlignedBox3d box;
  int material = 0;
};

/// Solid vertical cylinder: axis through (centre.x, centre.y), z in [z_min, z_max].
struct SceneCylinder {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0.1;
  double z_min = 0.0;
  double z_max = 1.0;
  int material = 0;
};

/// Point light: irradiance falls as intensity / (1 + (d / falloff_m)^2), unshadowed.
struct PointLight {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3f intensity = Eigen::Vector3f::Ones();  ///< linear RGB
  double falloff_m = 3.0;
};

struct Scene {
  std::uint64_t dataset_seed = 0;
  int scene_id = 0;
  SceneParams params;
  bool empty_room = false;   ///< copy of params.empty_room: only floor and ceiling planes
  double ceiling_m = 3.0;    ///< ceiling height above the floor, m

  /// Interior footprint = union of these rectangles (main room first, then the alcoves). Empty in
  /// an empty room (the floor is then unbounded).
  std::vector<Eigen::AlignedBox2d> floor_rects;
  std::vector<WallSegment> walls;
  std::vector<SceneBox> boxes;
  std::vector<SceneCylinder> cylinders;

  std::vector<Material> materials;
  int floor_material = 0;
  int ceiling_material = 0;
  std::vector<PointLight> lights;
  Eigen::Vector3f ambient = Eigen::Vector3f::Constant(0.25f);  ///< linear RGB irradiance
  float exposure = 1.0f;     ///< the room's exposure gain (kRealismExposure; 1 otherwise)
};

/// The scene of (dataset_seed, scene_id): the same arguments give the same scene on every run and
/// platform (own integer RNG, no std distributions). Throws InputError for inconsistent params
/// (min > max, ceiling not positive, scene_id < 0).
Scene makeScene(std::uint64_t dataset_seed, int scene_id, const SceneParams& params = {});

/// Ceiling height above the floor (m): the drawn one, or empty_room_ceiling_m in an empty room.
double sceneCeilingHeight(const Scene& scene);

/// Box where cameras may be placed: x, y range of the interior footprint (alcoves included), z from
/// 0 to the ceiling. Not every point in it is free (furniture, alcove corners): test candidates with
/// isCameraPositionFree. Empty room: x, y in [-5, 5] m (any x, y is equivalent there).
Eigen::AlignedBox3d sceneFreeBounds(const Scene& scene);

/// Distance (m) from p to the nearest solid surface: floor, ceiling, walls (2D distance to the
/// boundary of the footprint), boxes and cylinders. Returns 0 when p is outside the footprint, under
/// the floor, above the ceiling or inside an object. Empty room: min(z, ceiling - z), clamped at 0.
double distanceToNearestSurface(const Scene& scene, const Eigen::Vector3d& p_world);

/// The same without the floor: distance (m) from p to the ceiling, walls, boxes and cylinders; 0
/// outside the footprint, under the floor (z < 0), above the ceiling or inside an object. For
/// cameras that ride at a fixed height over the floor (a wheeled robot's mount, trajectory.h), whose
/// clearance concerns the obstacles around them, not the floor they drive on. Empty room:
/// ceiling - z, clamped at 0. distanceToNearestSurface(p) = min(z, distanceToNearestObstacle(p)).
double distanceToNearestObstacle(const Scene& scene, const Eigen::Vector3d& p_world);

/// True when p is inside the room and at least clearance_m (> = 0) from every surface:
/// distanceToNearestSurface(scene, p) >= clearance_m, and strictly inside for clearance 0.
/// Any ray from such a point travels at least clearance_m before it hits anything.
bool isCameraPositionFree(const Scene& scene, const Eigen::Vector3d& p_world, double clearance_m);

/// First hit of the ray origin + t * direction, t in (0, t_max]. `direction` need not be unit length:
/// t is in units of it (for direction = R_world_cam * K^-1 (u, v, 1), t is the z-depth).
struct SceneHit {
  bool hit = false;
  double t = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit, facing the ray origin
  int material = -1;
};
SceneHit castRay(const Scene& scene, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                 double t_max = 1e30);

}  // namespace pose_aware_depth
