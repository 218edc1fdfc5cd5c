// padepth synth: render the rows of a pose pool (or of a preset drawn on the fly) into a dataset
// folder (docs/DATASET.md), with scene-wise train / val / test lists and an optional contact sheet.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "cli.h"
#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/training/subset_sampler.h"
#include "preset_flags.h"
#include "scene_flags.h"
#include "synth_preview.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;

nlohmann::json sceneParamsJson(const SceneParams& p) {
  return {{"min_ceiling_m", p.min_ceiling_m},         {"max_ceiling_m", p.max_ceiling_m},
          {"empty_room", p.empty_room},               {"empty_room_ceiling_m", p.empty_room_ceiling_m},
          {"min_room_side_m", p.min_room_side_m},     {"max_room_side_m", p.max_room_side_m},
          {"max_alcoves", p.max_alcoves},             {"furniture_per_10m2", p.furniture_per_10m2},
          {"max_wall_items", p.max_wall_items}};
}

/// --realism: "off", "all" or a comma list of materials, clutter, thin, exposure, ao. Scene bits go to
/// *scene_bits, the renderer's ambient occlusion to *ao; *names gets the canonical list.
void parseRealism(const std::string& text, int* scene_bits, bool* ao, std::vector<std::string>* names) {
  static const std::vector<std::pair<std::string, int>> kNames = {
      {"materials", kRealismMaterials}, {"clutter", kRealismClutter}, {"thin", kRealismThin},
      {"exposure", kRealismExposure},   {"ao", 0}};
  *scene_bits = 0;
  *ao = false;
  names->clear();
  if (text == "off") return;
  std::vector<std::string> parts;
  if (text == "all") {
    for (const auto& n : kNames) parts.push_back(n.first);
  } else {
    std::stringstream ss(text);
    std::string part;
    while (std::getline(ss, part, ',')) parts.push_back(part);
  }
  for (const std::string& part : parts) {
    bool found = false;
    for (const auto& n : kNames) {
      if (part != n.first) continue;
      found = true;
      if (n.second) *scene_bits |= n.second;
      else *ao = true;
    }
    if (!found) {
      throw cli::UsageError("--realism: unknown option '" + part + "' (expected off, all or a comma list of "
                            "materials, clutter, thin, exposure, ao)");
    }
  }
  for (const auto& n : kNames) {
    if ((n.second && (*scene_bits & n.second)) || (!n.second && *ao)) names->push_back(n.first);
  }
}

/// Progress on stderr: a redrawn bar on a terminal, a line every 10 % otherwise (logs stay short).
class Progress {
 public:
  Progress(std::size_t total, bool enabled)
      : total_(total), enabled_(enabled), tty_(::isatty(2) != 0), start_(std::chrono::steady_clock::now()) {}

  void update(std::size_t done, bool final = false) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = rate > 0 ? (total_ - done) / rate : 0.0;
    const int decile = total_ ? static_cast<int>(10 * done / total_) : 10;
    if (!tty_ && !final && decile == last_decile_) return;
    last_decile_ = decile;
    const int width = 30;
    const int filled = total_ ? static_cast<int>(width * done / total_) : width;
    char buf[200];
    std::snprintf(buf, sizeof(buf), "[%s%s] %zu/%zu  %.1f frames/s  ETA %.0f s", std::string(filled, '#').c_str(),
                  std::string(width - filled, '-').c_str(), done, total_, rate, eta);
    std::cerr << (tty_ ? "\r" : "") << buf << (tty_ && !final ? "" : "\n") << std::flush;
  }

 private:
  std::size_t total_;
  bool enabled_, tty_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_;
};

int runSynth(const std::vector<std::string>& args) {
  cli::ArgParser p("synth",
                   "Render a dataset folder (rgb/, depth/, frames.csv, meta.json, splits/) from a pose pool "
                   "(--poses, written by `padepth poses` or `padepth subset`) or from a preset drawn on the fly "
                   "(--preset with --count).");
  p.option("poses", "FILE", "pose pool CSV whose rows are rendered (its scene_seed and scene.* metadata "
                            "rebuild the rooms the poses were drawn in)");
  p.option("count", "N", "with --preset: number of frames to draw and render");
  p.option("seed", "S", "with --preset: seed of the poses and scenes; with --poses: scene seed used only when "
                        "the pool does not record one", "0");
  p.option("out", "DIR", "dataset folder to write (created; must not hold a dataset unless --overwrite)", "", true);
  p.option("width", "PX", "image width", "320");
  p.option("height", "PX", "image height", "240");
  p.option("fx", "PX", "focal length along u", "300");
  p.option("fy", "PX", "focal length along v (default: fx)");
  p.option("cx", "PX", "principal point column (default: (width - 1) / 2)");
  p.option("cy", "PX", "principal point row (default: (height - 1) / 2)");
  p.option("noise", "SIGMA", "Gaussian sensor noise on RGB, standard deviation in 8-bit levels (0 = none)", "0");
  p.option("realism", "off|all|LIST",
           "sim-to-real generator options (default off: today's look, byte-identical): all, or a comma list of "
           "materials (woven fabric, speckled stone, painted walls with low-frequency variation, specular "
           "highlights), clutter (objects on the floor and on tables), thin (chairs, stools, lamps on 1-4 cm legs "
           "and poles), exposure (0.6-1.6 x per room), ao (ambient occlusion); with --preset the cameras keep "
           "clear of the added objects",
           "off");
  p.option("threads", "T", "worker threads, 0 = all cores (the output does not depend on it)", "0");
  p.option("png-level", "L", "PNG compression level 0..9 (1 = fast; output is lossless at any level)", "1");
  p.option("split-seed", "S", "seed of the scene-wise train/val/test split (default: the scene seed)");
  p.option("preview", "FILE", "also write a contact sheet PNG: RGB, depth and CPP map side by side");
  p.option("preview-count", "N", "frames on the contact sheet (evenly spaced over the dataset)", "6");
  p.option("cpp-ceiling-m", "M", "ceiling height C of the CPP maps on the contact sheet", "3.0");
  p.flag("overwrite", "write into a dataset folder padepth wrote (files with the same names are replaced; never a "
         "folder without the dataset's meta.json)");
  p.flag("quiet", "no progress bar");
  cli::addPresetFlags(p, false);
  cli::addSceneFlags(p);
  p.epilog(
      "Frames keep the pool's row ids (rgb/NNNNNN.png, depth/NNNNNN.png). Depth is z-depth in millimetres\n"
      "(16-bit, 0 = invalid), RGB 8-bit; see docs/DATASET.md. splits/train.txt, val.txt and test.txt list\n"
      "frame ids by scene: test = 15 % of the scenes, validation = 10 % of the remaining training scenes.\n"
      "The same pool, intrinsics and noise give byte-identical files for any --threads.\n\n"
      "examples:\n"
      "  padepth poses --preset interiornet --count 20000 --seed 1 --out pool.csv\n"
      "  padepth subset --pool pool.csv --kind uniform --count 5000 --seed 2 --out subset.csv\n"
      "  padepth synth --poses subset.csv --out data/uniform --preview sheet.png\n"
      "  padepth synth --preset scannet --count 2000 --seed 3 --noise 2 --out data/scannet\n"
      "  padepth synth --scenes furniture --preset uniform --count 50 --seed 1 --out data/furnished");
  if (!p.parse(args)) return 0;
  int realism_bits = 0;
  bool realism_ao = false;
  std::vector<std::string> realism_names;
  parseRealism(p.str("realism"), &realism_bits, &realism_ao, &realism_names);

  SceneSourceKind scenes = cli::sceneKindFromFlags(p);
  FurnishedScenesOptions furniture_options = cli::furnitureOptionsFromFlags(p);
  const bool from_pool = p.isSet("poses");
  if (from_pool == p.isSet("preset"))
    throw cli::UsageError("give exactly one of --poses FILE or --preset NAME (with --count)");
  if (from_pool && p.isSet("count")) throw cli::UsageError("--count goes with --preset; --poses renders every row");
  if (!from_pool && !p.isSet("count")) throw cli::UsageError("--preset needs --count N");

  CameraIntrinsics k;
  k.width = p.integer("width");
  k.height = p.integer("height");
  k.fx = p.num("fx");
  k.fy = p.isSet("fy") ? p.num("fy") : k.fx;
  k.cx = p.isSet("cx") ? p.num("cx") : (k.width - 1) / 2.0;
  k.cy = p.isSet("cy") ? p.num("cy") : (k.height - 1) / 2.0;
  if (!k.problem().empty()) throw cli::UsageError("intrinsics: " + k.problem());
  const double noise = p.num("noise");
  if (noise < 0) throw cli::UsageError("--noise must be >= 0");
  int threads = p.integer("threads");
  if (threads < 0) throw cli::UsageError("--threads must be >= 0");
  if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int png_level = p.integer("png-level");
  if (png_level < 0 || png_level > 9) throw cli::UsageError("--png-level must be in 0..9");
  const int preview_count = p.integer("preview-count");
  if (preview_count < 1) throw cli::UsageError("--preview-count must be >= 1");
  const double cpp_ceiling = p.num("cpp-ceiling-m");
  if (!(cpp_ceiling > 0)) throw cli::UsageError("--cpp-ceiling-m must be > 0");

  // The outputs after the flags, before any rendering: an existing --out only with --overwrite and only when it
  // is a dataset folder padepth wrote (synth writes into it: files of other names stay).
  OutputRequest out_request = datasetFolderOutput("--out", p.str("out"), /*replaced_whole=*/false);
  out_request.overwrite_flag = true;
  out_request.overwrite = p.on("overwrite");
  if (p.isSet("poses")) out_request.inputs.emplace_back("--poses", p.str("poses"));
  const std::string out = checkOutputPath(out_request);
  if (p.isSet("preview")) {
    OutputRequest preview = arrayFileOutput("--preview", p.str("preview"));
    preview.inputs = out_request.inputs;
    checkOutputPath(preview);
  }
  // The rows to render and the rooms they live in.
  std::vector<PoseSample> rows;
  PosePoolMeta pool_meta;
  std::uint64_t scene_seed = cli::unsignedFlag(p, "seed");
  SceneParams scene_params;
  nlohmann::json source;
  if (from_pool) {
    const PosePool pool = readPosePoolCsv(p.str("poses"));
    rows = pool.rows;
    pool_meta = pool.meta;
    if (!posePoolSceneSeed(pool_meta, &scene_seed, p.str("poses")))
      std::cerr << "padepth synth: warning: " << p.str("poses") << " records no scene_seed; using --seed "
                << scene_seed << " (rooms may not match the poses)\n";
    scene_params = posePoolSceneParams(pool_meta, SceneParams{}, p.str("poses"));
    if (p.isSet("realism") && scene_params.realism != realism_bits) {
      std::cerr << "padepth synth: warning: " << p.str("poses") << " was drawn with scene realism "
                << scene_params.realism << ", rendering with " << realism_bits << ": cameras may end up inside "
                << "the added objects (draw the pool with the same options, or use --preset)\n";
    }
    if (p.isSet("realism")) scene_params.realism = realism_bits;
    // The pool's rooms decide; a --scenes that names others is a mistake worth a warning.
    const SceneSourceKind pool_scenes = cli::poolSceneSource(pool_meta, &furniture_options.params, p.str("poses"));
    if (p.isSet("scenes") && scenes != pool_scenes)
      std::cerr << "padepth synth: warning: " << p.str("poses") << " was drawn in " << sceneSourceKindName(pool_scenes)
                << " rooms; rendering those, not --scenes " << sceneSourceKindName(scenes) << "\n";
    scenes = pool_scenes;
    source = {{"kind", "pose pool"}, {"path", fs::absolute(p.str("poses")).string()}};
  }
  std::shared_ptr<const FurnishedScenes> furnished;
  if (scenes == SceneSourceKind::kFurniture) {
    if (realism_bits || realism_ao)
      throw cli::UsageError("--realism applies to procedural rooms; furnished rooms have their own materials and "
                            "ray-traced occlusion");
    furnished = cli::openFurnishedScenes(furniture_options, p.on("quiet"));
  }
  if (!from_pool) {
    const PosePreset preset = cli::presetFromFlags(p);
    scene_params.realism = realism_bits;  // cameras are placed clear of the added objects
    const int count = p.integer("count");
    if (count < 1) throw cli::UsageError("--count must be >= 1");
    rows = generatePosePoolIn(preset, count, scene_seed, cli::sceneSourceFor(scenes, scene_seed, scene_params, furnished),
                            threads);
    pool_meta = makePosePoolMeta(preset, scene_seed, count, scene_params);
    cli::recordSceneSource(scenes, furniture_options.params, &pool_meta);
    source = {{"kind", "preset"}, {"preset", preset.name}, {"description", describePosePreset(preset)}};
  }
  if (rows.empty()) throw InputError(p.str("poses") + ": the pose pool has no rows");

  createDatasetFolder(out, /*overwrite=*/true);

  // Render and write in parallel over frames; each frame depends only on its row (noise keyed by the
  // row id), so the files are the same for any thread count and order.
  RenderOptions ropt;
  ropt.threads = 1;
  ropt.noise_sigma = noise;
  ropt.ambient_occlusion = realism_ao;
  std::vector<FrameRecord> records(rows.size());
  std::atomic<std::size_t> next{0}, done{0}, not_free{0};
  std::mutex error_mutex;
  std::string first_error;
  std::set<int> models_used;
  auto worker = [&]() {
    int cached_scene = -1;
    Scene scene;
    std::shared_ptr<const FurnishedRoomScene> room;
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= rows.size()) return;
      try {
        const PoseSample& row = rows[i];
        if (row.scene_id != cached_scene) {
          if (furnished) {
            room = furnished->prepare(furnished->room(scene_seed, row.scene_id));
            scene = room->room().proxy;
            const std::vector<int> used = modelsUsed(room->room());
            std::lock_guard<std::mutex> lock(error_mutex);
            models_used.insert(used.begin(), used.end());
          } else {
            scene = makeScene(scene_seed, row.scene_id, scene_params);
          }
          cached_scene = row.scene_id;
        }
        RenderOptions o = ropt;
        o.frame_id = static_cast<std::uint64_t>(row.id);
        const Eigen::Isometry3d T = row.worldFromCamera();
        // A camera outside the room or inside furniture renders nonsense: count them for a warning.
        if (!isCameraPositionFree(scene, row.position, 0.0)) ++not_free;
        const RenderedFrame f = furnished ? furnished->render(*room, k, T, o) : renderFrame(scene, k, T, o);
        writeFrameImages(out, row.id, f.rgb, f.depth, png_level);
        records[i] = makeFrameRecord(row.id, row.scene_id, k, T);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (first_error.empty()) first_error = e.what();
        next = rows.size();  // stop the others
        return;
      }
      ++done;
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress(rows.size(), !p.on("quiet"));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  while (done < rows.size()) {
    {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!first_error.empty()) break;
    }
    progress.update(done);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  for (auto& th : pool) th.join();
  if (!first_error.empty()) throw InputError(first_error);
  progress.update(done, true);
  if (not_free > 0)
    std::cerr << "padepth synth: warning: " << not_free << " of " << rows.size()
              << " cameras are outside their room or inside furniture (was the pool made with another "
                 "scene seed or other scene parameters?)\n";
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // frames.csv, splits, meta.json.
  writeFramesCsv((fs::path(out) / "frames.csv").string(), records);
  const std::uint64_t split_seed = p.isSet("split-seed") ? cli::unsignedFlag(p, "split-seed") : scene_seed;
  const SceneSplit split = splitScenes(sceneIdsOf(rows), split_seed);
  fs::create_directories(fs::path(out) / "splits");
  auto sceneList = [](const std::vector<int>& s) {
    std::ostringstream o;
    for (std::size_t i = 0; i < s.size(); ++i) o << (i ? " " : "") << s[i];
    return o.str();
  };
  const std::vector<std::pair<std::string, const std::vector<int>*>> parts = {
      {"train", &split.train}, {"val", &split.validation}, {"test", &split.test}};
  for (const auto& part : parts) {
    writeFrameList((fs::path(out) / "splits" / (part.first + ".txt")).string(), frameIdsInScenes(records, *part.second),
                   part.first + " frames of scenes: " + sceneList(*part.second));
  }
  nlohmann::json pool_json = nlohmann::json::object();
  for (const auto& kv : pool_meta.entries) pool_json[kv.first] = kv.second;
  nlohmann::json meta = {
      {"format", "pose_aware_depth dataset"},
      {"format_version", kDatasetFormatVersion},
      {"generator", "padepth synth"},
      {"generator_version", PADEPTH_VERSION},
      {"source", source},
      {"preset", pool_meta.get("preset", "")},
      {"seed", scene_seed},
      {"scene_seed", scene_seed},
      {"scene_params", sceneParamsJson(scene_params)},
      {"pose_pool_meta", pool_json},
      {"intrinsics", {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}, {"width", k.width}, {"height", k.height}}},
      {"render", {{"noise_sigma_8bit", noise}, {"png_level", png_level}, {"gamma", 2.2}}},
      {"frames", rows.size()},
      {"scenes", sceneIdsOf(rows).size()},
      {"splits", {{"seed", split_seed}, {"train_scenes", split.train}, {"val_scenes", split.validation},
                  {"test_scenes", split.test}, {"files", {"splits/train.txt", "splits/val.txt", "splits/test.txt"}}}},
      {"depth", "z-depth, uint16 millimetres, 0 = invalid"},
      {"rgb", "8-bit RGB, gamma 2.2"}};
  if (furnished) {
    // Only for furnished rooms, so procedural datasets keep their meta.json (and id).
    meta["scene_source"] = "furniture";
    meta["furniture"] = furnished->metaJson(models_used);
    meta["render"]["ambient_occlusion_rays"] = FurnishedRenderOptions{}.ambient_occlusion_rays;
    meta["render"]["auto_exposure"] = FurnishedRenderOptions{}.auto_exposure;
  }
  if (!realism_names.empty()) {
    // Only with options on, so datasets rendered with today's look keep their meta.json (and id).
    meta["scene_params"]["realism"] = scene_params.realism;
    meta["render"]["ambient_occlusion"] = realism_ao;
    meta["realism"] = realism_names;
  }
  writeMetaJson((fs::path(out) / "meta.json").string(), meta);

  if (p.isSet("preview")) {
    std::vector<DatasetFrame> frames;
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(preview_count), records.size());
    for (std::size_t j = 0; j < n; ++j) frames.push_back(readFrame(out, records[j * records.size() / n]));
    const cv::Mat sheet = cli::makeContactSheet(frames, cpp_ceiling);
    if (!cv::imwrite(p.str("preview"), sheet)) throw InputError(p.str("preview") + ": cannot write the contact sheet");
  }

  std::cout << "rendered " << rows.size() << " frames (" << meta["scenes"] << " scenes, " << k.width << "x"
            << k.height << ") in " << seconds << " s = " << rows.size() / seconds << " frames/s on " << threads
            << " threads\nsplit by scene: " << split.train.size() << " train / " << split.validation.size()
            << " val / " << split.test.size() << " test scenes\nwrote " << out << "\n";
  if (p.isSet("preview")) std::cout << "wrote " << p.str("preview") << "\n";
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("synth", "render a dataset folder (RGB, depth, frames.csv, splits) from poses or a preset",
                      runSynth);

}  // namespace pose_aware_depth
