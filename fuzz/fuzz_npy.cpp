// libFuzzer target: NumPy .npy float32 arrays (array_io.h readNpy).
#include "fuzz_support.h"
#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/base/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = padepth_fuzz::writeInput(data, size, ".npy");
  try {
    const std::vector<cv::Mat> planes = pose_aware_depth::readNpy(path);
    if (planes.empty()) padepth_fuzz::broken("readNpy returned no planes without an error");
    for (const cv::Mat& p : planes) {
      if (p.type() != CV_32FC1 || !p.isContinuous() || p.size() != planes[0].size()) {
        padepth_fuzz::broken("planes are not contiguous CV_32FC1 of one size");
      }
    }
  } catch (const pose_aware_depth::InputError&) {
  }
  return 0;
}
