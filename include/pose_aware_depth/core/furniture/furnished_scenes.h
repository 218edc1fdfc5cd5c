#pragma once
// Furnished rooms as the tools use them (`padepth synth|poses|synth-bag --scenes furniture`, the live
// synthetic camera's `scenes` parameter): the catalogues loaded once, rooms composed by scene id,
// their Embree scenes and frames. This header and its entry points exist in every build; a build
// without Embree, Assimp and libzip (or not on amd64) answers FurnishedScenes::open() with an
// InputError naming the Debian packages, and nothing else changes.
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pose_aware_depth/core/furniture/asset_library.h"
#include "pose_aware_depth/core/furniture/furnished_render.h"
#include "pose_aware_depth/core/furniture/furnished_room.h"

namespace pose_aware_depth {

/// True when this build has the furnished rooms.
bool furnishedScenesBuilt();

/// "procedural" or "furniture" (the --scenes words); InputError listing them for any other word.
enum class SceneSourceKind { kProcedural, kFurniture };
SceneSourceKind parseSceneSourceKind(const std::string& word);
const char* sceneSourceKindName(SceneSourceKind kind);

struct FurnishedScenesOptions {
  std::string catalogue_dir;  ///< folder of .sh3f files; empty: defaultCatalogueDirectory()
  FurnitureParams params;
  AssetLibraryOptions library;
};

/// Who made a model and under which licence (dataset meta.json, docs/FURNISHED_ROOMS.md).
struct ModelCredit {
  int model = -1;
  std::string name, catalogue, creator, license;
};

class FurnishedScenes {
 public:
  /// Loads every catalogue of the folder. InputError (a tool's exit 1) when the build has no
  /// furnished rooms (naming libembree-dev libassimp-dev libzip-dev), when the folder holds no
  /// catalogue (naming sweethome3d-furniture) or when no model loads.
  static std::shared_ptr<const FurnishedScenes> open(const FurnishedScenesOptions& options);
  ~FurnishedScenes();

  const AssetLibrary& library() const;
  const FurnitureParams& params() const;
  const std::string& catalogueDirectory() const;

  /// The room of (seed, scene_id) (composeFurnishedRoom).
  FurnishedRoom room(std::uint64_t seed, int scene_id) const;
  std::shared_ptr<const FurnishedRoomScene> prepare(const FurnishedRoom& room) const;
  RenderedFrame render(const FurnishedRoomScene& scene, const CameraIntrinsics& intrinsics,
                       const Eigen::Isometry3d& T_world_cam, const RenderOptions& options = {},
                       const FurnishedRenderOptions& furnished_options = {}) const;

  /// Credits of these models (indices into library().models), in the given order.
  std::vector<ModelCredit> credits(const std::vector<int>& models) const;
  /// One line: models loaded, catalogues, skipped models, seconds.
  std::string loadSummary() const;
  /// A dataset's meta.json "furniture" object: the rooms' parameters, the catalogues with their
  /// licences, models loaded and skipped (with the reason), and every model in `models_used` with
  /// its name, catalogue, creator and licence (the attribution CC-BY models need).
  nlohmann::json metaJson(const std::set<int>& models_used) const;

 private:
  FurnishedScenes();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pose_aware_depth
