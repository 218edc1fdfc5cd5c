// padepth encode: write the CPP pose map of one camera pose (cpp_encoder.h) as .npy or float TIFF, and
// optionally a colour PNG to look at.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include "cli.h"
#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/input_limits.h"
#include "pose_aware_depth/core/base/staged_file.h"

namespace pose_aware_depth {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int kMaxSide = 1 << 20;  // the encoder's limit

int sideFlag(const cli::ArgParser& p, const char* name) {
  const int n = p.integer(name);
  if (n < 1 || n > kMaxSide) {
    throw cli::UsageError(std::string("--") + name + " must be between 1 and " + std::to_string(kMaxSide) +
                          " pixels, got " + std::to_string(n));
  }
  return n;
}

double positiveFlag(const cli::ArgParser& p, const char* name) {
  const double v = p.num(name);
  if (!(v > 0.0)) {
    std::ostringstream s;
    s << "--" << name << " must be positive, got " << p.str(name);
    throw cli::UsageError(s.str());
  }
  return v;
}

double rangeFlag(const cli::ArgParser& p, const char* name, double lo, double hi) {
  const double v = p.num(name);
  if (v < lo || v > hi) {
    std::ostringstream s;
    s << "--" << name << " must be in [" << lo << ", " << hi << "], got " << p.str(name);
    throw cli::UsageError(s.str());
  }
  return v;
}

int runEncode(const std::vector<std::string>& args) {
  cli::ArgParser p("encode",
                   "Write the CPP pose map (Camera Pose Matters, CVPR 2021) of one camera pose: the "
                   "per-pixel encoding of pitch, roll and height that a pose-aware depth model reads "
                   "beside RGB.");
  p.option("width", "W", "image width, pixels (each side at most 1048576, W x H at most 67108864)", "", true);
  p.option("height", "H", "image height, pixels", "", true);
  p.option("fx", "F", "focal length along u, pixels", "", true);
  p.option("fy", "F", "focal length along v, pixels (default: --fx)");
  p.option("cx", "X", "principal point column, pixels (default: centred, (W - 1) / 2)");
  p.option("cy", "Y", "principal point row, pixels (default: centred, (H - 1) / 2)");
  p.option("pitch-deg", "P", "camera pitch, degrees in [0, 180]: 0 looks straight down, 90 horizontal", "",
           true);
  p.option("roll-deg", "R", "camera roll, degrees in [-180, 180]: positive = right side dips (horizon "
           "rises to the right)", "", true);
  p.option("cam-height-m", "M", "camera height above the floor, metres", "", true);
  p.option("ceiling", "C", "ceiling height above the floor of the encoding's empty room, metres", "3.0");
  p.option("variant", "V", "atan (the paper's CPP, radians in [0, pi/2]), clip (2 min(M, tau) / tau - 1, "
           "in [-1, 1]) or naive (3 constant planes: pitch, roll, height)", "atan");
  p.option("tau", "T", "clip distance of the clip variant, metres", "20");
  p.option("out", "FILE", "map to write: .npy (NumPy float32, H x W, naive 3 x H x W) or .tif/.tiff "
           "(32-bit float, one page per plane)", "", true);
  p.option("png", "FILE", "also write a colour visualisation (viridis) to this .png");
  p.epilog(
      "The map: for pixel (u, v), s = g . K^-1 (u, v, 1) with g the gravity direction in the camera;\n"
      "M = h / s where the ray hits the floor (s > 0), (C - h) / -s where it hits the ceiling, +inf at\n"
      "s = 0; atan: atan(M). A height outside (0, C) is not an error: rays that would meet a plane from\n"
      "the wrong side get 0 (atan) or -1 (clip) and the summary says the pose is outside the room.\n"
      "PNG colour range: atan [0, pi/2] rad, clip and naive [-1, 1] (naive: the three planes side by\n"
      "side; its roll plane, roll / 90 deg, is clamped beyond +-90 deg); dark purple = low, yellow = high.\n\n"
      "example:\n"
      "  padepth encode --width 320 --height 240 --fx 300 --pitch-deg 90 --roll-deg 0 --cam-height-m 1.5 \\\n"
      "      --out cpp.npy --png cpp.png");
  if (!p.parse(args)) return 0;

  CameraIntrinsics k;
  k.width = sideFlag(p, "width");
  k.height = sideFlag(p, "height");
  // The map is made in memory before it is written (float32, 1 plane, naive 3): refuse a size that
  // would be a multi-gigabyte allocation before making it.
  const std::string size_problem = imageSizeProblem(k.width, k.height, kMaxSide, kMaxImagePixels);
  if (!size_problem.empty()) {
    throw cli::UsageError("--width x --height: " + size_problem + "; a map is float32 (4 bytes per pixel and plane)");
  }
  k.fx = positiveFlag(p, "fx");
  k.fy = p.isSet("fy") ? positiveFlag(p, "fy") : k.fx;
  k.cx = p.isSet("cx") ? p.num("cx") : (k.width - 1) / 2.0;
  k.cy = p.isSet("cy") ? p.num("cy") : (k.height - 1) / 2.0;

  CppEncoderOptions opt;
  try {
    opt.variant = parseCppVariant(p.str("variant"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--variant: ") + e.what());
  }
  opt.ceiling_m = positiveFlag(p, "ceiling");
  opt.clip_tau_m = positiveFlag(p, "tau");

  const double pitch_deg = rangeFlag(p, "pitch-deg", 0.0, 180.0);
  const double roll_deg = rangeFlag(p, "roll-deg", -180.0, 180.0);
  const double height_m = p.num("cam-height-m");

  try {
    arrayFileFormat(p.str("out"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--out: ") + e.what());
  }
  const std::string out_path = checkOutputPath(arrayFileOutput("--out", p.str("out")));
  std::string png_path;
  if (p.isSet("png")) {
    png_path = p.str("png");
    std::string ext = png_path.size() >= 4 ? png_path.substr(png_path.size() - 4) : "";
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext != ".png") throw cli::UsageError("--png must name a .png file, got '" + png_path + "'");
    png_path = checkOutputPath(arrayFileOutput("--png", png_path));
  }

  const CppEncoder encoder(k, opt);
  const CameraPose pose{pitch_deg * kDeg, roll_deg * kDeg, height_m};
  const CppMap map = encoder.encode(pose);

  // Both outputs or neither: each is written under a temporary name and renamed at the end, so a PNG
  // that cannot be written leaves no map behind (and no half-written file is ever visible).
  StagedFile out_file(out_path);
  out_file.write([&](const std::string& path) { writeFloatPlanes(path, map.planes); });
  const bool atan = opt.variant == CppVariant::kAtan;
  std::unique_ptr<StagedFile> png_file;
  if (p.isSet("png")) {
    png_file = std::make_unique<StagedFile>(png_path);
    png_file->write([&](const std::string& path) {
      writeColourPng(path, map.planes, atan ? 0.0 : -1.0, atan ? 1.5707963267948966 : 1.0);
    });
  }
  out_file.commit();
  if (png_file) png_file->commit();

  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const cv::Mat& plane : map.planes) {
    double a, b;
    cv::minMaxLoc(plane, &a, &b);
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  }
  std::ostringstream line;
  line << "encode: " << cppVariantName(opt.variant) << " " << k.width << "x" << k.height << " (fx " << k.fx
       << " fy " << k.fy << " cx " << k.cx << " cy " << k.cy << "), pitch " << pitch_deg << " deg roll "
       << roll_deg << " deg height " << height_m << " m, ceiling " << opt.ceiling_m << " m: min " << lo
       << " max " << hi << (atan ? " rad" : "") << "; ";
  if (map.status.outside_room) {
    line << "pose OUTSIDE the room (height not in (0, " << opt.ceiling_m << ") m";
    if (opt.variant != CppVariant::kNaive) {
      line << ", " << map.status.fallback_pixels << " pixels set to " << (atan ? "0" : "-1");
    }
    line << ")";
  } else {
    line << "pose inside the room";
  }
  line << "; wrote " << out_path;
  if (p.isSet("png")) line << " and " << png_path;
  std::cout << line.str() << "\n";
  return 0;
}

}  // namespace

PADEPTH_REGISTER_VERB("encode", "write the CPP pose map of a camera pose (.npy / .tiff, optional .png)",
                      runEncode);

}  // namespace pose_aware_depth
