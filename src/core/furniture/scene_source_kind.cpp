// The --scenes words (furnished_scenes.h); built with or without the furnished rooms.
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"

namespace pose_aware_depth {

SceneSourceKind parseSceneSourceKind(const std::string& word) {
  if (word == "procedural") return SceneSourceKind::kProcedural;
  if (word == "furniture") return SceneSourceKind::kFurniture;
  throw InputError("scenes: unknown scene source '" + word + "' (expected procedural or furniture)");
}

const char* sceneSourceKindName(SceneSourceKind kind) {
  return kind == SceneSourceKind::kFurniture ? "furniture" : "procedural";
}

}  // namespace pose_aware_depth
