#pragma once
// Private to the room generator (makeScene): the Builder that lays out one room, and the footprint
// helpers its parts share. The generator is split by concern (scene_generator.cpp: the room, its
// walls, wall items and lights; scene_furniture.cpp: the furniture; scene_realism.cpp: the realism
// options), and this header is what they share. Every draw comes from the Builder's SceneRng in a
// fixed order (see scene_generator.cpp).
#include <vector>

#include <Eigen/Geometry>

#include "pose_aware_depth/core/synth/scene.h"
#include "scene_materials.h"
#include "scene_rng.h"

namespace pose_aware_depth {
namespace scene_detail {

using Box2 = Eigen::AlignedBox2d;
using Box3 = Eigen::AlignedBox3d;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;

/// One of the four walls of the main rectangle: 0: x = -lx/2, 1: x = +lx/2, 2: y = -ly/2, 3: y = +ly/2.
struct Side {
  int axis;         ///< the wall is at coordinate `coord` along this axis
  double coord;
  double lo, hi;    ///< extent along the other horizontal axis
  int inward_sign;  ///< room side along `axis`
};

Side mainSide(int side, double lx, double ly);
/// A 3D box from a footprint rectangle and a z range.
Box3 boxFrom(const Box2& f, double z0, double z1);
/// Footprint of a piece standing against wall `s`: `along` centred at position a along the wall,
/// `depth` into the room, starting `gap` from the wall.
Box2 againstWall(const Side& s, double a, double along, double depth, double gap = 0.0);
bool overlaps2(const Box2& a, const Box2& b, double gap);
bool overlaps3(const Box3& a, const Box3& b);

class Builder {
 public:
  Builder(Scene* scene, SceneRng* rng) : s_(*scene), rng_(*rng) {}

  void build();

 private:
  struct Alcove {
    int side;
    double a0, a1;  ///< extent along the wall
    double depth;
    bool doorway;
  };

  int addMaterial(const Material& m);
  int addMaterial(MaterialRole role);
  void makeRoomMaterials();

  int sideWallMaterial(int side) const { return side == accent_side_ ? accent_material_ : wall_material_; }

  void makeAlcovesAndWalls();
  void makeSkirting();

  // ---- furniture -------------------------------------------------------------------------------

  bool reserve(const Box2& f, double gap);

  void addBox(const Box2& f, double z0, double z1, int mat) { s_.boxes.push_back(SceneBox{boxFrom(f, z0, z1), mat}); }
  void addBox(const Box3& b, int mat) { s_.boxes.push_back(SceneBox{b, mat}); }
  void addCylinder(const V2& c, double r, double z0, double z1, int mat) {
    s_.cylinders.push_back(SceneCylinder{c, r, z0, z1, mat});
  }
  int smallMaterial() { return small_[rng_.integer(0, static_cast<int>(small_.size()) - 1)]; }

  void objectsOn(const Box2& top, double z, int max_count, double max_height);
  Box2 freeFootprint(double sx, double sy, double wall_gap);
  Box2 wallFootprint(double along, double depth, int* side_out, double gap = 0.0);
  bool table(bool against_wall);
  void chairBeside(const Box2& table);
  bool bed();
  bool shelf();
  bool cabinet();
  bool sofa();
  bool roundTable();
  bool pillar();
  bool plant();
  bool lamp();
  bool bin();
  void rug();
  void makeFurniture();

  // ---- things on the walls ---------------------------------------------------------------------

  void makeWallItems();

  // ---- realism options (SceneParams::realism) ----------------------------------------------------

  void reseed(int bit);
  void realisticMaterials();
  bool placeFree(double sx, double sy, double wall_gap, double gap, Box2* f);
  void thinStructures();
  void clutter();

  // ---- lights ------------------------------------------------------------------------------------

  void makeLights();

  Scene& s_;
  SceneRng& rng_;
  double lx_ = 0, ly_ = 0;
  Box2 main_;
  std::vector<Alcove> alcoves_;
  std::vector<Box2> footprints_;
  double occupied_area_ = 0.0;
  int wall_material_ = 0, accent_material_ = 0, accent_side_ = -1;
  int wood_ = 0, wood2_ = 0, fabric_ = 0, fabric2_ = 0, painted_ = 0, metal_ = 0, door_ = 0;
  std::vector<int> small_, art_;
};

}  // namespace scene_detail
}  // namespace pose_aware_depth
