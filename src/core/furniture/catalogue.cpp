// Catalogue properties (catalogue.h).
#include "pose_aware_depth/core/furniture/catalogue.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "java_properties.h"
#include "pose_aware_depth/core/base/error.h"
#include "zip_archive.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;
using furniture_detail::parseJavaProperties;
using furniture_detail::ZipArchive;

constexpr double kCm = 0.01;

bool parseDouble(const std::string& text, double* out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  while (end && (*end == ' ' || *end == '\t')) ++end;
  if (!end || *end != '\0' || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

/// "a b c" -> numbers; false when one is not a number.
bool parseNumbers(const std::string& text, std::vector<double>* out) {
  std::istringstream in(text);
  std::string word;
  out->clear();
  while (in >> word) {
    double v;
    if (!parseDouble(word, &v)) return false;
    out->push_back(v);
  }
  return true;
}

bool parseColour(const std::string& text, Eigen::Vector3f* out) {
  std::string t = text;
  if (!t.empty() && t[0] == '#') t = t.substr(1);
  if (t.size() != 6) return false;
  char* end = nullptr;
  const unsigned long v = std::strtoul(t.c_str(), &end, 16);
  if (!end || *end != '\0') return false;
  *out = Eigen::Vector3f(((v >> 16) & 255) / 255.0f, ((v >> 8) & 255) / 255.0f, (v & 255) / 255.0f);
  return true;
}

class EntryReader {
 public:
  EntryReader(const std::map<std::string, std::string>& props, int n) : props_(props), n_(n) {}
  bool has(const std::string& key) const { return props_.count(key + "#" + std::to_string(n_)) > 0; }
  std::string str(const std::string& key) const {
    const auto it = props_.find(key + "#" + std::to_string(n_));
    return it == props_.end() ? "" : it->second;
  }
  /// A required or optional number; an unparsable one sets problem_.
  double num(const std::string& key, double fallback) {
    if (!has(key)) return fallback;
    double v;
    if (!parseDouble(str(key), &v)) {
      problem_ = key + "#" + std::to_string(n_) + " is not a number ('" + str(key) + "')";
      return fallback;
    }
    return v;
  }
  bool flag(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    return str(key) == "true";
  }
  std::string problem_;

 private:
  const std::map<std::string, std::string>& props_;
  int n_;
};

}  // namespace

Catalogue readCatalogue(const std::string& path, int catalogue_index) {
  const ZipArchive zip(path);
  std::string text, error;
  if (!zip.read("PluginFurnitureCatalog.properties", &text, &error))
    throw InputError(path + ": not a Sweet Home 3D furniture catalogue (" + error + ")");
  const std::map<std::string, std::string> props = parseJavaProperties(text);

  Catalogue cat;
  cat.info.path = path;
  cat.info.file_name = fs::path(path).filename().string();
  auto global = [&](const std::string& key) {
    const auto it = props.find(key);
    return it == props.end() ? std::string() : it->second;
  };
  cat.info.id = global("id");
  cat.info.name = global("name");
  cat.info.description = global("description");
  cat.info.version = global("version");
  cat.info.provider = global("provider");
  cat.info.license = global("license");

  // Entry numbers as they occur (name#N), in increasing N.
  std::vector<int> numbers;
  for (const auto& kv : props) {
    if (kv.first.rfind("name#", 0) != 0) continue;
    char* end = nullptr;
    const long n = std::strtol(kv.first.c_str() + 5, &end, 10);
    if (end && *end == '\0' && n > 0 && n < 1000000) numbers.push_back(static_cast<int>(n));
  }
  std::sort(numbers.begin(), numbers.end());

  for (int n : numbers) {
    EntryReader r(props, n);
    CatalogueEntry e;
    e.catalogue = catalogue_index;
    e.number = n;
    e.id = r.str("id");
    e.name = r.str("name");
    e.category = r.str("category");
    e.tags = r.str("tags");
    e.creator = r.str("creator");
    e.model = r.str("model");
    const std::string label = "entry #" + std::to_string(n) + " (" + e.name + ")";
    if (e.model.empty()) {
      cat.problems.push_back(label + ": no model#" + std::to_string(n));
      continue;
    }
    e.width_m = r.num("width", -1.0) * kCm;
    e.depth_m = r.num("depth", -1.0) * kCm;
    e.height_m = r.num("height", -1.0) * kCm;
    e.elevation_m = r.num("elevation", 0.0) * kCm;
    const double drop = r.num("dropOnTopElevation", -1.0);
    e.drop_on_top_m = drop >= 0.0 ? drop * kCm : -1.0;
    e.door_or_window = r.flag("doorOrWindow", false);
    e.movable = r.flag("movable", true);
    e.cut_out_shape = r.has("doorOrWindowCutOutShape");
    const double thickness = r.num("doorOrWindowWallThickness", -1.0);
    const double distance = r.num("doorOrWindowWallDistance", -1.0);
    e.wall_thickness_m = thickness >= 0.0 ? thickness * kCm : -1.0;
    e.wall_distance_m = distance >= 0.0 ? distance * kCm : -1.0;
    if (r.has("modelRotation")) {
      std::vector<double> m;
      if (!parseNumbers(r.str("modelRotation"), &m) || m.size() != 9) {
        cat.problems.push_back(label + ": modelRotation#" + std::to_string(n) + " is not 9 numbers");
        continue;
      }
      for (int i = 0; i < 9; ++i) e.model_rotation(i / 3, i % 3) = m[static_cast<std::size_t>(i)];
    }
    if (r.has("lightSourceX")) {
      // Several lights are space-separated lists; positions in cm from the left, back, bottom.
      std::vector<double> xs, ys, zs, ds;
      const bool ok = parseNumbers(r.str("lightSourceX"), &xs) && parseNumbers(r.str("lightSourceY"), &ys) &&
                      parseNumbers(r.str("lightSourceZ"), &zs) && parseNumbers(r.str("lightSourceDiameter"), &ds);
      std::istringstream colours(r.str("lightSourceColor"));
      if (ok && xs.size() == ys.size() && xs.size() == zs.size()) {
        for (std::size_t i = 0; i < xs.size(); ++i) {
          CatalogueLight l;
          l.position_local = Eigen::Vector3d(-0.5 * e.width_m + xs[i] * kCm, 0.5 * e.depth_m - ys[i] * kCm, zs[i] * kCm);
          std::string c;
          if (!(colours >> c) || !parseColour(c, &l.colour)) l.colour = Eigen::Vector3f::Ones();
          l.diameter_m = i < ds.size() ? ds[i] * kCm : 0.0;
          e.lights.push_back(l);
        }
      }
    }
    if (!r.problem_.empty()) {
      cat.problems.push_back(label + ": " + r.problem_);
      continue;
    }
    if (!(e.width_m > 0.0) || !(e.depth_m > 0.0) || !(e.height_m > 0.0)) {
      cat.problems.push_back(label + ": width, depth and height must be given and > 0");
      continue;
    }
    cat.entries.push_back(std::move(e));
  }
  return cat;
}

std::vector<std::string> findCatalogueFiles(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".sh3f" && e.is_regular_file(ec)) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string defaultCatalogueDirectory() {
  const char* env = std::getenv("PADEPTH_FURNITURE_DIR");
  if (env && *env) return env;
  return "/usr/share/sweethome3d/furniture";
}

std::string catalogueInstallHint() {
  return "install the Debian package sweethome3d-furniture (sudo apt-get install sweethome3d-furniture; "
         "scripts/install_deps.sh does it) or point PADEPTH_FURNITURE_DIR at a folder of .sh3f catalogues";
}

}  // namespace pose_aware_depth
