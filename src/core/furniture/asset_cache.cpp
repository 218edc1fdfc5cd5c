// The model cache of the asset library (asset_cache.h).
#include "asset_cache.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../base/splitmix_rng.h"

namespace pose_aware_depth {
namespace furniture_detail {
namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kMagic = 0x3146434D44415050ull;  // "PPADMCF1", also an endianness check
constexpr std::uint64_t kFormat = 3;                      // bump when the loader's output changes

std::uint64_t hashString(std::uint64_t h, const std::string& s) {
  for (unsigned char c : s) h = rng_detail::mix64(h ^ c);
  return rng_detail::mix64(h ^ s.size());
}

class Writer {
 public:
  explicit Writer(std::ofstream* out) : out_(out) {}
  void u64(std::uint64_t v) { out_->write(reinterpret_cast<const char*>(&v), sizeof v); }
  void f64(double v) { out_->write(reinterpret_cast<const char*>(&v), sizeof v); }
  void str(const std::string& s) {
    u64(s.size());
    out_->write(s.data(), static_cast<std::streamsize>(s.size()));
  }
  template <typename T>
  void vec(const std::vector<T>& v) {
    u64(v.size());
    out_->write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }

 private:
  std::ofstream* out_;
};

class Reader {
 public:
  explicit Reader(std::ifstream* in) : in_(in) {}
  bool ok() const { return ok_ && static_cast<bool>(*in_); }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    in_->read(reinterpret_cast<char*>(&v), sizeof v);
    return v;
  }
  double f64() {
    double v = 0;
    in_->read(reinterpret_cast<char*>(&v), sizeof v);
    return v;
  }
  std::string str() {
    const std::uint64_t n = u64();
    if (n > (1u << 20)) return fail<std::string>();
    std::string s(static_cast<std::size_t>(n), '\0');
    in_->read(&s[0], static_cast<std::streamsize>(n));
    return s;
  }
  template <typename T>
  std::vector<T> vec() {
    const std::uint64_t n = u64();
    if (n > (std::uint64_t(1) << 31) / sizeof(T)) return fail<std::vector<T>>();
    std::vector<T> v(static_cast<std::size_t>(n));
    in_->read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    return v;
  }

 private:
  template <typename T>
  T fail() {
    ok_ = false;
    return T();
  }
  std::ifstream* in_;
  bool ok_ = true;
};

}  // namespace

std::string assetCachePath(const std::string& dir, const Catalogue& c, const AssetLibraryOptions& o) {
  struct stat st;
  if (::stat(c.info.path.c_str(), &st) != 0) return "";
  std::uint64_t h = rng_detail::mix64(kMagic ^ kFormat);
  std::error_code ec;
  h = hashString(h, fs::absolute(c.info.path, ec).string());
  h = rng_detail::mix64(h ^ static_cast<std::uint64_t>(st.st_size));
  h = rng_detail::mix64(h ^ static_cast<std::uint64_t>(st.st_mtim.tv_sec));
  h = rng_detail::mix64(h ^ static_cast<std::uint64_t>(st.st_mtim.tv_nsec));
  h = hashString(h, c.info.version);
  for (const CatalogueEntry& e : c.entries) {
    h = rng_detail::mix64(h ^ static_cast<std::uint64_t>(classifyFurniture(e)));
    h = hashString(h, e.model);
  }
  h = rng_detail::mix64(h ^ static_cast<std::uint64_t>(o.max_texture_px));
  h = rng_detail::mix64(h ^ static_cast<std::uint64_t>(o.max_triangles));
  std::uint64_t bits;
  std::memcpy(&bits, &o.max_piece_size_m, sizeof bits);
  h = rng_detail::mix64(h ^ bits);
  char name[64];
  std::snprintf(name, sizeof name, "-%016llx.bin", static_cast<unsigned long long>(h));
  return (fs::path(dir) / (fs::path(c.info.file_name).stem().string() + name)).string();
}

bool readAssetCache(const std::string& path, int catalogue_index, std::vector<FurnitureModel>* models,
                    std::vector<SkippedModel>* skipped) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  Reader r(&in);
  if (r.u64() != kMagic || r.u64() != kFormat) return false;
  std::vector<FurnitureModel> ms(static_cast<std::size_t>(std::min<std::uint64_t>(r.u64(), 100000)));
  for (FurnitureModel& m : ms) {
    m.catalogue = catalogue_index;
    m.entry = static_cast<int>(r.u64());
    m.role = static_cast<FurnitureRole>(r.u64());
    m.support_top_m = r.f64();
    m.triangles = static_cast<std::size_t>(r.u64());
    m.missing_textures = static_cast<int>(r.u64());
    m.meshes.resize(static_cast<std::size_t>(std::min<std::uint64_t>(r.u64(), 100000)));
    for (ModelMesh& mesh : m.meshes) {
      mesh.positions = r.vec<float>();
      mesh.normals = r.vec<float>();
      mesh.uvs = r.vec<float>();
      mesh.indices = r.vec<std::uint32_t>();
      mesh.material = static_cast<int>(r.u64());
    }
    m.materials.resize(static_cast<std::size_t>(std::min<std::uint64_t>(r.u64(), 100000)));
    for (ModelMaterial& mat : m.materials) {
      mat.name = r.str();
      const std::vector<float> f = r.vec<float>();
      if (f.size() != 8) return false;
      mat.diffuse = Eigen::Vector3f(f[0], f[1], f[2]);
      mat.specular = Eigen::Vector3f(f[3], f[4], f[5]);
      mat.shininess = f[6];
      mat.opacity = f[7];
      mat.texture = static_cast<int>(static_cast<std::int64_t>(r.u64()));
    }
    m.textures.resize(static_cast<std::size_t>(std::min<std::uint64_t>(r.u64(), 100000)));
    for (ModelTexture& t : m.textures) {
      t.width = static_cast<int>(r.u64());
      t.height = static_cast<int>(r.u64());
      t.has_alpha = r.u64() != 0;
      t.rgba = r.vec<std::uint8_t>();
      if (t.rgba.size() != static_cast<std::size_t>(t.width) * t.height * 4) return false;
    }
    if (!r.ok()) return false;
  }
  std::vector<SkippedModel> sk(static_cast<std::size_t>(std::min<std::uint64_t>(r.u64(), 100000)));
  for (SkippedModel& s : sk) {
    s.catalogue = r.str();
    s.name = r.str();
    s.model = r.str();
    s.reason = r.str();
  }
  if (!r.ok() || r.u64() != kMagic) return false;  // a trailing magic: the file is complete
  for (FurnitureModel& m : ms) models->push_back(std::move(m));
  for (SkippedModel& s : sk) skipped->push_back(std::move(s));
  return true;
}

void writeAssetCache(const std::string& path, const std::vector<const FurnitureModel*>& models,
                     const std::vector<SkippedModel>& skipped) {
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return;
    Writer w(&out);
    w.u64(kMagic);
    w.u64(kFormat);
    w.u64(models.size());
    for (const FurnitureModel* m : models) {
      w.u64(static_cast<std::uint64_t>(m->entry));
      w.u64(static_cast<std::uint64_t>(m->role));
      w.f64(m->support_top_m);
      w.u64(m->triangles);
      w.u64(static_cast<std::uint64_t>(m->missing_textures));
      w.u64(m->meshes.size());
      for (const ModelMesh& mesh : m->meshes) {
        w.vec(mesh.positions);
        w.vec(mesh.normals);
        w.vec(mesh.uvs);
        w.vec(mesh.indices);
        w.u64(static_cast<std::uint64_t>(mesh.material));
      }
      w.u64(m->materials.size());
      for (const ModelMaterial& mat : m->materials) {
        w.str(mat.name);
        w.vec(std::vector<float>{mat.diffuse.x(), mat.diffuse.y(), mat.diffuse.z(), mat.specular.x(), mat.specular.y(),
                                 mat.specular.z(), mat.shininess, mat.opacity});
        w.u64(static_cast<std::uint64_t>(static_cast<std::int64_t>(mat.texture)));
      }
      w.u64(m->textures.size());
      for (const ModelTexture& t : m->textures) {
        w.u64(static_cast<std::uint64_t>(t.width));
        w.u64(static_cast<std::uint64_t>(t.height));
        w.u64(t.has_alpha ? 1 : 0);
        w.vec(t.rgba);
      }
    }
    w.u64(skipped.size());
    for (const SkippedModel& s : skipped) {
      w.str(s.catalogue);
      w.str(s.name);
      w.str(s.model);
      w.str(s.reason);
    }
    w.u64(kMagic);
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      return;
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) fs::remove(tmp, ec);
}

}  // namespace furniture_detail
}  // namespace pose_aware_depth
