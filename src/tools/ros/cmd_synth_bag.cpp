// padepth synth-bag: a sequence bag from the generator (sequence_bag.h): colour + camera_info,
// ground-truth depth, a 200 Hz IMU and the robot's tf tree, for `padepth bag-eval` and the replay
// launch file.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "scene_flags.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/ros/bag_output.h"
#include "pose_aware_depth/ros/sequence_bag.h"

namespace pose_aware_depth {
namespace {

Eigen::Vector3d vector3(const cli::ArgParser& p, const std::string& name) {
  const std::string s = p.str(name);
  std::stringstream in(s);
  std::string part;
  std::vector<double> v;
  while (std::getline(in, part, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(part, &used));
      if (used != part.size() || !std::isfinite(v.back())) throw std::invalid_argument(part);
    } catch (const std::exception&) {
      throw cli::UsageError("--" + name + " '" + s + "': expected three numbers separated by commas, e.g. 0.04,-0.03,0.05");
    }
  }
  if (v.size() != 3) throw cli::UsageError("--" + name + " '" + s + "': expected three comma-separated numbers (x,y,z)");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

int runSynthBag(const std::vector<std::string>& args) {
  cli::ArgParser p("synth-bag",
                   "Write a sequence bag from the generator: a camera trajectory through a generated room with "
                   "colour images, camera_info, ground-truth depth, a simulated IMU and tf (lz4).");
  p.option("preset", "interiornet|scannet|robot",
           "trajectory preset (walking level camera, hand-held looking down, or a wheeled robot: straight runs, "
           "turns on the spot, stops, the camera on a rigid mount)",
           "interiornet")
      .option("mount-height-m", "H", "robot: camera centre above the floor on the rigid mount, in (0.05, 3) m", "0.45")
      .option("mount-pitch-deg", "P", "robot: mount pitch, in (0, 180) deg (90 = level, below 90 looks down)", "90")
      .option("mount-roll-deg", "R", "robot: mount roll, deg", "0")
      .option("seconds", "T", "length of the trajectory, s", "20")
      .flag("still", "the camera stands still at the trajectory's start for the whole sequence (a static "
                     "stretch: only the sensor noise changes; for scale-stability figures)")
      .option("rate", "HZ", "colour / ground-truth frame rate", "15")
      .option("seed", "S", "seed of the room, the trajectory and the IMU noise", "0")
      .option("scene", "ID", "scene id within the seed (another room)", "0")
      .option("out", "RUN.bag", "bag file to write (replaces only a bag padepth wrote)", "", true)
      .option("width", "PX", "image width", "320")
      .option("height", "PX", "image height", "240")
      .option("fx", "PX", "focal length along u (default: 300 * width / 320)")
      .option("fy", "PX", "focal length along v (default: fx)")
      .option("imu-rate", "HZ", "IMU rate", "200")
      .option("tf-rate", "HZ", "odometry tf rate (every image stamp gets a tf too)", "30")
      .option("start-stamp", "S", "stamp of the first frame, s since the epoch (> 0)", "1000")
      .option("accel-noise-sd", "A", "accelerometer white noise per sample and axis, m/s^2", "0.02")
      .option("gyro-noise-sd", "W", "gyroscope white noise per sample and axis, rad/s", "0.003")
      .option("accel-bias", "X,Y,Z", "constant accelerometer bias in imu_link, m/s^2", "0.04,-0.03,0.05")
      .option("gyro-bias", "X,Y,Z", "constant gyroscope bias in imu_link, rad/s", "0.002,-0.0015,0.001")
      .option("image-noise", "SIGMA", "colour sensor noise, 8-bit levels", "1.5")
      .option("threads", "N", "render threads (0: all cores)", "0")
      .option("dataset", "DIR", "also write the frames as a dataset folder (docs/DATASET.md; ids 0..n-1, "
                                "splits/test.txt lists all) for `padepth eval` on the same frames")
      .flag("compressed", "record colour and depth as a robot records them compressed: "
                          "/camera/color/image_raw/compressed (CompressedImage JPEG) and "
                          "/camera/depth_gt/image/compressedDepth (16UC1 PNG, mm) instead of the raw topics")
      .option("jpeg-quality", "Q", "JPEG quality of --compressed colour, 1..100", "90")
      .flag("quiet", "no progress on stderr");
  cli::addSceneFlags(p);
  p.epilog(
      "Topics: /camera/color/image_raw (rgb8) + /camera/color/camera_info, /camera/depth_gt/image (32FC1 m,\n"
      "NaN invalid, the colour stamps), /imu/data_raw (imu_link; specific force REP 145 and angular velocity\n"
      "with noise and bias, orientation_covariance[0] = -1), /tf (odom -> base_footprint -> camera_link) and\n"
      "/tf_static (camera_link -> camera_color_optical_frame, camera_link -> imu_link, rotated mounting).\n"
      "Size: about 0.35 MB per 320x240 frame with lz4 (docs/BAG_EVAL.md); 20 s at 15 Hz is ~100 MB.\n\n"
      "examples:\n"
      "  padepth synth-bag --preset interiornet --seconds 20 --rate 15 --seed 1 --out run.bag\n"
      "  padepth synth-bag --preset scannet --seconds 3 --out short.bag --dataset short_ds\n"
      "  padepth synth-bag --seconds 3 --compressed --out robot.bag   # as `rosbag record` of compressed topics\n"
      "  padepth synth-bag --preset robot --mount-height-m 1.2 --mount-pitch-deg 65 --out mast.bag\n"

      "  padepth synth-bag --scenes furniture --seconds 10 --seed 2 --out furnished.bag");
  if (!p.parse(args)) return 0;

  SequenceBagParams sp;
  sp.preset = p.str("preset");
  for (const char* f : {"mount-height-m", "mount-pitch-deg", "mount-roll-deg"}) {
    if (p.isSet(f) && sp.preset != "robot") throw cli::UsageError(std::string("--") + f + " needs --preset robot");
  }
  sp.mount_height_m = p.num("mount-height-m");
  sp.mount_pitch_deg = p.num("mount-pitch-deg");
  sp.mount_roll_deg = p.num("mount-roll-deg");
  sp.seconds = p.num("seconds");
  sp.still = p.on("still");
  sp.rate_hz = p.num("rate");
  const long long seed = p.integer64("seed");
  if (seed < 0) throw cli::UsageError("--seed must be >= 0");
  sp.seed = static_cast<std::uint64_t>(seed);
  sp.scene_id = p.integer("scene");
  sp.width = p.integer("width");
  sp.height = p.integer("height");
  if (p.isSet("fx")) sp.fx = p.num("fx");
  if (p.isSet("fy")) sp.fy = p.num("fy");
  if ((p.isSet("fx") && !(sp.fx > 0)) || (p.isSet("fy") && !(sp.fy > 0))) {
    throw cli::UsageError("--fx and --fy must be > 0");
  }
  sp.imu_rate_hz = p.num("imu-rate");
  sp.tf_rate_hz = p.num("tf-rate");
  sp.start_stamp_s = p.num("start-stamp");
  sp.accel_noise_sd = p.num("accel-noise-sd");
  sp.gyro_noise_sd = p.num("gyro-noise-sd");
  sp.accel_bias = vector3(p, "accel-bias");
  sp.gyro_bias = vector3(p, "gyro-bias");
  sp.image_noise_sigma = p.num("image-noise");
  sp.threads = p.integer("threads");
  if (p.isSet("dataset")) sp.dataset_dir = p.str("dataset");
  sp.compressed = p.on("compressed");
  sp.jpeg_quality = p.integer("jpeg-quality");
  sp.scenes = sceneSourceKindName(cli::sceneKindFromFlags(p));
  const FurnishedScenesOptions furniture = cli::furnitureOptionsFromFlags(p);
  sp.furniture_dir = furniture.catalogue_dir;
  sp.furniture_density = furniture.params.density;
  sp.furniture_people = furniture.params.people_probability;
  try {
    sp.validate();
  } catch (const InputError& e) {
    throw cli::UsageError(e.what());
  }

  const bool progress = !p.on("quiet");
  const bool tty = isatty(2) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  int last_decile = -1;
  // The outputs first: --out replaces only a bag padepth wrote, --dataset only a dataset folder.
  const std::string out = checkOutputPath(bagFileOutput("--out", p.str("out")));
  if (!sp.dataset_dir.empty()) {
    OutputRequest d = datasetFolderOutput("--dataset", sp.dataset_dir, /*replaced_whole=*/false);
    sp.dataset_dir = checkOutputPath(d);
  }
  const SequenceBagSummary s = writeSequenceBag(sp, out, [&](std::int64_t done, std::int64_t total) {
    if (!progress) return;
    const int decile = static_cast<int>(10 * done / std::max<std::int64_t>(1, total));
    if (!tty && decile == last_decile && done != total) return;
    last_decile = decile;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "%ssynth-bag: %lld/%lld frames, %.1f frames/s%s", tty ? "\r" : "",
                 static_cast<long long>(done), static_cast<long long>(total), done / std::max(1e-9, el),
                 tty && done != total ? "" : "\n");
  }, [](const std::string& w) { std::fprintf(stderr, "padepth synth-bag: warning: %s\n", w.c_str()); });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  constexpr double kDeg = 180.0 / M_PI;
  std::printf("wrote %s: %lld frames %dx%d at %g Hz, %lld IMU samples, %lld tf messages, %.2f s, %.1f MB (lz4), "
              "%.1f s to generate\n",
              out.c_str(), static_cast<long long>(s.frames), sp.width, sp.height, sp.rate_hz,
              static_cast<long long>(s.imu_samples), static_cast<long long>(s.tf_messages), s.duration_s,
              s.bytes / 1e6, wall);
  std::printf("  true pose: pitch %.1f..%.1f deg, roll %.1f..%.1f deg, height %.2f..%.2f m; ceiling %.2f m; "
              "min clearance %.2f m\n",
              s.min_pitch * kDeg, s.max_pitch * kDeg, s.min_roll * kDeg, s.max_roll * kDeg, s.min_height,
              s.max_height, s.scene_ceiling_m, s.min_clearance_m);
  if (!sp.dataset_dir.empty()) {
    std::printf("  dataset folder %s (list splits/test.txt)\n", sp.dataset_dir.c_str());
  }
  return 0;
}

}  // namespace
PADEPTH_REGISTER_VERB("synth-bag", "write a sequence bag (images, depth ground truth, IMU, tf) from the generator",
                      runSynthBag);
}  // namespace pose_aware_depth
