#pragma once
// Sweet Home 3D furniture catalogues (.sh3f: a zip of OBJ + MTL + textures and a
// PluginFurnitureCatalog.properties), read in place. Debian's sweethome3d-furniture installs five of
// them in /usr/share/sweethome3d/furniture (docs/FURNISHED_ROOMS.md lists them with their licences).
//
// Units: the properties give centimetres; everything here is metres. A piece's local frame (the one
// asset_library.h normalises every model into): x along its width (left to right seen from the
// front), y along its depth with the FRONT facing -y, z up from its bottom (z = 0) to its height;
// the footprint is centred on x = y = 0. This is Sweet Home 3D's plan frame (x right, y toward the
// front, elevation up) with y negated, so that it is right-handed with z up like the world frame.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace pose_aware_depth {

/// A light of a lamp model (lightSourceX/Y/Z#N, lightSourceColor#N, lightSourceDiameter#N).
struct CatalogueLight {
  Eigen::Vector3d position_local = Eigen::Vector3d::Zero();  ///< m, in the piece's local frame
  Eigen::Vector3f colour = Eigen::Vector3f::Ones();          ///< sRGB in [0, 1] as written (#rrggbb)
  double diameter_m = 0.0;
};

/// One piece of a catalogue: what its properties say (name#N, category#N, model#N, ...).
struct CatalogueEntry {
  int catalogue = -1;       ///< index of the catalogue in the loaded list
  int number = 0;           ///< N of the "#N" keys
  std::string id;           ///< id#N, e.g. "Kator Legaz#futon-couch"
  std::string name;         ///< name#N (UTF-8), e.g. "Futon couch"
  std::string category;     ///< category#N, e.g. "Living room"
  std::string tags;         ///< tags#N, comma separated
  std::string creator;      ///< creator#N
  std::string model;        ///< model#N: the OBJ's member path in the zip
  double width_m = 0.0;     ///< along local x
  double depth_m = 0.0;     ///< along local y
  double height_m = 0.0;    ///< along local z
  double elevation_m = 0.0; ///< elevation#N: bottom above the floor (pieces hung on walls)
  /// dropOnTopElevation#N: height of the surface other pieces are put on (a table top, a shelf);
  /// < 0 when the catalogue gives none or -1.
  double drop_on_top_m = -1.0;
  bool door_or_window = false;
  bool movable = true;
  bool cut_out_shape = false;   ///< doorOrWindowCutOutShape#N given (arched and other shaped openings)
  double wall_thickness_m = -1.0;  ///< doorOrWindowWallThickness#N; < 0: not given
  double wall_distance_m = -1.0;   ///< doorOrWindowWallDistance#N (from the back); < 0: not given
  /// modelRotation#N: applied to the OBJ (Sweet Home 3D's y-up model space) before it is fitted to
  /// the size; identity when not given.
  Eigen::Matrix3d model_rotation = Eigen::Matrix3d::Identity();
  std::vector<CatalogueLight> lights;
};

struct CatalogueInfo {
  std::string path;         ///< the .sh3f file
  std::string file_name;    ///< its base name, e.g. "Scopia.sh3f"
  std::string id, name, description, version, provider;
  std::string license;      ///< license= of the catalogue (UTF-8), e.g. "Public domain"
};

struct Catalogue {
  CatalogueInfo info;
  std::vector<CatalogueEntry> entries;
  /// Entries left out with the reason ("name#12 (Foo): width#12 is not a number"), never fatal.
  std::vector<std::string> problems;
};

/// Reads the catalogue's properties (the models are loaded by asset_library.h). InputError naming
/// the file for a file that is missing, is not a zip, or holds no PluginFurnitureCatalog.properties.
Catalogue readCatalogue(const std::string& sh3f_path, int catalogue_index = 0);

/// The *.sh3f files in `dir`, sorted by name; empty when there are none or `dir` does not exist.
std::vector<std::string> findCatalogueFiles(const std::string& dir);

/// $PADEPTH_FURNITURE_DIR when set, otherwise /usr/share/sweethome3d/furniture.
std::string defaultCatalogueDirectory();

/// What to install when no catalogue is found: the Debian package and the apt-get line.
std::string catalogueInstallHint();

}  // namespace pose_aware_depth
