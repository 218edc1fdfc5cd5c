// Roles of catalogue pieces (furniture_role.h). The rules read the English names, tags and
// categories of the Sweet Home 3D catalogues; a piece matching none falls back on its size.
#include "pose_aware_depth/core/furniture/furniture_role.h"

#include <algorithm>
#include <cctype>
#include <initializer_list>
#include <string>

namespace pose_aware_depth {
namespace {

std::string lower(const std::string& s) {
  std::string out = s;
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// True when `text` holds one of the words (as substrings: "bookcase" matches "case").
bool any(const std::string& text, std::initializer_list<const char*> words) {
  for (const char* w : words)
    if (text.find(w) != std::string::npos) return true;
  return false;
}

}  // namespace

const char* furnitureRoleName(FurnitureRole role) {
  switch (role) {
    case FurnitureRole::kExcluded: return "excluded";
    case FurnitureRole::kWindow: return "window";
    case FurnitureRole::kDoor: return "door";
    case FurnitureRole::kBed: return "bed";
    case FurnitureRole::kSofa: return "sofa";
    case FurnitureRole::kArmchair: return "armchair";
    case FurnitureRole::kChair: return "chair";
    case FurnitureRole::kTable: return "table";
    case FurnitureRole::kCoffeeTable: return "coffee_table";
    case FurnitureRole::kStorage: return "storage";
    case FurnitureRole::kKitchenUnit: return "kitchen_unit";
    case FurnitureRole::kWallCabinet: return "wall_cabinet";
    case FurnitureRole::kBathroomUnit: return "bathroom_unit";
    case FurnitureRole::kPlant: return "plant";
    case FurnitureRole::kRug: return "rug";
    case FurnitureRole::kCeilingLamp: return "ceiling_lamp";
    case FurnitureRole::kFloorLamp: return "floor_lamp";
    case FurnitureRole::kWallItem: return "wall_item";
    case FurnitureRole::kSmallObject: return "small_object";
    case FurnitureRole::kFloorObject: return "floor_object";
    case FurnitureRole::kPerson: return "person";
    case FurnitureRole::kCount: break;
  }
  return "unknown";
}

bool indoorCategory(const CatalogueEntry& e) {
  const std::string cat = lower(e.category);
  return cat != "exterior" && cat != "vehicles" && cat != "staircases";
}

FurnitureRole classifyFurniture(const CatalogueEntry& e) {
  using R = FurnitureRole;
  const std::string cat = lower(e.category), name = lower(e.name), tags = lower(e.tags);
  const std::string text = name + " | " + tags;
  const double w = e.width_m, d = e.depth_m, h = e.height_m, el = e.elevation_m;
  const double largest = std::max({w, d, h});
  const double footprint_max = std::max(w, d);

  if (!indoorCategory(e)) return R::kExcluded;
  if (largest > 4.0 || h > 2.6) return R::kExcluded;  // containers, escalators, horses and the like

  if (e.door_or_window || cat == "doors and windows") {
    if (any(name, {"garage", "elevator", "shutter", "blind", "screen door"})) return R::kExcluded;
    if (e.cut_out_shape && any(name, {"arched"})) return R::kExcluded;  // the opening is not a rectangle
    if (any(name, {"window"})) return R::kWindow;
    if (any(name, {"door"})) return R::kDoor;
    return R::kExcluded;
  }
  if (cat == "characters") {
    if (any(tags, {"people", "human"})) {
      if (any(name, {"sitting", "lying"})) return R::kExcluded;  // they need a seat or a bed
      return R::kPerson;
    }
    return h < 0.8 ? R::kFloorObject : R::kExcluded;  // pets; not horses
  }
  if (cat == "lights") {
    if (any(text, {"outdoor", "exterior", "street", "park light", "porch", "flashlight"})) return R::kExcluded;
    if (any(text, {"ceiling", "pendant", "chandelier", "hanging", "fluorescent light"})) return R::kCeilingLamp;
    if (el > 0.5) return R::kWallItem;  // wall lights, track lights, spotlights
    if (h >= 1.2) return R::kFloorLamp;
    return R::kSmallObject;  // desk lamps, candles, lanterns
  }
  if (any(text, {"rug", "carpet", "bathmat", "doormat", "tatami"}) && h < 0.08) return R::kRug;
  if (any(name, {"curtain", "fence", "railing", "clothes hanger", "coathanger"})) return R::kExcluded;
  if (any(name, {"ceiling fan"})) return R::kCeilingLamp;
  if (any(name, {"smoke detector", "cctv", "surveillance"})) return R::kExcluded;

  // Hung on walls: given an elevation and thin, or explicitly wall pieces.
  if (cat == "kitchen" && el >= 1.2 && any(text, {"cabinet", "cupboard", "hood"})) return R::kWallCabinet;
  if (el > 0.1 && d < 0.3 && !any(name, {"lavatory", "washbasin"})) return R::kWallItem;
  if (any(name, {"wall flat tv", "wall socket", "wall double socket", "radiator"})) return R::kWallItem;

  if (any(name, {"bedside", "nightstand"}) || any(tags, {"nightstand"})) return R::kStorage;
  if ((any(name, {"bed", "crib", "futon"}) && !any(name, {"futon couch", "bench", "flower"})) && h >= 0.15)
    return R::kBed;
  if (any(text, {"sofa", "couch"}) && footprint_max > 1.2) return R::kSofa;
  if (any(name, {"armchair", "puff", "rocking", "ryokan"})) return R::kArmchair;
  if (any(text, {"chair", "stool", "seat"}) && footprint_max < 0.9 && h > 0.4) return R::kChair;
  if (any(name, {"coffee table"}) || (any(name, {"table"}) && h < 0.56 && h > 0.3 && footprint_max > 0.6 &&
                                      !any(name, {"children"})))
    return R::kCoffeeTable;
  if (any(name, {"table", "desk"}) && !any(name, {"tennis", "pool", "football", "changing", "dressing",
                                                  "technical", "bedside", "tablecloth x"}) &&
      h >= 0.6 && h <= 1.1 && footprint_max >= 0.6)
    return R::kTable;
  if (cat == "bathroom" && any(name, {"bath", "toilet", "bidet", "basin", "vanity", "lavatory", "shower stall",
                                      "urinal"}) && h > 0.3)
    return R::kBathroomUnit;
  if (cat == "kitchen" && h >= 0.6 && d >= 0.35 && footprint_max >= 0.4 &&
      any(text, {"cabinet", "cupboard", "fridge", "refrigerator", "freezer", "oven", "stove", "cooker", "sink",
                 "washing", "dryer", "island", "appliance"}))
    return R::kKitchenUnit;
  if (any(text, {"wardrobe", "closet", "cupboard", "bookcase", "bookshelf", "shelves", "shelf", "cabinet",
                 "dresser", "chest", "drawer", "tv stand", "television", "fireplace", "piano", "safe",
                 "white board", "clothes rack", "water heater", "furnace", "water cooler", "living room"}) &&
      h >= 0.4)
    return R::kStorage;
  if (any(text, {"plant", "ficus", "yucca", "bonsai", "orchid", "flower", "tulip", "lily", "spathiphyllum",
                 "cactus", "bamboo", "christmas tree", "succulent"})) {
    return (h > 0.6 || footprint_max > 0.5) ? R::kPlant : R::kSmallObject;
  }
  if (footprint_max <= 0.6 && h <= 0.6) return R::kSmallObject;
  if (footprint_max <= 2.5 && h <= 2.3) return R::kFloorObject;
  return R::kExcluded;
}

bool furnitureSupportTop(const CatalogueEntry& e, FurnitureRole role, double* top_m) {
  using R = FurnitureRole;
  const bool support_role = role == R::kTable || role == R::kCoffeeTable || role == R::kStorage ||
                            role == R::kKitchenUnit || role == R::kBathroomUnit;
  if (!support_role) return false;
  double top = e.drop_on_top_m;
  if (!(top > 0.0)) {
    // Tables, low storage and kitchen units without a given surface: their top (high wardrobes excepted).
    if (role == R::kTable || role == R::kCoffeeTable || ((role == R::kStorage || role == R::kKitchenUnit) &&
                                                         e.height_m <= 1.2))
      top = e.height_m;
    else
      return false;
  }
  // Surfaces below 25 cm (a shelf at the floor) or over 1.6 m are not where things are put.
  if (top < 0.25 || top > 1.6 || top > e.height_m + 1e-6) return false;
  *top_m = top;
  return true;
}

}  // namespace pose_aware_depth
