#include "pose_aware_depth/core/base/input_limits.h"

namespace pose_aware_depth {

std::string imageSizeProblem(std::int64_t width, std::int64_t height, std::int64_t max_side,
                             std::int64_t max_pixels) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width < 1 || height < 1) return size + " pixels is empty (each side must be at least 1)";
  if (width > max_side || height > max_side) {
    return size + " pixels has a side longer than " + std::to_string(max_side) + " pixels (the limit)";
  }
  if (width > max_pixels / height) {  // width * height > max_pixels without overflowing
    return size + " pixels is more than " + std::to_string(max_pixels) + " pixels in all (the limit)";
  }
  return "";
}

}  // namespace pose_aware_depth
