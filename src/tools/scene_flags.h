#pragma once
// The --scenes flag and the furnished-room flags, shared by the verbs that generate rooms
// (`padepth poses`, `synth`, `synth-bag`): procedural rooms (scene.h) or rooms furnished with
// catalogue models (furnished_scenes.h), and how a pose pool records which.
#include <memory>
#include <string>

#include "cli.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"
#include "pose_aware_depth/core/synth/pose_presets.h"

namespace pose_aware_depth {
namespace cli {

/// Declares --scenes, --furniture-dir, --furniture-density and --furniture-people.
void addSceneFlags(ArgParser& parser);

/// --scenes as given; UsageError (exit 2) for any word but procedural and furniture.
SceneSourceKind sceneKindFromFlags(const ArgParser& parser);

/// The furnished-room options of the flags (catalogue folder, density, people); UsageError for
/// values out of range.
FurnishedScenesOptions furnitureOptionsFromFlags(const ArgParser& parser);

/// Opens the catalogues (InputError, exit 1, naming the Debian package when they are missing or
/// the build has no furnished rooms) and prints its one-line summary to stderr unless quiet.
std::shared_ptr<const FurnishedScenes> openFurnishedScenes(const FurnishedScenesOptions& options, bool quiet);

/// The rooms of the pose presets: procedural (makeScene) or the furnished rooms' proxies.
SceneSource sceneSourceFor(SceneSourceKind kind, std::uint64_t seed, const SceneParams& params,
                           const std::shared_ptr<const FurnishedScenes>& furnished);

/// Records the scene source in a pose pool's metadata (scenes=furniture and furniture.* keys; nothing
/// for procedural rooms, so their pools stay as they were).
void recordSceneSource(SceneSourceKind kind, const FurnitureParams& params, PosePoolMeta* meta);
/// The scene source a pool records (procedural when it records none) and its furniture params.
SceneSourceKind poolSceneSource(const PosePoolMeta& meta, FurnitureParams* params, const std::string& source);

}  // namespace cli
}  // namespace pose_aware_depth
