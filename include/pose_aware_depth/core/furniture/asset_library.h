#pragma once
// The furniture models of a set of catalogues, loaded once per process: meshes fitted to their
// catalogue size in the piece's local frame (catalogue.h), materials and textures. A model that does
// not load (a damaged zip member, a mesh with no faces, non-finite vertices, a texture that does not
// decode, a catalogue size above the limit) is skipped and listed with its name and the reason; it is
// never fatal. Pieces of roles the composer never uses (FurnitureRole::kExcluded) are not loaded.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pose_aware_depth/core/furniture/catalogue.h"
#include "pose_aware_depth/core/furniture/furniture_role.h"

namespace pose_aware_depth {

/// 8-bit sRGB texture, RGBA, rows top to bottom (v = 0 is the image's bottom row, as in OBJ).
struct ModelTexture {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;
  bool has_alpha = false;  ///< some texel has alpha < 128: the material is alpha-tested
};

struct ModelMaterial {
  std::string name;
  Eigen::Vector3f diffuse = Eigen::Vector3f::Constant(0.6f);  ///< linear RGB albedo (untextured)
  Eigen::Vector3f specular = Eigen::Vector3f::Zero();         ///< linear RGB
  float shininess = 32.0f;
  float opacity = 1.0f;  ///< MTL d; below 0.5 the surface is glass and rays pass it
  int texture = -1;      ///< index into FurnitureModel::textures (replaces diffuse), -1: none
};

/// Triangles of one material. positions: x, y, z per vertex (local frame, m) followed by one padding
/// float (Embree reads vertices 16 bytes at a time); normals: x, y, z per vertex, or empty (flat
/// shading); uvs: u, v per vertex, or empty.
struct ModelMesh {
  std::vector<float> positions;
  std::vector<float> normals;
  std::vector<float> uvs;
  std::vector<std::uint32_t> indices;  ///< 3 per triangle
  int material = 0;
  std::size_t vertexCount() const { return positions.size() / 3; }
  std::size_t triangleCount() const { return indices.size() / 3; }
};

struct FurnitureModel {
  int catalogue = -1;  ///< index into AssetLibrary::catalogues
  int entry = -1;      ///< index into that catalogue's entries
  FurnitureRole role = FurnitureRole::kExcluded;
  double support_top_m = -1.0;  ///< furnitureSupportTop, or < 0 when nothing is put on it
  std::vector<ModelMesh> meshes;
  std::vector<ModelMaterial> materials;
  std::vector<ModelTexture> textures;
  std::size_t triangles = 0;
  int missing_textures = 0;  ///< map_Kd files the catalogue does not ship (the MTL colour is used)
};

struct SkippedModel {
  std::string catalogue;  ///< file name of the catalogue
  std::string name;       ///< name#N of the piece (or the catalogue's own name for a whole catalogue)
  std::string model;      ///< model#N path (empty for a whole catalogue)
  std::string reason;
};

struct AssetLibraryOptions {
  int threads = 0;                ///< loader threads; 0 = hardware concurrency (result independent of it)
  int max_texture_px = 256;       ///< textures are reduced (INTER_AREA) to at most this many pixels a side
  double max_piece_size_m = 6.0;  ///< a catalogue width, depth or height above this skips the model
  std::size_t max_triangles = 400000;  ///< more triangles skip the model
  /// Folder of the model cache (one file per catalogue, keyed by the catalogue file, its version,
  /// its pieces' roles and these options); empty: no cache. defaultFurnitureCacheDirectory() is what
  /// the tools use.
  std::string cache_dir;
};

/// $PADEPTH_FURNITURE_CACHE ("off": none), else $XDG_CACHE_HOME/pose_aware_depth/furniture, else
/// $HOME/.cache/pose_aware_depth/furniture; "" when none applies.
std::string defaultFurnitureCacheDirectory();

struct AssetLibrary {
  std::vector<Catalogue> catalogues;
  std::vector<FurnitureModel> models;  ///< in catalogue order, then entry order
  std::vector<SkippedModel> skipped;   ///< in the same order
  int excluded = 0;                    ///< pieces not loaded because no room uses their role
  int cached_catalogues = 0;           ///< catalogues whose models came from the cache
  double load_seconds = 0.0;

  const CatalogueEntry& entry(const FurnitureModel& m) const {
    return catalogues[static_cast<std::size_t>(m.catalogue)].entries[static_cast<std::size_t>(m.entry)];
  }
  const CatalogueInfo& catalogueOf(const FurnitureModel& m) const {
    return catalogues[static_cast<std::size_t>(m.catalogue)].info;
  }
  /// Indices into models with this role, in library order.
  std::vector<int> modelsWithRole(FurnitureRole role) const;
};

/// Loads every usable model of the catalogues. A catalogue that cannot be opened is listed in
/// `skipped` (model empty) and the others still load. InputError when no catalogue yields a model,
/// naming the files and catalogueInstallHint().
AssetLibrary loadAssetLibrary(const std::vector<std::string>& sh3f_paths, const AssetLibraryOptions& options = {});

/// Loads one model of an open catalogue (what loadAssetLibrary does per entry). Returns false with
/// *reason set when the model is skipped.
bool loadFurnitureModel(const Catalogue& catalogue, int entry_index, const AssetLibraryOptions& options,
                        FurnitureModel* out, std::string* reason);

}  // namespace pose_aware_depth
