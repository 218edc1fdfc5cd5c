#pragma once
// Fixtures of the furniture tests (header-only, core layer): small Sweet Home 3D catalogues written
// as real zip files with libzip (a box OBJ, its MTL and a PNG texture per piece, and the catalogue's
// properties), and in-memory libraries of box models with one entry per role, so that the tests
// never depend on the catalogues installed on the machine.
#include <unistd.h>
#include <zip.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../../common/scratch_dir.h"
#include "pose_aware_depth/core/furniture/asset_library.h"

namespace pose_aware_depth {
namespace furniture_test {

namespace fs = std::filesystem;

/// An empty scratch folder, removed when the test process ends (../../common/scratch_dir.h).
inline std::string scratch(const std::string& tag) { return test_scratch::scratchDir("furniture_" + tag); }

/// Writes a zip with these members (name -> bytes).
inline void writeZip(const std::string& path, const std::map<std::string, std::string>& members) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  ASSERT_NE(z, nullptr) << path;
  for (const auto& m : members) {
    // libzip keeps the buffer until zip_close: give it a copy it frees.
    void* copy = std::malloc(m.second.size() + 1);
    std::memcpy(copy, m.second.data(), m.second.size());
    zip_source_t* s = zip_source_buffer(z, copy, m.second.size(), 1);
    ASSERT_NE(s, nullptr);
    ASSERT_GE(zip_file_add(z, m.first.c_str(), s, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8), 0) << m.first;
  }
  ASSERT_EQ(zip_close(z), 0) << path;
}

/// An axis-aligned box OBJ from (x0, y0, z0) to (x1, y1, z1) in Sweet Home 3D's model space (y up),
/// outward normals, texture coordinates, material `mat` from `mtl` (empty: no mtllib).
inline std::string boxObj(double x0, double y0, double z0, double x1, double y1, double z1,
                          const std::string& mtl = "box.mtl", const std::string& mat = "wood") {
  std::string o;
  if (!mtl.empty()) o += "mtllib " + mtl + "\n";
  const double xs[2] = {x0, x1}, ys[2] = {y0, y1}, zs[2] = {z0, z1};
  for (int i = 0; i < 8; ++i)
    o += "v " + std::to_string(xs[i & 1]) + " " + std::to_string(ys[(i >> 1) & 1]) + " " + std::to_string(zs[(i >> 2) & 1]) + "\n";
  o += "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";
  o += "vn -1 0 0\nvn 1 0 0\nvn 0 -1 0\nvn 0 1 0\nvn 0 0 -1\nvn 0 0 1\n";
  if (!mat.empty()) o += "usemtl " + mat + "\n";
  // Faces as quads (v/vt/vn), counter-clockwise seen from outside; vertex index = 1 + x + 2y + 4z.
  const int faces[6][4] = {{1, 5, 7, 3}, {2, 4, 8, 6}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 3, 4, 2}, {5, 6, 8, 7}};
  for (int f = 0; f < 6; ++f) {
    o += "f";
    for (int k = 0; k < 4; ++k) o += " " + std::to_string(faces[f][k]) + "/" + std::to_string(k + 1) + "/" + std::to_string(f + 1);
    o += "\n";
  }
  return o;
}

inline std::string mtl(const std::string& mat, const std::string& texture = "") {
  std::string o = "newmtl " + mat + "\nKd 0.8 0.4 0.2\nKs 0 0 0\nd 1\n";
  if (!texture.empty()) o += "map_Kd " + texture + "\n";
  return o;
}

/// A small PNG (w x h), RGB with one colour, or RGBA with a transparent left half.
inline std::string png(int w, int h, bool alpha = false) {
  cv::Mat img(h, w, alpha ? CV_8UC4 : CV_8UC3, alpha ? cv::Scalar(40, 160, 40, 255) : cv::Scalar(30, 90, 200));
  if (alpha) img(cv::Rect(0, 0, w / 2, h)).setTo(cv::Scalar(0, 0, 0, 0));
  std::vector<unsigned char> buf;
  cv::imencode(".png", img, buf);
  return std::string(buf.begin(), buf.end());
}

/// One properties entry (N) of a catalogue. Sizes in cm.
inline std::string entry(int n, const std::string& name, const std::string& category, const std::string& model,
                         double w, double d, double h, const std::string& extra = "") {
  const std::string N = std::to_string(n);
  return "id#" + N + "=test#" + N + "\nname#" + N + "=" + name + "\ncategory#" + N + "=" + category + "\nmodel#" + N +
         "=" + model + "\nwidth#" + N + "=" + std::to_string(w) + "\ndepth#" + N + "=" + std::to_string(d) +
         "\nheight#" + N + "=" + std::to_string(h) + "\ncreator#" + N + "=Tester\n" + extra + "\n";
}

/// A library of box models (no files): one entry per (name, category, w, d, h cm, elevation cm,
/// drop-on-top cm, door or window), each model exactly its catalogue box.
struct BoxSpec {
  std::string name, category;
  double w, d, h, elevation = 0.0, drop = -1.0;
  bool door_or_window = false;
  std::string tags;
};
inline AssetLibrary boxLibrary(const std::vector<BoxSpec>& specs) {
  AssetLibrary lib;
  Catalogue cat;
  cat.info.file_name = "boxes.sh3f";
  cat.info.name = "boxes";
  cat.info.license = "Public domain";
  for (const BoxSpec& s : specs) {
    CatalogueEntry e;
    e.catalogue = 0;
    e.number = static_cast<int>(cat.entries.size()) + 1;
    e.name = s.name;
    e.category = s.category;
    e.creator = "Tester";
    e.model = "/boxes/" + s.name + ".obj";
    e.width_m = s.w / 100.0;
    e.depth_m = s.d / 100.0;
    e.height_m = s.h / 100.0;
    e.elevation_m = s.elevation / 100.0;
    e.drop_on_top_m = s.drop >= 0 ? s.drop / 100.0 : -1.0;
    e.door_or_window = s.door_or_window;
    e.tags = s.tags;
    cat.entries.push_back(e);
  }
  lib.catalogues.push_back(cat);
  for (std::size_t i = 0; i < cat.entries.size(); ++i) {
    const CatalogueEntry& e = lib.catalogues[0].entries[i];
    FurnitureModel m;
    m.catalogue = 0;
    m.entry = static_cast<int>(i);
    m.role = classifyFurniture(e);
    double top = -1.0;
    m.support_top_m = furnitureSupportTop(e, m.role, &top) ? top : -1.0;
    ModelMesh mesh;
    const float x0 = static_cast<float>(-0.5 * e.width_m), x1 = -x0;
    const float y0 = static_cast<float>(-0.5 * e.depth_m), y1 = -y0;
    const float z0 = 0.0f, z1 = static_cast<float>(e.height_m);
    for (int k = 0; k < 8; ++k) {
      mesh.positions.push_back(k & 1 ? x1 : x0);
      mesh.positions.push_back(k & 2 ? y1 : y0);
      mesh.positions.push_back(k & 4 ? z1 : z0);
    }
    mesh.positions.push_back(0.0f);
    const std::uint32_t tris[36] = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                    2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
    mesh.indices.assign(tris, tris + 36);
    m.meshes.push_back(mesh);
    m.materials.emplace_back();
    m.triangles = 12;
    if (m.role != FurnitureRole::kExcluded) lib.models.push_back(m);
  }
  return lib;
}

/// One box per role the composer uses, with catalogue-like sizes.
inline std::vector<BoxSpec> roomSpecs() {
  return {
      {"Window", "Doors and windows", 100, 20, 120, 90, -1, true},
      {"Door", "Doors and windows", 90, 15, 205, 0, -1, true},
      {"Bed", "Bedroom", 160, 205, 60, 0, 50},
      {"Bedside table", "Bedroom", 45, 40, 50, 0, 50},
      {"Wardrobe", "Bedroom", 120, 60, 200},
      {"Sofa", "Living room", 200, 90, 85, 0, 45},
      {"Armchair", "Living room", 80, 80, 85, 0, 42},
      {"Coffee table", "Living room", 110, 60, 45},
      {"Chair", "Living room", 45, 50, 88, 0, 46},
      {"Table", "Living room", 150, 90, 75},
      {"Desk", "Office", 120, 60, 74},
      {"Bookcase", "Living room", 90, 35, 180, 0, 76},
      {"Lower cabinet", "Kitchen", 60, 60, 88},
      {"Fridge", "Kitchen", 60, 60, 180},
      {"Upper cabinet", "Kitchen", 60, 35, 72, 145},
      {"Toilets unit", "Bathroom", 40, 65, 78},
      {"Washbasin", "Bathroom", 60, 45, 85, 0, 80},
      {"Plant", "Living room", 50, 50, 110},
      {"Oriental rug", "Living room", 180, 120, 1},
      {"Ceiling lamp", "Lights", 40, 40, 30},
      {"Floor lamp", "Lights", 35, 35, 160},
      {"Wall switch", "Miscellaneous", 8, 1, 8, 110},
      {"Vase", "Miscellaneous", 15, 15, 25},
      {"Book", "Miscellaneous", 20, 15, 3},
      {"Box", "Miscellaneous", 80, 50, 50},
      {"Male", "Characters", 55, 40, 180, 0, -1, false, "Human, People"},
  };
}
inline AssetLibrary roomLibrary() { return boxLibrary(roomSpecs()); }

/// The specs as a catalogue zip: every piece a textured box OBJ fitted to its size.
inline void writeBoxCatalogue(const std::string& path, const std::vector<BoxSpec>& specs) {
  std::string props = "id=test#boxes\nname=Boxes\nversion=1\nlicense=Creative Commons Attribution 3.0 license\n\n";
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const BoxSpec& s = specs[i];
    const int n = static_cast<int>(i) + 1;
    const std::string N = std::to_string(n);
    std::string extra = "tags#" + N + "=" + s.tags + "\n";
    if (s.elevation > 0) extra += "elevation#" + N + "=" + std::to_string(s.elevation) + "\n";
    if (s.drop >= 0) extra += "dropOnTopElevation#" + N + "=" + std::to_string(s.drop) + "\n";
    if (s.door_or_window) extra += "doorOrWindow#" + N + "=true\n";
    props += entry(n, s.name, s.category, "/boxes/box.obj", s.w, s.d, s.h, extra);
  }
  writeZip(path, {{"PluginFurnitureCatalog.properties", props},
                  {"boxes/box.obj", boxObj(0, 0, 0, 1, 1, 1)},
                  {"boxes/box.mtl", mtl("wood", "wood.png")},
                  {"boxes/wood.png", png(32, 32)}});
}

}  // namespace furniture_test
}  // namespace pose_aware_depth
