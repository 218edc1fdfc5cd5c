#include "pose_aware_depth/core/geometry/pose_bins.h"

#include <cmath>
#include <cstdio>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace {
double toDisplay(PoseAxis axis, double value) {
  return axis == PoseAxis::kHeight ? value : value * 180.0 / M_PI;
}
double width(PoseAxis axis) {
  switch (axis) {
    case PoseAxis::kPitch: return kPitchBinDeg;
    case PoseAxis::kRoll: return kRollBinDeg;
    case PoseAxis::kHeight: return kHeightBinM;
  }
  return 1.0;
}
}  // namespace

int poseBin(PoseAxis axis, double value) {
  if (!std::isfinite(value)) {
    throw InputError(std::string("pose bin: non-finite ") + poseAxisName(axis) + " value");
  }
  // The small epsilon keeps exact edges (90 deg given as pi/2 rad, 1.5 m) in the bin they open,
  // despite the rad->deg round trip.
  return static_cast<int>(std::floor(toDisplay(axis, value) / width(axis) + 1e-9));
}

double poseBinLowerEdge(PoseAxis axis, int bin) { return bin * width(axis); }

std::string poseBinLabel(PoseAxis axis, int bin) {
  char buf[64];
  const double lo = poseBinLowerEdge(axis, bin), hi = poseBinLowerEdge(axis, bin + 1);
  if (axis == PoseAxis::kHeight) {
    std::snprintf(buf, sizeof(buf), "[%.1f, %.1f) m", lo, hi);
  } else {
    std::snprintf(buf, sizeof(buf), "[%g, %g) deg", lo, hi);
  }
  return buf;
}

const char* poseAxisName(PoseAxis axis) {
  switch (axis) {
    case PoseAxis::kPitch: return "pitch";
    case PoseAxis::kRoll: return "roll";
    case PoseAxis::kHeight: return "height";
  }
  return "?";
}

PoseAxis parsePoseAxis(const std::string& name) {
  if (name == "pitch") return PoseAxis::kPitch;
  if (name == "roll") return PoseAxis::kRoll;
  if (name == "height") return PoseAxis::kHeight;
  throw InputError("pose axis '" + name + "' is not one of pitch, roll, height");
}

}  // namespace pose_aware_depth
