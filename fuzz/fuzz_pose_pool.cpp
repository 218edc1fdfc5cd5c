// libFuzzer target: pose pool CSV (pose_pool_io.h readPosePoolCsv and the metadata it carries).
#include <cmath>

#include "fuzz_support.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = padepth_fuzz::writeInput(data, size, "_pool.csv");
  try {
    const pose_aware_depth::PosePool pool = pose_aware_depth::readPosePoolCsv(path);
    for (const auto& r : pool.rows) {
      if (!(r.pitch >= 0.0 && r.pitch <= M_PI) || !(std::abs(r.roll) <= M_PI) || r.scene_id < 0) {
        padepth_fuzz::broken("accepted a row outside the documented ranges");
      }
    }
    std::uint64_t seed = 0;
    pose_aware_depth::posePoolSceneSeed(pool.meta, &seed, path);
    (void)pose_aware_depth::posePoolSceneParams(pool.meta, {}, path);
  } catch (const pose_aware_depth::InputError&) {
  }
  return 0;
}
