#pragma once
// What a catalogue piece is for in a generated room, from its category, name, tags, size and
// elevation (the catalogues carry no finer type). The room composer (furnished_room.h) places each
// role its own way: against walls, around tables, on supports, hung on walls or from the ceiling.
#include <string>

#include "pose_aware_depth/core/furniture/catalogue.h"

namespace pose_aware_depth {

enum class FurnitureRole {
  kExcluded = 0,   ///< not used indoors: exterior, vehicles, staircases, outdoor lights, too large
  kWindow,         ///< in an exterior wall opening at its catalogue elevation
  kDoor,           ///< in a wall opening from the floor
  kBed,            ///< head against a wall
  kSofa,           ///< back against a wall
  kArmchair,       ///< near a sofa or coffee table, or against a wall
  kChair,          ///< around a table or at a desk
  kTable,          ///< dining table in the open, or desk against a wall (tables 0.6-0.95 m high)
  kCoffeeTable,    ///< low table in front of a sofa
  kStorage,        ///< wardrobes, bookcases, cabinets, dressers, TV stands: back against a wall
  kKitchenUnit,    ///< floor-standing kitchen units and appliances, in runs along a wall
  kWallCabinet,    ///< upper kitchen cabinets, hoods: hung on a wall at their elevation
  kBathroomUnit,   ///< baths, toilets, basins, showers: against a wall
  kPlant,          ///< floor plants in corners and beside furniture
  kRug,            ///< flat on the floor, under tables and in front of sofas
  kCeilingLamp,    ///< hung from the ceiling (its light lights the room)
  kFloorLamp,      ///< standing lamp beside sofas and beds
  kWallItem,       ///< switches, sockets, pictures, radiators, wall TVs: on a wall at their elevation
  kSmallObject,    ///< put on tables, shelves, counters at their dropOnTopElevation
  kFloorObject,    ///< boxes, toys, bins, sports gear: on free floor near walls
  kPerson,         ///< standing people and mannequins
  kCount
};

/// "bed", "small_object", ... (for reports and docs).
const char* furnitureRoleName(FurnitureRole role);

/// False for the categories no room uses (exterior, vehicles, staircases).
bool indoorCategory(const CatalogueEntry& entry);

/// The role of an entry. Deterministic: a function of the entry's text fields and sizes only.
FurnitureRole classifyFurniture(const CatalogueEntry& entry);

/// True for roles whose pieces others are put on (tables, storage, kitchen units, ...), when the
/// entry also has a usable top: dropOnTopElevation, or its height for tables and units without one.
/// *top_m gets the height of that surface above the piece's bottom.
bool furnitureSupportTop(const CatalogueEntry& entry, FurnitureRole role, double* top_m);

}  // namespace pose_aware_depth
