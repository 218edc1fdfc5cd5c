// The --scenes words, the rooms' parameters and the models a room uses (furnished_scenes.h,
// furnished_room.h): built with or without the furnished rooms, since the tools parse and record them
// either way.
#include <set>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_room.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"

namespace pose_aware_depth {

SceneSourceKind parseSceneSourceKind(const std::string& word) {
  if (word == "procedural") return SceneSourceKind::kProcedural;
  if (word == "furniture") return SceneSourceKind::kFurniture;
  throw InputError("unknown scene source '" + word + "': expected procedural or furniture");
}

const char* sceneSourceKindName(SceneSourceKind kind) {
  return kind == SceneSourceKind::kFurniture ? "furniture" : "procedural";
}

void validateFurnitureParams(const FurnitureParams& p) {
  auto bad = [](const std::string& what) { throw InputError("furniture params: " + what); };
  if (!(p.density >= 0.0 && p.density <= 3.0)) bad("density must be in [0, 3]");
  if (!(p.min_ceiling_m >= 2.2) || !(p.max_ceiling_m >= p.min_ceiling_m) || !(p.max_ceiling_m <= 4.5))
    bad("ceiling heights must satisfy 2.2 <= min <= max <= 4.5 m");
  if (!(p.min_room_side_m >= 2.5) || !(p.max_room_side_m >= p.min_room_side_m) || !(p.max_room_side_m <= 12.0))
    bad("room sides must satisfy 2.5 <= min <= max <= 12 m");
  if (!(p.l_shape_fraction >= 0.0) || !(p.two_rooms_fraction >= 0.0) ||
      !(p.l_shape_fraction + p.two_rooms_fraction <= 1.0))
    bad("l_shape_fraction and two_rooms_fraction must be >= 0 with a sum <= 1");
  if (!(p.people_probability >= 0.0 && p.people_probability <= 1.0)) bad("people_probability must be in [0, 1]");
  if (!(p.max_windows_per_wall >= 0.0 && p.max_windows_per_wall <= 6.0)) bad("max_windows_per_wall must be in [0, 6]");
}

const std::vector<FurnitureParamField>& furnitureParamFields() {
  static const std::vector<FurnitureParamField> fields = {
      {"density", &FurnitureParams::density},
      {"min_ceiling_m", &FurnitureParams::min_ceiling_m},
      {"max_ceiling_m", &FurnitureParams::max_ceiling_m},
      {"min_room_side_m", &FurnitureParams::min_room_side_m},
      {"max_room_side_m", &FurnitureParams::max_room_side_m},
      {"l_shape_fraction", &FurnitureParams::l_shape_fraction},
      {"two_rooms_fraction", &FurnitureParams::two_rooms_fraction},
      {"people_probability", &FurnitureParams::people_probability},
      {"max_windows_per_wall", &FurnitureParams::max_windows_per_wall},
  };
  return fields;
}

std::vector<int> modelsUsed(const FurnishedRoom& room) {
  std::set<int> s;
  for (const PlacedPiece& p : room.pieces) s.insert(p.model);
  return std::vector<int>(s.begin(), s.end());
}

}  // namespace pose_aware_depth
