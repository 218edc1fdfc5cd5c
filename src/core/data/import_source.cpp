// File readers shared by the import's format readers (import_source.h).
#include "import_source.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <system_error>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace import_detail {

namespace fs = std::filesystem;

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Why a source file cannot be read, for messages: a link loop, a dangling link, a missing file.
std::string unreadable(const std::string& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec.value() == ELOOP) {
    return path + ": a symbolic link that points to itself (or into a loop of links), not the " + what +
           "; replace it with the file";
  }
  if (fs::is_symlink(fs::symlink_status(path, ec)) && !fs::exists(st)) {
    return path + ": a symbolic link to a file that does not exist, not the " + what;
  }
  if (fs::is_directory(st)) return path + ": a folder, not the " + what;
  return path + ": missing " + what;
}

cv::Mat readImage(const std::string& path, int flags) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(unreadable(path, "image file"));
  cv::Mat m;
  try {
    m = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": cannot decode the image (" + e.what() + ")");
  }
  if (m.empty()) throw InputError(path + ": cannot decode the image (corrupt or not an image)");
  return m;
}

/// Depth in metres (NaN invalid) from a 16-bit PNG.
cv::Mat readDepth(const std::string& path, const SourceScene& s) {
  const cv::Mat raw = readImage(path, cv::IMREAD_UNCHANGED);
  if (raw.type() != CV_16UC1)
    throw InputError(path + ": expected a 16-bit single-channel depth PNG, got a " + std::to_string(raw.channels()) +
                     "-channel image of depth " + std::to_string(raw.elemSize1() * 8) + " bits");
  cv::Mat m(raw.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < raw.rows; ++r) {
    const std::uint16_t* a = raw.ptr<std::uint16_t>(r);
    float* b = m.ptr<float>(r);
    for (int c = 0; c < raw.cols; ++c)
      b[c] = (a[c] == 0 || (s.invalid_65535 && a[c] == 65535)) ? nan : static_cast<float>(a[c] * s.depth_scale);
  }
  return m;
}

std::vector<double> numbersIn(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(unreadable(path, "text file"));
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot open the file");
  std::vector<double> v;
  std::string tok;
  while (f >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
      throw InputError(path + ": '" + tok + "' is not a finite number");
    v.push_back(x);
  }
  return v;
}

/// Reads, checks and (TUM fr1/fr2) undistorts one frame: rgb CV_8UC3 R, G, B and depth metres.
void loadFrame(SourceScene* s, const SourceFrame& f, cv::Mat* rgb, cv::Mat* depth) {
  const cv::Mat bgr = readImage(f.colour, cv::IMREAD_COLOR);
  *depth = readDepth(f.depth, *s);
  if (depth->size() != bgr.size()) {
    std::ostringstream m;
    m << f.depth << ": depth is " << depth->cols << "x" << depth->rows << " but the colour image " << f.colour << " is "
      << bgr.cols << "x" << bgr.rows << " (colour and depth must have one size)";
    throw InputError(m.str());
  }
  if (s->k.width == 0) {
    s->k.width = bgr.cols;
    s->k.height = bgr.rows;
    s->k.validate(s->source + " intrinsics");
  } else if (bgr.cols != s->k.width || bgr.rows != s->k.height) {
    std::ostringstream m;
    m << f.colour << ": image is " << bgr.cols << "x" << bgr.rows << " but the sequence's first frame is " << s->k.width
      << "x" << s->k.height;
    throw InputError(m.str());
  }
  cv::cvtColor(bgr, *rgb, cv::COLOR_BGR2RGB);
  if (!s->dist.empty()) {
    cv::Mat K = (cv::Mat_<double>(3, 3) << s->k.fx, 0, s->k.cx, 0, s->k.fy, s->k.cy, 0, 0, 1);
    cv::Mat m1, m2;
    cv::initUndistortRectifyMap(K, s->dist, cv::Mat(), K, rgb->size(), CV_32FC1, m1, m2);
    cv::Mat r2, d2;
    cv::remap(*rgb, r2, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::remap(*depth, d2, m1, m2, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
              cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    *rgb = r2;
    *depth = d2;
  }
}

}  // namespace import_detail
}  // namespace pose_aware_depth
