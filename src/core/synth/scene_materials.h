#pragma once
// Private to the generator: draws a procedural Material for a surface role (floor, wall, wood, ...).
#include "pose_aware_depth/core/synth/scene.h"
#include "scene_rng.h"

namespace pose_aware_depth {
namespace scene_detail {

enum class MaterialRole { kFloor, kCeiling, kWall, kAccentWall, kWood, kFabric, kPainted, kMetal, kObject, kArt };

Material drawMaterial(MaterialRole role, SceneRng* rng);

}  // namespace scene_detail
}  // namespace pose_aware_depth
