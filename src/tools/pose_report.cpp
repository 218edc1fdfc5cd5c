#include "pose_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "pose_aware_depth/core/training/subset_sampler.h"

namespace pose_aware_depth {
namespace cli {

std::string poseReport(const std::vector<PoseSample>& rows, int bar_width) {
  std::ostringstream o;
  std::set<int> scenes;
  for (const PoseSample& r : rows) scenes.insert(r.scene_id);
  o << rows.size() << " rows in " << scenes.size() << " scenes\n";
  if (rows.empty()) return o.str();
  struct Axis {
    PoseAxis axis;
    const char* unit;
    double scale;
  };
  const Axis axes[] = {{PoseAxis::kPitch, "deg", 180.0 / M_PI},
                       {PoseAxis::kRoll, "deg", 180.0 / M_PI},
                       {PoseAxis::kHeight, "m", 1.0}};
  for (const Axis& a : axes) {
    double sum = 0.0, sum2 = 0.0, lo = INFINITY, hi = -INFINITY;
    for (const PoseSample& r : rows) {
      const CameraPose p = r.prior();
      const double v = (a.axis == PoseAxis::kPitch ? p.pitch : a.axis == PoseAxis::kRoll ? p.roll : p.height) * a.scale;
      sum += v;
      sum2 += v * v;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    const double n = static_cast<double>(rows.size());
    const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    char line[200];
    std::snprintf(line, sizeof(line), "\n%s (%s): mean %.3f, sd %.3f, min %.3f, max %.3f\n",
                  poseAxisName(a.axis), a.unit, mean, sd, lo, hi);
    o << line << renderPoseHistogram(poseHistogram(rows, a.axis), bar_width);
  }
  return o.str();
}

}  // namespace cli
}  // namespace pose_aware_depth
