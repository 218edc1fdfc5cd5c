#pragma once
// Private to core/furniture: a catalogue's loaded models on disk, so that later processes read them
// instead of parsing every OBJ and decoding every texture again. One file per catalogue, named by a
// key over everything the result depends on (the .sh3f's path, size and modification time, its
// version property, the roles of its pieces, the loader's options and format); a changed catalogue,
// package or rule gives another key, so a stale file is never read. Written atomically (temporary
// file + rename); an unreadable or truncated file is ignored and rewritten.
#include <cstdint>
#include <string>
#include <vector>

#include "pose_aware_depth/core/furniture/asset_library.h"

namespace pose_aware_depth {
namespace furniture_detail {

/// The cache file of a catalogue in `dir`, or "" when the catalogue file cannot be stat'ed.
std::string assetCachePath(const std::string& dir, const Catalogue& catalogue, const AssetLibraryOptions& options);

/// Reads the models and skipped list of a catalogue; false when the file is absent or unusable.
/// Models get catalogue index `catalogue_index`.
bool readAssetCache(const std::string& path, int catalogue_index, std::vector<FurnitureModel>* models,
                    std::vector<SkippedModel>* skipped);

/// Writes them (errors are ignored: the cache only saves time).
void writeAssetCache(const std::string& path, const std::vector<const FurnitureModel*>& models,
                     const std::vector<SkippedModel>& skipped);

}  // namespace furniture_detail
}  // namespace pose_aware_depth
