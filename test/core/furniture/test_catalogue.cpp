// The catalogue reader and the model loader on zip catalogues written here (furniture_fixtures.h):
// properties in catalogue units -> metres, ISO-8859-1 and \u escapes, models fitted to their catalogue
// size in the piece's local frame, textures, and the bad inputs that skip a model with its name
// (damaged zip, damaged member, no faces, non-finite vertices, a texture that does not decode, a piece
// 40 m wide) while the rest still loads.
#include <chrono>
#include <fstream>

#include <gtest/gtest.h>

#include "furniture_fixtures.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/furniture/catalogue.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"

namespace pose_aware_depth {
namespace {

using namespace furniture_test;

std::string header() {
  // "Copyright \xA9" is ISO-8859-1 (as the Debian catalogues write it); the name has a \u escape and
  // the description continues over two lines.
  return "# test catalogue\nid=test#catalogue\nname=Test \\u20ac catalogue\n"
         "description=two \\\n    lines\nversion=1.8\nlicense=Public domain \xA9 Tester\nprovider=here\n\n";
}

TEST(FurnitureCatalogue, ReadsPropertiesInMetresWithTheirTextDecoded) {
  const std::string dir = scratch("props");
  const std::string props =
      header() +
      entry(1, "Futon couch", "Living room", "/t/box.obj", 196, 89.8, 87.8,
            "tags#1=Sofa, Seat\nelevation#1=10\ndropOnTopElevation#1=28\nmodelRotation#1=1 0 0 0 0 1 0 -1 0\n"
            "lightSourceX#1=10 20\nlightSourceY#1=5 5\nlightSourceZ#1=80 80\nlightSourceColor#1=#ff0000 #00ff00\n"
            "lightSourceDiameter#1=3 3\n") +
      entry(2, "No width", "Kitchen", "/t/box.obj", 0, 10, 10) + entry(3, "Bad", "Kitchen", "/t/box.obj", 10, 10, 10,
                                                                        "elevation#3=abc\n") +
      entry(4, "Window", "Doors and windows", "/t/box.obj", 100, 30, 120,
            "doorOrWindow#4=true\ndoorOrWindowWallThickness#4=7.5\ndoorOrWindowWallDistance#4=1.6\n");
  writeZip(dir + "/t.sh3f", {{"PluginFurnitureCatalog.properties", props}, {"t/box.obj", boxObj(0, 0, 0, 1, 1, 1, "")}});
  const Catalogue c = readCatalogue(dir + "/t.sh3f", 3);
  EXPECT_EQ(c.info.name, "Test \xE2\x82\xAC catalogue");
  EXPECT_EQ(c.info.license, "Public domain \xC2\xA9 Tester");  // ISO-8859-1 0xA9 as UTF-8
  EXPECT_EQ(c.info.description, "two lines");
  EXPECT_EQ(c.info.file_name, "t.sh3f");
  ASSERT_EQ(c.entries.size(), 2u);
  ASSERT_EQ(c.problems.size(), 2u);  // entries 2 (no width) and 3 (elevation not a number)
  EXPECT_NE(c.problems[0].find("No width"), std::string::npos) << c.problems[0];
  EXPECT_NE(c.problems[1].find("elevation#3"), std::string::npos) << c.problems[1];
  const CatalogueEntry& e = c.entries[0];
  EXPECT_EQ(e.catalogue, 3);
  EXPECT_EQ(e.number, 1);
  EXPECT_EQ(e.name, "Futon couch");
  EXPECT_EQ(e.tags, "Sofa, Seat");
  EXPECT_EQ(e.creator, "Tester");
  EXPECT_DOUBLE_EQ(e.width_m, 1.96);
  EXPECT_DOUBLE_EQ(e.depth_m, 0.898);
  EXPECT_DOUBLE_EQ(e.height_m, 0.878);
  EXPECT_DOUBLE_EQ(e.elevation_m, 0.10);
  EXPECT_DOUBLE_EQ(e.drop_on_top_m, 0.28);
  EXPECT_EQ(e.model_rotation(1, 2), 1.0);
  EXPECT_EQ(e.model_rotation(2, 1), -1.0);
  ASSERT_EQ(e.lights.size(), 2u);
  // 10 cm from the left, 5 cm from the back (local +y), 80 cm up.
  EXPECT_NEAR(e.lights[0].position_local.x(), -0.98 + 0.10, 1e-12);
  EXPECT_NEAR(e.lights[0].position_local.y(), 0.449 - 0.05, 1e-12);
  EXPECT_NEAR(e.lights[0].position_local.z(), 0.80, 1e-12);
  EXPECT_FLOAT_EQ(e.lights[1].colour.y(), 1.0f);
  EXPECT_FLOAT_EQ(e.lights[0].colour.y(), 0.0f);
  EXPECT_DOUBLE_EQ(e.lights[0].diameter_m, 0.03);
  const CatalogueEntry& w = c.entries[1];
  EXPECT_TRUE(w.door_or_window);
  EXPECT_DOUBLE_EQ(w.wall_thickness_m, 0.075);
  EXPECT_DOUBLE_EQ(w.wall_distance_m, 0.016);
  EXPECT_LT(w.drop_on_top_m, 0.0);
  EXPECT_EQ(classifyFurniture(e), FurnitureRole::kSofa);
  EXPECT_EQ(classifyFurniture(w), FurnitureRole::kWindow);
}

TEST(FurnitureCatalogue, FindsCatalogueFilesAndRejectsNonCatalogues) {
  const std::string dir = scratch("find");
  writeZip(dir + "/b.sh3f", {{"PluginFurnitureCatalog.properties", header()}});
  writeZip(dir + "/a.sh3f", {{"readme.txt", "not a catalogue"}});
  std::ofstream(dir + "/c.txt") << "x";
  const std::vector<std::string> files = findCatalogueFiles(dir);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(fs::path(files[0]).filename(), "a.sh3f");
  EXPECT_TRUE(findCatalogueFiles(dir + "/missing").empty());
  try {
    readCatalogue(files[0]);
    ADD_FAILURE() << "a zip without PluginFurnitureCatalog.properties was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.sh3f"), std::string::npos) << e.what();
  }
}

TEST(FurnitureLibrary, FitsTheModelToItsCatalogueSizeFrontTowardMinusY) {
  const std::string dir = scratch("fit");
  // The model is 2 x 1 x 4 units (x, y up, z toward the front); the catalogue says 50 x 40 x 100 cm.
  const std::string props = header() + entry(1, "Cabinet", "Living room", "/t/box.obj", 50, 40, 100) +
                            entry(2, "Turned cabinet", "Living room", "/t/box.obj", 50, 40, 100,
                                  "modelRotation#2=1 0 0 0 0 1 0 -1 0\n");
  writeZip(dir + "/t.sh3f", {{"PluginFurnitureCatalog.properties", props},
                             {"t/box.obj", boxObj(3, -1, 5, 5, 0, 9)},
                             {"t/box.mtl", mtl("wood", "wood.png")},
                             {"t/wood.png", png(512, 300)}});
  AssetLibraryOptions opt;
  opt.threads = 2;
  opt.max_texture_px = 128;
  const AssetLibrary lib = loadAssetLibrary({dir + "/t.sh3f"}, opt);
  ASSERT_EQ(lib.models.size(), 2u);
  ASSERT_TRUE(lib.skipped.empty()) << lib.skipped[0].reason;
  for (const FurnitureModel& m : lib.models) {
    EXPECT_EQ(m.role, FurnitureRole::kStorage);
    EXPECT_EQ(m.triangles, 12u);
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
    for (const ModelMesh& mesh : m.meshes)
      for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        const Eigen::Vector3f p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    // Exactly the catalogue box, centred on x = y = 0, bottom at z = 0 (float vertices).
    EXPECT_NEAR(lo.x(), -0.25f, 1e-6f);
    EXPECT_NEAR(hi.x(), 0.25f, 1e-6f);
    EXPECT_NEAR(lo.y(), -0.20f, 1e-6f);
    EXPECT_NEAR(hi.y(), 0.20f, 1e-6f);
    EXPECT_NEAR(lo.z(), 0.0f, 1e-6f);
    EXPECT_NEAR(hi.z(), 1.0f, 1e-6f);
    ASSERT_EQ(m.textures.size(), 1u);
    EXPECT_EQ(m.textures[0].width, 128);  // 512 x 300 reduced to 128 x 75
    EXPECT_EQ(m.textures[0].height, 75);
    EXPECT_FALSE(m.textures[0].has_alpha);
    EXPECT_EQ(m.materials[static_cast<std::size_t>(m.meshes[0].material)].texture, 0);
  }
  // The OBJ's front face (normal +z in model space) faces -y in the local frame; with the rotation
  // that turns model z into model y (up) it faces up.
  // The OBJ's front face (model z = 9, normal +z in model space) sits at local y = -d/2 with normal
  // -y; with the rotation that turns model z into model y (up) it is the top, normal +z.
  // The face of model z = 9 (the front): its vertices sit at local y = -d/2 and carry normal -y.
  const ModelMesh& plain = lib.models[0].meshes[0];
  int front = 0;
  for (std::size_t v = 0; v < plain.vertexCount(); ++v)
    if (std::abs(plain.positions[3 * v + 1] + 0.2f) < 1e-6f && plain.normals[3 * v + 1] < -0.99f) ++front;
  EXPECT_EQ(front, 4);
  const ModelMesh& turned = lib.models[1].meshes[0];
  int up = 0;
  for (std::size_t v = 0; v < turned.vertexCount(); ++v)
    if (std::abs(turned.positions[3 * v + 2] - 1.0f) < 1e-6f && turned.normals[3 * v + 2] > 0.99f) ++up;
  EXPECT_EQ(up, 4);
}

TEST(FurnitureLibrary, SkipsBadModelsWithTheirNamesAndLoadsTheRest) {
  const std::string dir = scratch("bad");
  const std::string props =
      header() + entry(1, "Good chair", "Living room", "/t/box.obj", 45, 50, 88) +
      entry(2, "Empty mesh", "Living room", "/t/empty.obj", 45, 50, 88) +
      entry(3, "NaN vertex", "Living room", "/t/nan.obj", 45, 50, 88) +
      entry(4, "Bad texture", "Living room", "/t/badtex.obj", 45, 50, 88) +
      entry(5, "Giant table", "Living room", "/t/box.obj", 4000, 90, 75) +
      entry(6, "Damaged member", "Living room", "/t/damaged.obj", 45, 50, 88) +
      entry(7, "Missing model", "Living room", "/t/nowhere.obj", 45, 50, 88) +
      entry(8, "Leaves", "Living room", "/t/leaves.obj", 60, 60, 110);
  std::string nan_obj = boxObj(0, 0, 0, 1, 1, 1);
  nan_obj.replace(nan_obj.find("v 1.000000 0.000000 0.000000"), 28, "v nan 0.000000 0.000000");
  // The damaged member is stored uncompressed so that a byte of its data can be flipped below.
  const std::string damaged_obj = "# DAMAGE-MARK\n" + boxObj(0, 0, 0, 1, 1, 1, "");
  writeZip(dir + "/t.sh3f", {{"PluginFurnitureCatalog.properties", props},
                             {"t/box.obj", boxObj(0, 0, 0, 1, 1, 1)},
                             {"t/box.mtl", mtl("wood")},
                             {"t/empty.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"},
                             {"t/nan.obj", nan_obj},
                             {"t/badtex.obj", boxObj(0, 0, 0, 1, 1, 1, "badtex.mtl")},
                             {"t/badtex.mtl", mtl("wood", "broken.png")},
                             {"t/broken.png", "\x89PNG this is not an image"},
                             {"t/leaves.obj", boxObj(0, 0, 0, 1, 1, 1, "leaves.mtl")},
                             {"t/leaves.mtl", mtl("wood", "leaves.png")},
                             {"t/leaves.png", png(16, 16, true)}});
  {
    int err = 0;
    zip_t* z = zip_open((dir + "/t.sh3f").c_str(), 0, &err);
    ASSERT_NE(z, nullptr);
    void* copy = std::malloc(damaged_obj.size());
    std::memcpy(copy, damaged_obj.data(), damaged_obj.size());
    zip_source_t* s = zip_source_buffer(z, copy, damaged_obj.size(), 1);
    const zip_int64_t idx = zip_file_add(z, "t/damaged.obj", s, 0);
    ASSERT_GE(idx, 0);
    ASSERT_EQ(zip_set_file_compression(z, static_cast<zip_uint64_t>(idx), ZIP_CM_STORE, 0), 0);
    ASSERT_EQ(zip_close(z), 0);
    std::fstream f(dir + "/t.sh3f", std::ios::in | std::ios::out | std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const std::size_t at = bytes.find("DAMAGE-MARK");
    ASSERT_NE(at, std::string::npos);
    f.seekp(static_cast<std::streamoff>(at));
    f.put('X');  // the CRC no longer matches
  }
  std::ofstream(dir + "/u.sh3f") << "this is no zip file at all";
  const AssetLibrary lib = loadAssetLibrary({dir + "/t.sh3f", dir + "/u.sh3f"}, AssetLibraryOptions{});
  ASSERT_EQ(lib.models.size(), 2u);
  EXPECT_EQ(lib.entry(lib.models[0]).name, "Good chair");
  EXPECT_EQ(lib.entry(lib.models[1]).name, "Leaves");
  ASSERT_EQ(lib.models[1].textures.size(), 1u);
  EXPECT_TRUE(lib.models[1].textures[0].has_alpha);  // a cut-out texture: alpha-tested when rendered
  std::map<std::string, std::string> reason;
  for (const SkippedModel& s : lib.skipped) reason[s.name] = s.reason;
  ASSERT_EQ(lib.skipped.size(), 7u);
  EXPECT_NE(reason["(whole catalogue)"].find("u.sh3f"), std::string::npos) << reason["(whole catalogue)"];
  EXPECT_NE(reason["Empty mesh"].find("no faces"), std::string::npos) << reason["Empty mesh"];
  EXPECT_NE(reason["NaN vertex"].find("non-finite"), std::string::npos) << reason["NaN vertex"];
  EXPECT_NE(reason["Bad texture"].find("does not decode"), std::string::npos) << reason["Bad texture"];
  EXPECT_NE(reason["Giant table"].find("40 m"), std::string::npos) << reason["Giant table"];
  EXPECT_FALSE(reason["Damaged member"].empty());
  EXPECT_NE(reason["Missing model"].find("does not load"), std::string::npos) << reason["Missing model"];
  for (const SkippedModel& s : lib.skipped)
    if (s.name != "(whole catalogue)") EXPECT_EQ(s.catalogue, "t.sh3f");
}

TEST(FurnitureLibrary, CacheGivesTheSameLibraryAndIsRebuiltWhenStaleOrDamaged) {
  const std::string dir = scratch("cache"), cache = dir + "/cache";
  writeBoxCatalogue(dir + "/boxes.sh3f", roomSpecs());
  AssetLibraryOptions o;
  o.cache_dir = cache;
  const AssetLibrary first = loadAssetLibrary({dir + "/boxes.sh3f"}, o);
  EXPECT_EQ(first.cached_catalogues, 0);
  const AssetLibrary second = loadAssetLibrary({dir + "/boxes.sh3f"}, o);
  EXPECT_EQ(second.cached_catalogues, 1);
  ASSERT_EQ(second.models.size(), first.models.size());
  ASSERT_GT(first.models.size(), 20u);
  for (std::size_t i = 0; i < first.models.size(); ++i) {
    const FurnitureModel &a = first.models[i], &b = second.models[i];
    EXPECT_EQ(a.entry, b.entry);
    EXPECT_EQ(a.role, b.role);
    EXPECT_EQ(a.support_top_m, b.support_top_m);
    ASSERT_EQ(a.meshes.size(), b.meshes.size());
    for (std::size_t k = 0; k < a.meshes.size(); ++k) {
      EXPECT_EQ(a.meshes[k].positions, b.meshes[k].positions);
      EXPECT_EQ(a.meshes[k].normals, b.meshes[k].normals);
      EXPECT_EQ(a.meshes[k].uvs, b.meshes[k].uvs);
      EXPECT_EQ(a.meshes[k].indices, b.meshes[k].indices);
    }
    ASSERT_EQ(a.textures.size(), b.textures.size());
    for (std::size_t k = 0; k < a.textures.size(); ++k) EXPECT_EQ(a.textures[k].rgba, b.textures[k].rgba);
    EXPECT_EQ(a.materials[0].diffuse, b.materials[0].diffuse);
  }
  std::vector<fs::path> files;
  for (const auto& f : fs::directory_iterator(cache)) files.push_back(f.path());
  ASSERT_EQ(files.size(), 1u);
  // A truncated file is ignored and written again.
  fs::resize_file(files[0], fs::file_size(files[0]) / 2);
  EXPECT_EQ(loadAssetLibrary({dir + "/boxes.sh3f"}, o).cached_catalogues, 0);
  EXPECT_EQ(loadAssetLibrary({dir + "/boxes.sh3f"}, o).cached_catalogues, 1);
  // A changed catalogue (another package version) gets a new file; the old one goes.
  std::vector<BoxSpec> specs = roomSpecs();
  specs[2].w = 150;
  writeBoxCatalogue(dir + "/boxes.sh3f", specs);
  fs::last_write_time(dir + "/boxes.sh3f", fs::last_write_time(files[0]) + std::chrono::seconds(5));
  const AssetLibrary changed = loadAssetLibrary({dir + "/boxes.sh3f"}, o);
  EXPECT_EQ(changed.cached_catalogues, 0);
  EXPECT_DOUBLE_EQ(changed.entry(changed.models[2]).width_m, 1.5);
  std::size_t now = 0;
  for (const auto& f : fs::directory_iterator(cache)) now += f.path() != files[0];
  EXPECT_EQ(now, 1u);
  EXPECT_FALSE(fs::exists(files[0]));
}

TEST(FurnitureLibrary, NoCatalogueIsAnErrorNamingTheDebianPackage) {
  const std::string dir = scratch("none");
  std::ofstream(dir + "/u.sh3f") << "not a zip";
  try {
    loadAssetLibrary({dir + "/u.sh3f"});
    ADD_FAILURE() << "a library without models loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sweethome3d-furniture"), std::string::npos) << e.what();
  }
  FurnishedScenesOptions o;
  o.catalogue_dir = dir + "/empty";
  try {
    FurnishedScenes::open(o);
    ADD_FAILURE() << "furnished scenes opened without catalogues";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sweethome3d-furniture"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(o.catalogue_dir), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pose_aware_depth
