// libFuzzer target: frames.csv and frame list files (dataset_io.h readFramesCsv, readFrameList).
#include "fuzz_support.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = padepth_fuzz::writeInput(data, size, "_frames.csv");
  try {
    const auto records = pose_aware_depth::readFramesCsv(path);
    for (const auto& r : records) {
      // What the reader accepts, the rest of the code may rely on.
      if (r.id < 0 || r.scene_id < 0 || !r.intrinsics.problem().empty()) padepth_fuzz::broken("accepted a bad row");
      (void)pose_aware_depth::rgbPath("d", r.id);
    }
  } catch (const pose_aware_depth::InputError&) {
  }
  try {
    (void)pose_aware_depth::readFrameList(path);
  } catch (const pose_aware_depth::InputError&) {
  }
  return 0;
}
