#pragma once
// Private to core/furniture: one catalogue model through Assimp, reading the OBJ, its MTL and
// textures from the open zip (an Assimp::IOSystem over ZipArchive, so that mtllib and map_Kd
// resolve inside the catalogue).
#include <string>

#include "pose_aware_depth/core/furniture/asset_library.h"
#include "zip_archive.h"

namespace pose_aware_depth {
namespace furniture_detail {

bool loadModelFromZip(const ZipArchive& zip, const CatalogueEntry& entry, const AssetLibraryOptions& options,
                      FurnitureModel* out, std::string* reason);

}  // namespace furniture_detail
}  // namespace pose_aware_depth
