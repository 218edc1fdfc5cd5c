// Loading the catalogues' models (asset_library.h): one work list over all pieces, pulled by the
// loader threads, each with its own zip handles; results land at their list index, so the library
// is the same for any thread count.
#include "pose_aware_depth/core/furniture/asset_library.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "asset_cache.h"
#include "model_loader.h"
#include "pose_aware_depth/core/base/error.h"
#include "zip_archive.h"

namespace pose_aware_depth {

using furniture_detail::ZipArchive;

namespace {
/// Pieces no room uses and that are not loaded. An indoor piece past the size limit is not one of
/// them: it goes to the loader, which skips and lists it (a catalogue error).
bool passedOver(const CatalogueEntry& e, const AssetLibraryOptions& o) {
  if (classifyFurniture(e) != FurnitureRole::kExcluded) return false;
  return !indoorCategory(e) || !(std::max({e.width_m, e.depth_m, e.height_m}) > o.max_piece_size_m);
}
}  // namespace

std::string defaultFurnitureCacheDirectory() {
  const char* env = std::getenv("PADEPTH_FURNITURE_CACHE");
  if (env && *env) return std::string(env) == "off" ? "" : env;
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg && *xdg) return std::string(xdg) + "/pose_aware_depth/furniture";
  const char* home = std::getenv("HOME");
  if (home && *home) return std::string(home) + "/.cache/pose_aware_depth/furniture";
  return "";
}

std::vector<int> AssetLibrary::modelsWithRole(FurnitureRole role) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < models.size(); ++i)
    if (models[i].role == role) out.push_back(static_cast<int>(i));
  return out;
}

bool loadFurnitureModel(const Catalogue& catalogue, int entry_index, const AssetLibraryOptions& options,
                        FurnitureModel* out, std::string* reason) {
  if (entry_index < 0 || entry_index >= static_cast<int>(catalogue.entries.size())) {
    *reason = "no entry " + std::to_string(entry_index);
    return false;
  }
  const ZipArchive zip(catalogue.info.path);
  const CatalogueEntry& e = catalogue.entries[static_cast<std::size_t>(entry_index)];
  if (!furniture_detail::loadModelFromZip(zip, e, options, out, reason)) return false;
  out->catalogue = e.catalogue;
  out->entry = entry_index;
  out->role = classifyFurniture(e);
  double top = -1.0;
  out->support_top_m = furnitureSupportTop(e, out->role, &top) ? top : -1.0;
  return true;
}

AssetLibrary loadAssetLibrary(const std::vector<std::string>& paths, const AssetLibraryOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  AssetLibrary lib;
  for (const std::string& path : paths) {
    try {
      lib.catalogues.push_back(readCatalogue(path, static_cast<int>(lib.catalogues.size())));
    } catch (const InputError& e) {
      SkippedModel s;
      s.catalogue = path;
      s.name = "(whole catalogue)";
      s.reason = e.what();
      lib.skipped.push_back(s);
    }
  }
  struct Job {
    int catalogue, entry;
    FurnitureRole role;
  };
  std::vector<Job> jobs;
  // Per catalogue: its models and skipped pieces from the cache, or jobs to load them.
  std::vector<std::vector<FurnitureModel>> cached(lib.catalogues.size());
  std::vector<std::vector<SkippedModel>> cached_skipped(lib.catalogues.size());
  std::vector<char> from_cache(lib.catalogues.size(), 0);
  std::vector<std::string> cache_paths(lib.catalogues.size());
  for (std::size_t c = 0; c < lib.catalogues.size(); ++c) {
    const Catalogue& cat = lib.catalogues[c];
    for (const CatalogueEntry& e : cat.entries)
      if (passedOver(e, options)) ++lib.excluded;
    if (!options.cache_dir.empty()) {
      cache_paths[c] = furniture_detail::assetCachePath(options.cache_dir, cat, options);
      if (!cache_paths[c].empty() &&
          furniture_detail::readAssetCache(cache_paths[c], static_cast<int>(c), &cached[c], &cached_skipped[c])) {
        from_cache[c] = 1;
        ++lib.cached_catalogues;
        continue;
      }
    }
    for (std::size_t i = 0; i < cat.entries.size(); ++i) {
      const FurnitureRole role = classifyFurniture(cat.entries[i]);
      if (passedOver(cat.entries[i], options)) continue;
      jobs.push_back({static_cast<int>(c), static_cast<int>(i), role});
    }
  }
  std::vector<FurnitureModel> results(jobs.size());
  std::vector<std::string> reasons(jobs.size());
  std::vector<char> ok(jobs.size(), 0);
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    std::map<int, std::unique_ptr<ZipArchive>> zips;  // this thread's handles
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= jobs.size()) return;
      const Job& job = jobs[j];
      const Catalogue& cat = lib.catalogues[static_cast<std::size_t>(job.catalogue)];
      const CatalogueEntry& e = cat.entries[static_cast<std::size_t>(job.entry)];
      try {
        auto& zip = zips[job.catalogue];
        if (!zip) zip.reset(new ZipArchive(cat.info.path));
        FurnitureModel m;
        if (furniture_detail::loadModelFromZip(*zip, e, options, &m, &reasons[j])) {
          m.catalogue = job.catalogue;
          m.entry = job.entry;
          m.role = job.role;
          double top = -1.0;
          m.support_top_m = furnitureSupportTop(e, job.role, &top) ? top : -1.0;
          results[j] = std::move(m);
          ok[j] = 1;
        }
      } catch (const std::exception& ex) {
        // Assimp and OpenCV may throw on damaged data: the model is skipped, the others go on.
        reasons[j] = ex.what();
      }
    }
  };
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(1, jobs.size()))));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();

  // In catalogue order: cached catalogues as read, loaded ones in job order (then cached for next time).
  std::size_t j = 0;
  for (std::size_t c = 0; c < lib.catalogues.size(); ++c) {
    if (from_cache[c]) {
      for (FurnitureModel& m : cached[c]) lib.models.push_back(std::move(m));
      for (SkippedModel& sk : cached_skipped[c]) lib.skipped.push_back(std::move(sk));
      continue;
    }
    const std::size_t first_model = lib.models.size();
    std::vector<SkippedModel> skipped_here;
    for (; j < jobs.size() && jobs[j].catalogue == static_cast<int>(c); ++j) {
      if (ok[j]) {
        lib.models.push_back(std::move(results[j]));
        continue;
      }
      const Catalogue& cat = lib.catalogues[c];
      const CatalogueEntry& e = cat.entries[static_cast<std::size_t>(jobs[j].entry)];
      skipped_here.push_back({cat.info.file_name, e.name, e.model, reasons[j]});
    }
    if (!cache_paths[c].empty()) {
      std::vector<const FurnitureModel*> ptrs;
      for (std::size_t m = first_model; m < lib.models.size(); ++m) ptrs.push_back(&lib.models[m]);
      furniture_detail::writeAssetCache(cache_paths[c], ptrs, skipped_here);
      // Older files of this catalogue (other keys: a previous package or loader) go.
      std::error_code ec;
      const std::string stem = std::filesystem::path(lib.catalogues[c].info.file_name).stem().string() + "-";
      for (const auto& f : std::filesystem::directory_iterator(options.cache_dir, ec)) {
        const std::string n = f.path().filename().string();
        if (n.rfind(stem, 0) == 0 && f.path() != cache_paths[c] && n.size() == stem.size() + 20) std::filesystem::remove(f.path(), ec);
      }
    }
    for (SkippedModel& sk : skipped_here) lib.skipped.push_back(std::move(sk));
  }
  lib.load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (lib.models.empty()) {
    std::string list;
    for (const std::string& p : paths) list += (list.empty() ? "" : ", ") + p;
    if (list.empty()) list = "(none given)";
    std::string why;
    for (std::size_t i = 0; i < lib.skipped.size() && i < 3; ++i)
      why += "; " + lib.skipped[i].catalogue + " " + lib.skipped[i].name + ": " + lib.skipped[i].reason;
    throw InputError("no usable furniture model in the catalogues " + list + why + "; " + catalogueInstallHint());
  }
  return lib;
}

}  // namespace pose_aware_depth
