// padepth import: 7-Scenes / TUM RGB-D folders into a dataset folder (dataset_import.h).
#include <cmath>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "preset_flags.h"
#include "pose_aware_depth/core/data/dataset_import.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/stop_signals.h"

namespace pose_aware_depth {
namespace {

std::vector<double> numberList(const cli::ArgParser& p, const std::string& name, std::size_t n) {
  std::vector<double> v;
  std::stringstream s(p.str(name));
  std::string tok;
  while (std::getline(s, tok, ',')) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
      throw cli::UsageError("--" + name + ": '" + p.str(name) + "' is not " + std::to_string(n) +
                            " comma-separated numbers");
    v.push_back(x);
  }
  if (v.size() != n)
    throw cli::UsageError("--" + name + ": expected " + std::to_string(n) + " comma-separated numbers, got " +
                          std::to_string(v.size()));
  return v;
}

int runImport(const std::vector<std::string>& args) {
  cli::ArgParser p("import",
                   "Convert a public RGB-D dataset (7-Scenes / ScanNet exported frames, TUM RGB-D) into a dataset "
                   "folder (docs/DATASET.md) with pitch, roll and height from the floor (estimated, or given).");
  p.option("format", "F", "7scenes or tum", "", true);
  p.option("src", "DIR", "the dataset folder: 7scenes: frame-XXXXXX.{color.png|color.jpg,depth.png,pose.txt} or "
           "seq-NN/ sub-folders of them (one scene each); tum: rgb.txt, depth.txt, [groundtruth.txt, "
           "accelerometer.txt]", "", true);
  p.option("out", "DIR", "the dataset folder to write (written complete or not at all)", "", true);
  p.flag("overwrite", "replace an existing --out folder, only when it is a dataset folder padepth wrote (never the "
         "source, nor a folder with other files)");
  p.option("every", "N", "keep the source frames whose index i (0-based, per sequence) has i % N == 0", "1");
  p.option("up", "X,Y,Z", "gravity's up in the world frame of the source's poses (with --floor-offset); "
           "default: estimated from the depth");
  p.option("floor-offset", "D", "the floor plane up . p = D in that world frame, metres (with --up)");
  p.option("intrinsics", "FX,FY,CX,CY", "pinhole intrinsics in pixels; default: 7scenes camera-intrinsics.txt or "
           "585,585,320,240; tum the fr1/fr2/fr3 values of the dataset's site");
  p.option("camera", "CAM", "tum: fr1, fr2 or fr3 (default: from the folder name, ..._freiburg1_...)");
  p.option("distortion", "D", "tum: 'published' (undistort fr1/fr2 colour and depth with the dataset's "
           "coefficients), 'none' (the images are rectified) or k1,k2,p1,p2,k3; fr1/fr2 without it are refused");
  p.option("max-gap", "S", "tum: largest stamp difference for associating depth and ground truth, seconds", "0.02");
  p.flag("skip-unmatched", "tum: skip colour frames without a depth / ground-truth match (counted) instead of "
         "failing");
  p.option("split-seed", "N", "seed of the scene split (several scenes)", "1");
  p.option("png-level", "L", "PNG compression 0..9", "1");
  p.epilog(
      "Splits: by scene when there are several (seq-NN folders); a single scene is split into contiguous\n"
      "blocks of time (train, then validation, then the last 15 % test), so neighbouring frames never\n"
      "straddle train and test. Depth: 7-Scenes millimetres (65535 invalid), TUM 1/5000 m; both are written\n"
      "as millimetres. 7-Scenes depth is not registered to the colour camera and is imported as it is.\n"
      "Pose matrices are re-orthonormalised when within 1e-2 of a rotation, refused beyond.\n\n"
      "examples:\n"
      "  padepth import --format 7scenes --src chess --out chess_ds --every 10\n"
      "  padepth import --format tum --src rgbd_dataset_freiburg1_desk --out desk_ds --distortion published");
  if (!p.parse(args)) return 0;

  ImportOptions o;
  try {
    o.format = parseImportFormat(p.str("format"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--format: ") + e.what());
  }
  o.src = p.str("src");
  o.out = p.str("out");
  o.overwrite = p.on("overwrite");
  o.every = p.integer("every");
  if (o.every < 1) throw cli::UsageError("--every must be >= 1");
  if (p.isSet("up") != p.isSet("floor-offset")) throw cli::UsageError("--up and --floor-offset go together");
  if (p.isSet("up")) {
    const std::vector<double> u = numberList(p, "up", 3);
    o.up = Eigen::Vector3d(u[0], u[1], u[2]);
    if (!(o.up.norm() > 0)) throw cli::UsageError("--up must not be zero");
    o.floor_offset = p.num("floor-offset");
    o.manual_floor = true;
  }
  if (p.isSet("intrinsics")) {
    const std::vector<double> k = numberList(p, "intrinsics", 4);
    if (!(k[0] > 0) || !(k[1] > 0)) throw cli::UsageError("--intrinsics: fx and fy must be positive");
    o.manual_intrinsics = true;
    o.fx = k[0];
    o.fy = k[1];
    o.cx = k[2];
    o.cy = k[3];
  }
  if (p.isSet("camera")) {
    o.tum_camera = p.str("camera");
    if (o.tum_camera != "fr1" && o.tum_camera != "fr2" && o.tum_camera != "fr3")
      throw cli::UsageError("--camera must be fr1, fr2 or fr3");
  }
  o.distortion = p.str("distortion");
  o.max_gap_s = p.num("max-gap");
  if (!(o.max_gap_s >= 0)) throw cli::UsageError("--max-gap must be >= 0");
  o.skip_unmatched = p.on("skip-unmatched");
  o.split_seed = cli::unsignedFlag(p, "split-seed");
  o.png_level = p.integer("png-level");
  if (o.png_level < 0 || o.png_level > 9) throw cli::UsageError("--png-level must be in 0..9");

  catchStopSignals();  // Ctrl-C / SIGTERM: the staging folder is removed, exit 130 / 143
  const ImportReport r = importDataset(o);
  std::cout << "imported " << r.frames << " frames (" << r.scenes.size() << " scene(s), " << r.intrinsics.width << "x"
            << r.intrinsics.height << ", fx " << r.intrinsics.fx << " fy " << r.intrinsics.fy << " cx "
            << r.intrinsics.cx << " cy " << r.intrinsics.cy << ")\n";
  for (const std::string& note : r.notes) std::cout << "note: " << note << "\n";
  if (r.duplicate_stamps > 0)
    std::cout << "skipped " << r.duplicate_stamps << " colour frames whose stamp repeats an earlier one\n";
  if (r.skipped_unmatched > 0)
    std::cout << "skipped " << r.skipped_unmatched << " colour frames without a depth / ground-truth match\n";
  for (const ImportedScene& s : r.scenes) {
    std::cout << "scene " << s.scene_id << " (" << s.source << "): " << s.frames << " frames; ";
    if (s.estimated) {
      const FloorEstimate& f = s.floor;
      std::cout << "floor estimated from " << f.frames_used << " frames: up (" << f.up.x() << ", " << f.up.y() << ", "
                << f.up.z() << "), floor offset " << f.floor_offset << " m, " << f.inliers << " inliers, residual "
                << f.residual_m * 1000.0 << " mm, up uncertainty " << f.up_sigma_rad * 180.0 / M_PI << " deg, "
                << f.planes.size() << " horizontal plane(s), " << f.angle_to_reference_rad * 180.0 / M_PI
                << " deg from the cameras' average up\n";
    } else if (o.manual_floor) {
      std::cout << "floor given (--up, --floor-offset)\n";
    } else {
      std::cout << "no poses: each frame's own floor estimate\n";
    }
  }
  std::cout << "split " << r.split_kind << ": " << r.train_frames << " train / " << r.val_frames << " val / "
            << r.test_frames << " test frames\nwrote " << o.out << "\n";
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("import", "convert a 7-Scenes / TUM RGB-D folder into a dataset folder (pose from the floor)",
                      runImport);

}  // namespace pose_aware_depth
