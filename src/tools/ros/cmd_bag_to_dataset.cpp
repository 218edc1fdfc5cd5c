// padepth bag-to-dataset: a recorded bag (colour, registered depth, camera_info, IMU / tf) -> a dataset
// folder for fine-tuning, with the nodelet's own pose prior per frame (bag_to_dataset.h).
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "bag_flags.h"
#include "cli.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/stop_signals.h"
#include "pose_aware_depth/ros/bag_to_dataset.h"

namespace pose_aware_depth {
namespace {

int runBagToDataset(const std::vector<std::string>& args) {
  cli::ArgParser p("bag-to-dataset",
                   "Turn a recorded bag into a dataset folder (docs/DATASET.md) for `padepth train --init`: colour, "
                   "depth registered to it, and per frame the pose prior the nodelet would give (its own pose code: "
                   "imu / tf / fixed, height source, max_pose_age).");
  p.option("bag", "BAG", "input bag (rosbag record, or `padepth synth-bag`)", "", true)
      .option("out", "DIR", "dataset folder to create (written under a temporary name, renamed when complete)", "",
              true)
      .flag("overwrite", "replace an existing --out folder, only when it is a dataset folder padepth wrote and "
                         "only once the new one is complete (never the bag, nor a folder with other files)");
  bag_flags::addPoseFlags(p, /*with_pose_model=*/false);
  bag_flags::addTopicFlags(p, "depth registered to the colour image: sensor_msgs/Image 16UC1 mm or 32FC1 m, or "
                              "CompressedImage compressedDepth (16UC1 / 32FC1 png)");
  p.option("every", "N", "keep colour image i (stamp order) when i % N == 0", "1")
      .option("min-motion-deg", "DEG", "keep a frame only when the camera turned at least DEG since the last kept "
                                       "one (or moved --min-motion-m); 0: off", "0")
      .option("min-motion-m", "M", "keep a frame only when the camera moved at least M metres since the last kept "
                                   "one (or turned --min-motion-deg); 0: off", "0")
      .option("stamp-tolerance", "S", "largest stamp difference when pairing image, camera_info and depth, s", "0.001")
      .option("reorder-window", "S", "bag time read past a frame's stamp before its pose is taken (late tf / IMU), s",
              "0.5")
      .option("scene-id", "ID", "scene_id of every row (give each bag its own when merging folders)", "0")
      .option("val-fraction", "F", "last-but-one contiguous block of the frames listed in splits/val.txt", "0.1")
      .option("test-fraction", "F", "last contiguous block of the frames listed in splits/test.txt", "0.1")
      .flag("floor-check", "compare each written frame's pose prior with the floor its depth shows (pitch, roll, "
                           "height; the core floor estimator) and report the disagreement: median / p90, frames "
                           "checked, frames without a floor (meta.json: floor_check). A systematic difference "
                           "(3 deg, 0.1 m) warns and names the likely cause: IMU mounting tf, camera height")
      .option("floor-check-every", "N", "with --floor-check: check every N-th written frame", "1")
      .flag("quiet", "no warnings on stderr");
  p.epilog(
      "Frames without a pose (the source still waiting), with a stale pose (older than max_pose_age), without\n"
      "camera_info or depth at the same stamp, undecodable, or of another size than the first are skipped and\n"
      "counted (meta.json: counts). Ids are the colour images' indices in the bag; splits are contiguous blocks\n"
      "of time (train, val, test) so neighbouring frames do not straddle train and test.\n"
      "Pose settings (gravity_frame, floor_frame, height_source, max_pose_age, fixed_*): --config, as the nodelet's.\n"
      "Exit status: 0 with at least one frame written, 1 when nothing could be converted (no folder is written),\n"
      "2 for bad flags or an --out that may not be written, 130 / 143 when stopped by SIGINT / SIGTERM (the\n"
      "staging folder is removed; one left by a killed run goes at the next run into the same folder).\n\n"
      "examples:\n"
      "  padepth bag-to-dataset --bag robot.bag --out data/robot --every 3\n"
      "  padepth bag-to-dataset --bag robot.bag --out data/robot --image-topic /camera/color/image_raw/compressed \\\n"
      "    --gt-topic /camera/aligned_depth_to_color/image_raw/compressedDepth --min-motion-deg 5 --min-motion-m 0.1");
  if (!p.parse(args)) return 0;

  FramePipelineConfig c;
  bag_flags::applyPoseFlags(p, &c, /*with_pose_model=*/false);
  if (c.pose.source == PoseSourceKind::kPredicted) {
    throw cli::UsageError("--pose-source predicted cannot label training data: use imu, tf or fixed");
  }
  BagToDatasetOptions o;
  o.bag_path = p.str("bag");
  o.out_dir = p.str("out");
  o.overwrite = p.on("overwrite");
  if (p.isSet("config")) o.inputs.emplace_back("--config", p.str("config"));
  o.topics = bag_flags::topics(p);
  o.pose = c.pose;
  o.imu = c.imu;
  o.every = p.integer64("every");
  if (o.every < 1) throw cli::UsageError("--every must be >= 1");
  o.min_motion_deg = p.num("min-motion-deg");
  o.min_motion_m = p.num("min-motion-m");
  if (o.min_motion_deg < 0 || o.min_motion_m < 0) throw cli::UsageError("--min-motion-deg and --min-motion-m must be >= 0");
  o.stamp_tolerance_s = p.num("stamp-tolerance");
  o.reorder_window_s = p.num("reorder-window");
  if (o.stamp_tolerance_s < 0 || o.reorder_window_s < 0) {
    throw cli::UsageError("--stamp-tolerance and --reorder-window must be >= 0");
  }
  o.scene_id = p.integer("scene-id");
  if (o.scene_id < 0) throw cli::UsageError("--scene-id must be >= 0");
  o.val_fraction = p.num("val-fraction");
  o.test_fraction = p.num("test-fraction");
  if (!(o.val_fraction >= 0 && o.test_fraction >= 0 && o.val_fraction + o.test_fraction < 1)) {
    throw cli::UsageError("--val-fraction and --test-fraction must be >= 0 and add up to less than 1");
  }
  const std::int64_t check_every = p.integer64("floor-check-every");
  if (check_every < 1) throw cli::UsageError("--floor-check-every must be >= 1");
  if (p.isSet("floor-check-every") && !p.on("floor-check")) {
    throw cli::UsageError("--floor-check-every needs --floor-check");
  }
  o.floor_check_every = p.on("floor-check") ? check_every : 0;
  const bool quiet = p.on("quiet");
  o.warn = [&](const std::string& w) {
    if (!quiet) std::cerr << "padepth bag-to-dataset: warning: " << w << "\n";
  };
  catchStopSignals();  // Ctrl-C / SIGTERM: the staging folder is removed, exit 130 / 143
  const BagToDatasetResult r = bagToDataset(o);
  const auto& n = r.counts;
  std::printf("%s: %lld colour images, %lld frames written to %s (pose source %s)%s\n", o.bag_path.c_str(),
              static_cast<long long>(n.at("colour_images").get<std::int64_t>()),
              static_cast<long long>(r.frames_written), o.out_dir.c_str(), poseSourceName(o.pose.source),
              r.complete ? "" : " -- INCOMPLETE: reading stopped early");
  std::printf("skipped: %lld waiting for a pose, %lld stale pose, %lld by --every, %lld little motion, %lld no "
              "camera_info, %lld no depth, %lld bad image, %lld bad depth, %lld bad camera_info, %lld size changed\n",
              static_cast<long long>(n.at("skipped_waiting_for_pose").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_stale_pose").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_every").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_little_motion").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_no_camera_info").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_no_depth").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_bad_image").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_bad_depth").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_bad_camera_info").get<std::int64_t>()),
              static_cast<long long>(n.at("skipped_size_changed").get<std::int64_t>()));
  if (!r.floor_check.is_null()) {
    const auto& f = r.floor_check;
    auto cell = [&](const char* key, const char* unit, int decimals) {
      if (f[key].is_null()) return std::string("n/a");
      char buf[96];
      std::snprintf(buf, sizeof(buf), "%.*f / %.*f %s", decimals, f[key]["median_abs"].get<double>(), decimals,
                    f[key]["p90_abs"].get<double>(), unit);
      return std::string(buf);
    };
    std::printf("floor check: %lld frames checked, %lld without a floor; prior - depth floor, median / p90 of |diff|: "
                "pitch %s, roll %s, height %s\n",
                static_cast<long long>(f["frames_checked"].get<std::int64_t>()),
                static_cast<long long>(f["frames_without_floor"].get<std::int64_t>()), cell("pitch_deg", "deg", 2).c_str(),
                cell("roll_deg", "deg", 2).c_str(), cell("height_m", "m", 3).c_str());
    if (!r.floor_check_not_judged.empty()) {
      std::printf("floor check: %s\n", r.floor_check_not_judged.c_str());
    } else if (r.floor_check_warning.empty()) {
      std::printf("floor check: the pose prior agrees with the depth's floor\n");
    } else {
      // Also under --quiet: a wrong prior would label every frame wrong.
      std::printf("floor check: WARNING: %s\n", r.floor_check_warning.c_str());
    }
  }
  return 0;
}

}  // namespace
PADEPTH_REGISTER_VERB("bag-to-dataset", "turn a recorded bag into a dataset folder with the nodelet's pose prior",
                      runBagToDataset);
}  // namespace pose_aware_depth
