// Pose files that cannot be camera-to-world are refused (import_source.h): a floor far better explained
// by the inverse matrices, and cameras below the floor.
#include "import_source.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace import_detail {

namespace {

/// How many times more floor points the inverse matrices must put on one plane before the files are
/// called world-to-camera (right files: the floor of every frame lands on one plane; inverted ones
/// scatter it, measured 19,127 against 83 floor inliers on a 7-Scenes sequence).
constexpr double kInverseSupportFactor = 4.0;

}  // namespace

FloorEstimate floorOfPosedScene(const std::vector<FloorFrame>& frames, const FloorEstimatorOptions& options,
                                const std::string& source) {
  FloorEstimate as_given;
  std::string as_given_error;
  try {
    as_given = estimateFloor(frames, options);
  } catch (const InputError& e) {
    as_given_error = e.what();
  }
  // The other reading of the files: world-to-camera matrices, whose inverses are the cameras' poses.
  std::vector<FloorFrame> inverted = frames;
  for (FloorFrame& f : inverted) f.T_world_cam = f.T_world_cam.inverse();
  int inverse_inliers = 0;
  try {
    inverse_inliers = estimateFloor(inverted, options).inliers;
  } catch (const InputError&) {
    inverse_inliers = 0;
  }
  const int given_inliers = as_given_error.empty() ? as_given.inliers : 0;
  if (frames.size() >= 2 && inverse_inliers > kInverseSupportFactor * std::max(1, given_inliers)) {
    std::ostringstream m;
    m << source << ": the pose files look like world-to-camera matrices, not camera-to-world: as given they put "
      << given_inliers << " floor points of " << frames.size() << " frames on one plane, their inverses "
      << inverse_inliers << " (the same floor seen from every frame). 7-Scenes pose.txt holds camera-to-world "
      << "(camera pose in the world); invert the matrices and import again";
    throw InputError(m.str());
  }
  if (!as_given_error.empty()) throw InputError(source + ": " + as_given_error);
  return as_given;
}

void checkCamerasAboveFloor(const SourceScene& s, const Eigen::Vector3d& up, double floor_offset, bool manual) {
  double lowest = std::numeric_limits<double>::infinity();
  std::size_t below = 0, lowest_at = 0, posed = 0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    if (!s.frames[i].has_pose) continue;
    ++posed;
    const double h = poseFromFloor(up, floor_offset, s.frames[i].T).height;
    if (h < -kBelowFloorToleranceM) ++below;
    if (h < lowest) {
      lowest = h;
      lowest_at = i;
    }
  }
  if (below == 0) return;
  std::ostringstream m;
  m << s.source << ": " << below << " of " << posed << " cameras lie below the floor (lowest " << fmt(lowest)
    << " m, " << s.frames[lowest_at].pose_what << "): ";
  if (manual) {
    m << "--up " << fmt(up.x()) << "," << fmt(up.y()) << "," << fmt(up.z()) << " --floor-offset " << fmt(floor_offset)
      << " is likely wrong: up must point against gravity in the world frame of the poses (try the opposite "
      << "direction), and D is the floor's up . p; or leave both out to estimate the floor";
  } else {
    m << "the poses are likely world-to-camera matrices (invert them) or the floor estimate took a ceiling; set "
      << "the floor by hand with --up X,Y,Z --floor-offset D";
  }
  throw InputError(m.str());
}

}  // namespace import_detail
}  // namespace pose_aware_depth
