#pragma once
// Files for float32 maps (CPP maps, depth, error images): NumPy .npy, 32-bit float TIFF and a colour
// PNG for looking at them.
//
// A map is a list of C planes, each CV_32FC1 of the same H x W (the layout of CppMap::planes):
//   .npy        NPY format 1.0, dtype '<f4' (little-endian float32), C order; shape (H, W) for one plane,
//               (C, H, W) for several. numpy.load() reads it as is.
//   .tif/.tiff  32-bit IEEE float samples, uncompressed, one page per plane (page c = plane c; one plane
//               gives an ordinary single-page float TIFF). Several planes are not written as one
//               multi-channel image because OpenCV 4.6 stores 3-channel float TIFF as SGI LogLuv, a lossy
//               HDR colour encoding that drops negative values (checked: a round trip changed values by
//               up to 2.3); pages are exact. Tools that show only the first page show plane 0.
// The format is chosen by the extension (case-insensitive). Values are written bit for bit, NaN included.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/base/output_path.h"

namespace pose_aware_depth {

enum class ArrayFileFormat { kNpy, kTiff };

/// The format of a path by its extension: .npy, or .tif / .tiff. InputError naming the path otherwise.
ArrayFileFormat arrayFileFormat(const std::string& path);

/// Writes planes (at least one, all CV_32FC1 and of one size; any row stride) by extension. InputError
/// naming the path when the planes are unusable, the extension is unknown or the file cannot be written.
void writeFloatPlanes(const std::string& path, const std::vector<cv::Mat>& planes);
/// Reads a file written by writeFloatPlanes (or any .npy of dtype '<f4', C order, 2 or 3 dimensions;
/// any TIFF whose pages are all 1-channel 32-bit float of one size). Planes are CV_32FC1, contiguous.
/// InputError naming the path for a missing, truncated or unsupported file.
std::vector<cv::Mat> readFloatPlanes(const std::string& path);

/// The same for one explicit format, whatever the extension.
void writeNpy(const std::string& path, const std::vector<cv::Mat>& planes);
std::vector<cv::Mat> readNpy(const std::string& path);
void writeFloatTiff(const std::string& path, const std::vector<cv::Mat>& planes);
std::vector<cv::Mat> readFloatTiff(const std::string& path);

/// A viewable 8-bit colour PNG of planes (side by side, left to right, when there are several),
/// colormap viridis (cv::COLORMAP_VIRIDIS: dark purple = lo, yellow = hi). Values are mapped linearly
/// from [lo, hi] to the 256 colours and clamped outside it; non-finite values are black. lo < hi, both
/// finite (InputError otherwise). The path must end in .png (InputError otherwise, or when it cannot be
/// written).
void writeColourPng(const std::string& path, const std::vector<cv::Mat>& planes, double lo, double hi);

/// The output request (output_path.h) for a file of these formats or a PNG figure, by the extension
/// (.npy, .tif / .tiff, anything else as .png): an existing file is replaced only when it starts with
/// that format's signature (so a figure replaces a figure, never a document).
OutputRequest arrayFileOutput(const std::string& flag, const std::string& path);

}  // namespace pose_aware_depth
