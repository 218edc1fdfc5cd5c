// padepth poses: generate a pose pool (scenes + camera poses, nothing rendered) from a preset.
#include <iostream>

#include "cli.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_report.h"
#include "preset_flags.h"
#include "scene_flags.h"

namespace pose_aware_depth {
namespace {

int runPoses(const std::vector<std::string>& args) {
  cli::ArgParser p("poses", "Generate a pose pool: scene ids and camera poses drawn from a preset, "
                            "nothing rendered. Prints the pool's pitch, roll and height histograms.");
  p.option("count", "N", "number of pool rows", "", true);
  p.option("seed", "S", "seed of the poses and of the scenes (makeScene(seed, scene_id))", "0");
  p.option("out", "FILE", "pose pool CSV to write", "", true);
  p.option("threads", "T", "worker threads, 0 = all cores (the pool does not depend on it)", "0");
  cli::addPresetFlags(p);
  cli::addSceneFlags(p);
  p.epilog(
      "Every preset parameter can be overridden; angles in degrees, heights in metres. Cameras keep\n"
      "--clearance-m from walls, furniture, floor and ceiling, and stay below each room's ceiling\n"
      "minus --ceiling-margin-m. The CSV records the seed and all parameters in '# key=value' lines.\n\n"
      "example:\n"
      "  padepth poses --preset interiornet --count 20000 --seed 1 --out pool.csv\n"
      "  padepth poses --preset scannet --count 5000 --seed 2 --roll-sd-deg 8 --out pool.csv\n"
      "  padepth poses --scenes furniture --preset uniform --count 3000 --seed 4 --out furnished_pool.csv");
  if (!p.parse(args)) return 0;
  const std::string out = checkOutputPath(posePoolCsvOutput("--out", p.str("out")));
  const PosePreset preset = cli::presetFromFlags(p);
  const int count = p.integer("count");
  if (count < 1) throw cli::UsageError("--count must be >= 1");
  const int threads = p.integer("threads");
  if (threads < 0) throw cli::UsageError("--threads must be >= 0");
  const std::uint64_t seed = cli::unsignedFlag(p, "seed");
  const SceneParams scene_params;
  const SceneSourceKind scenes = cli::sceneKindFromFlags(p);
  const FurnishedScenesOptions furniture = cli::furnitureOptionsFromFlags(p);
  std::shared_ptr<const FurnishedScenes> furnished;
  if (scenes == SceneSourceKind::kFurniture) furnished = cli::openFurnishedScenes(furniture, false);
  const std::vector<PoseSample> rows =
      generatePosePoolIn(preset, count, seed, cli::sceneSourceFor(scenes, seed, scene_params, furnished), threads);
  PosePoolMeta meta = makePosePoolMeta(preset, seed, count, scene_params);
  cli::recordSceneSource(scenes, furniture.params, &meta);
  writePosePoolCsv(out, rows, meta);
  std::cout << describePosePreset(preset) << "seed " << seed << "\n\n"
            << cli::poseReport(rows) << "\nwrote " << out << "\n";
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("poses", "generate a pose pool (scenes + camera poses) from a preset", runPoses);

}  // namespace pose_aware_depth
