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
std::string num17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}
}  // namespace

void recordSceneSource(SceneSourceKind kind, const FurnitureParams& params, PosePoolMeta* meta) {
  if (kind != SceneSourceKind::kFurniture) return;
  meta->set("scenes", "furniture");
  for (const FurnitureParamField& f : furnitureParamFields())
    meta->set(std::string("furniture.") + f.name, num17(params.*(f.field)));
}

SceneSourceKind poolSceneSource(const PosePoolMeta& meta, FurnitureParams* params, const std::string& source) {
  const SceneSourceKind kind = parseSceneSourceKind(meta.get("scenes", "procedural"));
  for (const FurnitureParamField& f : furnitureParamFields()) {
    const std::string key = std::string("furniture.") + f.name;
    if (!meta.has(key)) continue;
    char* end = nullptr;
    const std::string v = meta.get(key);
    const double x = std::strtod(v.c_str(), &end);
    if (!end || *end != '\0' || v.empty()) throw InputError(source + ": metadata " + key + "=" + v + " is not a number");
    params->*(f.field) = x;
  }
  validateFurnitureParams(*params);
  return kind;
}

}  // namespace cli
}  // namespace pose_aware_depth
