#include "scene_flags.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace cli {

void addSceneFlags(ArgParser& p) {
  p.option("scenes", "procedural|furniture",
           "rooms: procedural (boxes and cylinders, the default) or furniture (Sweet Home 3D catalogue models, "
           "docs/FURNISHED_ROOMS.md; needs the Debian package sweethome3d-furniture)",
           "procedural");
  p.option("furniture-dir", "DIR", "with --scenes furniture: folder of .sh3f catalogues (default: "
                                   "$PADEPTH_FURNITURE_DIR or /usr/share/sweethome3d/furniture)");
  p.option("furniture-density", "X", "with --scenes furniture: optional pieces per room, 0..3 (1 = default)", "1");
  p.option("furniture-people", "P", "with --scenes furniture: chance of 1-2 standing people per room, 0..1", "0.35");
}

SceneSourceKind sceneKindFromFlags(const ArgParser& p) {
  try {
    return parseSceneSourceKind(p.str("scenes"));
  } catch (const InputError& e) {
    throw UsageError(std::string("--scenes: ") + e.what());
  }
}

FurnishedScenesOptions furnitureOptionsFromFlags(const ArgParser& p) {
  FurnishedScenesOptions o;
  if (p.isSet("furniture-dir")) o.catalogue_dir = p.str("furniture-dir");
  o.params.density = p.num("furniture-density");
  o.params.people_probability = p.num("furniture-people");
  try {
    validateFurnitureParams(o.params);
  } catch (const InputError& e) {
    throw UsageError(std::string("--furniture-density / --furniture-people: ") + e.what());
  }
  return o;
}

std::shared_ptr<const FurnishedScenes> openFurnishedScenes(const FurnishedScenesOptions& options, bool quiet) {
  auto scenes = FurnishedScenes::open(options);
  if (!quiet) std::cerr << scenes->loadSummary() << "\n";
  return scenes;
}

SceneSource sceneSourceFor(SceneSourceKind kind, std::uint64_t seed, const SceneParams& params,
                           const std::shared_ptr<const FurnishedScenes>& furnished) {
  if (kind == SceneSourceKind::kFurniture) return [furnished, seed](int s) { return furnished->room(seed, s).proxy; };
  return [seed, params](int s) { return makeScene(seed, s, params); };
}

namespace {
struct ParamKey {
  const char* key;
  double FurnitureParams::*field;
};
const ParamKey kParamKeys[] = {
    {"furniture.density", &FurnitureParams::density},
    {"furniture.min_ceiling_m", &FurnitureParams::min_ceiling_m},
    {"furniture.max_ceiling_m", &FurnitureParams::max_ceiling_m},
    {"furniture.min_room_side_m", &FurnitureParams::min_room_side_m},
    {"furniture.max_room_side_m", &FurnitureParams::max_room_side_m},
    {"furniture.l_shape_fraction", &FurnitureParams::l_shape_fraction},
    {"furniture.two_rooms_fraction", &FurnitureParams::two_rooms_fraction},
    {"furniture.people_probability", &FurnitureParams::people_probability},
    {"furniture.max_windows_per_wall", &FurnitureParams::max_windows_per_wall},
};
std::string num17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}
}  // namespace

void recordSceneSource(SceneSourceKind kind, const FurnitureParams& params, PosePoolMeta* meta) {
  if (kind != SceneSourceKind::kFurniture) return;
  meta->set("scenes", "furniture");
  for (const ParamKey& k : kParamKeys) meta->set(k.key, num17(params.*(k.field)));
}

SceneSourceKind poolSceneSource(const PosePoolMeta& meta, FurnitureParams* params, const std::string& source) {
  const SceneSourceKind kind = parseSceneSourceKind(meta.get("scenes", "procedural"));
  for (const ParamKey& k : kParamKeys) {
    if (!meta.has(k.key)) continue;
    char* end = nullptr;
    const std::string v = meta.get(k.key);
    const double x = std::strtod(v.c_str(), &end);
    if (!end || *end != '\0' || v.empty()) throw InputError(source + ": metadata " + k.key + "=" + v + " is not a number");
    params->*(k.field) = x;
  }
  validateFurnitureParams(*params);
  return kind;
}

nlohmann::json furnitureMetaJson(const FurnishedScenes& scenes, const std::set<int>& models_used) {
  const AssetLibrary& lib = scenes.library();
  const FurnitureParams& p = scenes.params();
  nlohmann::json params = nlohmann::json::object();
  for (const ParamKey& k : kParamKeys) params[std::string(k.key).substr(10)] = p.*(k.field);
  nlohmann::json catalogues = nlohmann::json::array();
  for (const Catalogue& c : lib.catalogues)
    catalogues.push_back({{"file", c.info.file_name}, {"name", c.info.name}, {"version", c.info.version},
                          {"license", c.info.license}, {"provider", c.info.provider}});
  nlohmann::json skipped = nlohmann::json::array();
  for (const SkippedModel& s : lib.skipped)
    skipped.push_back({{"catalogue", s.catalogue}, {"name", s.name}, {"model", s.model}, {"reason", s.reason}});
  nlohmann::json used = nlohmann::json::array();
  for (const ModelCredit& c : scenes.credits(std::vector<int>(models_used.begin(), models_used.end())))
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

}  // namespace cli
}  // namespace pose_aware_depth
