// libFuzzer target: 32-bit float TIFF pages (array_io.h readFloatTiff; the decoding is OpenCV's
// libtiff, the checks on what it returns are ours).
#include "fuzz_support.h"
#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/base/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = padepth_fuzz::writeInput(data, size, ".tif");
  try {
    const std::vector<cv::Mat> planes = pose_aware_depth::readFloatTiff(path);
    for (const cv::Mat& p : planes) {
      if (p.type() != CV_32FC1 || p.size() != planes[0].size()) padepth_fuzz::broken("pages differ in type or size");
    }
  } catch (const pose_aware_depth::InputError&) {
  }
  return 0;
}
