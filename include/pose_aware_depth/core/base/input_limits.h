#pragma once
// Size limits on what an input (a file, a message, a flag) may ask the program to allocate. A size
// read from a hostile or corrupt input must be refused with a message before any buffer is made,
// not become a multi-gigabyte allocation, a stall or an allocator's exception.
//
// Images (maps written by `padepth encode`, images and depth in bags and topics): each side at most
// kMaxImageSide pixels and at most kMaxImagePixels pixels in all (64 Mpx: 256 MiB per float plane,
// about 8 times a 4K UHD frame). Model inputs are tighter (model_contract.h).
#include <cstdint>
#include <string>

namespace pose_aware_depth {

constexpr std::int64_t kMaxImageSide = 1 << 16;             ///< pixels
constexpr std::int64_t kMaxImagePixels = std::int64_t(1) << 26;  ///< width * height

/// Empty when 1 <= width, height <= max_side and width * height <= max_pixels; else what is wrong,
/// e.g. "1000000x1000000 pixels is more than 67108864 pixels (the limit)". No overflow for any
/// int64 arguments.
std::string imageSizeProblem(std::int64_t width, std::int64_t height, std::int64_t max_side = kMaxImageSide,
                             std::int64_t max_pixels = kMaxImagePixels);

}  // namespace pose_aware_depth
