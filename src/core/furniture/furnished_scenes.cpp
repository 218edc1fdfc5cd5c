// The tools' entry to furnished rooms (furnished_scenes.h), in builds with Embree, Assimp and libzip.
#include "pose_aware_depth/core/furniture/furnished_scenes.h"

#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

struct FurnishedScenes::Impl {
  std::string dir;
  FurnitureParams params;
  AssetLibrary library;
  std::unique_ptr<FurnitureRenderer> renderer;
};

bool furnishedScenesBuilt() { return true; }

FurnishedScenes::FurnishedScenes() : impl_(new Impl) {}
FurnishedScenes::~FurnishedScenes() = default;

std::shared_ptr<const FurnishedScenes> FurnishedScenes::open(const FurnishedScenesOptions& options) {
  validateFurnitureParams(options.params);
  std::shared_ptr<FurnishedScenes> s(new FurnishedScenes);
  s->impl_->dir = options.catalogue_dir.empty() ? defaultCatalogueDirectory() : options.catalogue_dir;
  s->impl_->params = options.params;
  const std::vector<std::string> files = findCatalogueFiles(s->impl_->dir);
  if (files.empty())
    throw InputError("no Sweet Home 3D furniture catalogue (*.sh3f) in " + s->impl_->dir + ": " + catalogueInstallHint());
  AssetLibraryOptions lo = options.library;
  if (lo.cache_dir.empty()) lo.cache_dir = defaultFurnitureCacheDirectory();
  s->impl_->library = loadAssetLibrary(files, lo);
  s->impl_->renderer.reset(new FurnitureRenderer(s->impl_->library));
  return s;
}

const AssetLibrary& FurnishedScenes::library() const { return impl_->library; }
const FurnitureParams& FurnishedScenes::params() const { return impl_->params; }
const std::string& FurnishedScenes::catalogueDirectory() const { return impl_->dir; }

FurnishedRoom FurnishedScenes::room(std::uint64_t seed, int scene_id) const {
  return composeFurnishedRoom(impl_->library, seed, scene_id, impl_->params);
}

std::shared_ptr<const FurnishedRoomScene> FurnishedScenes::prepare(const FurnishedRoom& room) const {
  return impl_->renderer->prepare(room);
}

RenderedFrame FurnishedScenes::render(const FurnishedRoomScene& scene, const CameraIntrinsics& k,
                                      const Eigen::Isometry3d& T, const RenderOptions& o,
                                      const FurnishedRenderOptions& fo) const {
  return impl_->renderer->render(scene, k, T, o, fo);
}

std::vector<ModelCredit> FurnishedScenes::credits(const std::vector<int>& models) const {
  std::vector<ModelCredit> out;
  const AssetLibrary& lib = impl_->library;
  for (int m : models) {
    if (m < 0 || m >= static_cast<int>(lib.models.size())) continue;
    const FurnitureModel& fm = lib.models[static_cast<std::size_t>(m)];
    const CatalogueEntry& e = lib.entry(fm);
    const CatalogueInfo& c = lib.catalogueOf(fm);
    out.push_back({m, e.name, c.file_name, e.creator, c.license});
  }
  return out;
}

std::string FurnishedScenes::loadSummary() const {
  const AssetLibrary& lib = impl_->library;
  std::size_t triangles = 0;
  for (const FurnitureModel& m : lib.models) triangles += m.triangles;
  std::ostringstream o;
  o << "furniture: " << lib.models.size() << " models (" << triangles / 1000 << " k triangles) from "
    << lib.catalogues.size() << " catalogues in " << impl_->dir << ", " << lib.skipped.size() << " skipped, "
    << lib.excluded << " not used indoors, loaded in " << lib.load_seconds << " s ("
    << lib.cached_catalogues << " of " << lib.catalogues.size() << " catalogues from the cache)";
  return o.str();
}

nlohmann::json FurnishedScenes::metaJson(const std::set<int>& models_used) const {
  const AssetLibrary& lib = impl_->library;
  nlohmann::json params = nlohmann::json::object();
  for (const FurnitureParamField& f : furnitureParamFields()) params[f.name] = impl_->params.*(f.field);
  nlohmann::json catalogues = nlohmann::json::array();
  for (const Catalogue& c : lib.catalogues)
    catalogues.push_back({{"file", c.info.file_name}, {"name", c.info.name}, {"version", c.info.version},
                          {"license", c.info.license}, {"provider", c.info.provider}});
  nlohmann::json skipped = nlohmann::json::array();
  for (const SkippedModel& s : lib.skipped)
    skipped.push_back({{"catalogue", s.catalogue}, {"name", s.name}, {"model", s.model}, {"reason", s.reason}});
  nlohmann::json used = nlohmann::json::array();
  for (const ModelCredit& c : credits(std::vector<int>(models_used.begin(), models_used.end())))
    used.push_back({{"name", c.name}, {"catalogue", c.catalogue}, {"creator", c.creator}, {"license", c.license},
                    {"model", lib.entry(lib.models[static_cast<std::size_t>(c.model)]).model}});
  return {{"params", params},
          {"catalogues", catalogues},
          {"models_loaded", lib.models.size()},
          {"models_skipped", skipped},
          {"models_used", used},
          {"attribution", "Furniture models from the Sweet Home 3D catalogues of the Debian package "
                          "sweethome3d-furniture; each model's creator and licence are listed in models_used "
                          "(CC-BY 3.0 models need this attribution when the images are shared)"}};
}

}  // namespace pose_aware_depth
