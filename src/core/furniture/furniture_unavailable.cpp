// furnished_scenes.h in builds without Embree, Assimp or libzip (or not on amd64): every entry point
// says what to install. The only furniture source compiled in such a build.
#include <string>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"

namespace pose_aware_depth {

namespace {
[[noreturn]] void unavailable() {
  throw InputError(
      "furnished rooms (--scenes furniture) are not built into this pose_aware_depth: they need Embree 3 "
      "(amd64 only), Assimp and libzip. Install the Debian packages libembree-dev libassimp-dev libzip-dev "
      "sweethome3d-furniture (scripts/install_deps.sh) and rebuild");
}
}  // namespace

struct FurnishedScenes::Impl {};

bool furnishedScenesBuilt() { return false; }

FurnishedScenes::FurnishedScenes() = default;
FurnishedScenes::~FurnishedScenes() = default;
std::shared_ptr<const FurnishedScenes> FurnishedScenes::open(const FurnishedScenesOptions&) { unavailable(); }
const AssetLibrary& FurnishedScenes::library() const { unavailable(); }
const FurnitureParams& FurnishedScenes::params() const { unavailable(); }
const std::string& FurnishedScenes::catalogueDirectory() const { unavailable(); }
FurnishedRoom FurnishedScenes::room(std::uint64_t, int) const { unavailable(); }
std::shared_ptr<const FurnishedRoomScene> FurnishedScenes::prepare(const FurnishedRoom&) const { unavailable(); }
RenderedFrame FurnishedScenes::render(const FurnishedRoomScene&, const CameraIntrinsics&, const Eigen::Isometry3d&,
                                      const RenderOptions&, const FurnishedRenderOptions&) const {
  unavailable();
}
std::vector<ModelCredit> FurnishedScenes::credits(const std::vector<int>&) const { unavailable(); }
std::string FurnishedScenes::loadSummary() const { unavailable(); }
nlohmann::json FurnishedScenes::metaJson(const std::set<int>&) const { unavailable(); }

}  // namespace pose_aware_depth
