#pragma once
// Private to the import (dataset_import.h): the source frames and scenes that the format readers find
// (import_seven_scenes.cpp, import_tum.cpp), the file readers they share (import_source.cpp), and what
// the conversion (dataset_import.cpp) writes from them.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/data/dataset_import.h"
#include "pose_aware_depth/core/floor/floor_estimator.h"

namespace pose_aware_depth {
namespace import_detail {

/// One source frame before conversion.
struct SourceFrame {
  std::string colour, depth;  // paths
  std::string pose_what;      // where the pose came from (for messages)
  bool has_pose = false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // source world <- optical camera
  bool has_accel = false;
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

struct SourceScene {
  int scene_id = 0;
  std::string source;
  CameraIntrinsics k;  // width/height 0 until the first image is read
  double depth_scale = 0.001;      // metres per depth unit
  bool invalid_65535 = false;
  cv::Mat dist;                    // empty: no undistortion
  std::vector<SourceFrame> frames;
};

/// Shortest text of a number, for messages.
std::string fmt(double v);
/// Reads an image (cv::imread flags). InputError naming the path for a missing file, a symbolic link
/// that leads nowhere or to itself, or an undecodable one.
cv::Mat readImage(const std::string& path, int flags);
/// Depth in metres (NaN invalid) from a 16-bit PNG, with the scene's scale and invalid values.
cv::Mat readDepth(const std::string& path, const SourceScene& s);
/// The whitespace-separated numbers of a text file; InputError naming the file and the bad token.
std::vector<double> numbersIn(const std::string& path);
/// Reads, checks and (TUM fr1/fr2) undistorts one frame: rgb CV_8UC3 R, G, B and depth metres.
void loadFrame(SourceScene* s, const SourceFrame& f, cv::Mat* rgb, cv::Mat* depth);

/// The scenes of a 7-Scenes folder (one flat folder, or seq-NN sub-folders; empty ones are skipped and
/// named in report->notes).
std::vector<SourceScene> scanSevenScenes(const ImportOptions& o, ImportReport* report);
/// The one scene of a TUM RGB-D folder (skipped colour frames are counted in the report).
std::vector<SourceScene> scanTum(const ImportOptions& o, ImportReport* report);

/// A camera this far below the floor (m) is below it beyond depth noise.
constexpr double kBelowFloorToleranceM = 0.05;

/// The floor of a posed scene (estimateFloor over `frames`), refused with InputError naming `source`
/// and the likely cause when the pose files cannot be camera-to-world: their inverses put several
/// times more floor points on one plane (world-to-camera files). Other failures as estimateFloor's.
FloorEstimate floorOfPosedScene(const std::vector<FloorFrame>& frames, const FloorEstimatorOptions& options,
                                const std::string& source);
/// Refuses (InputError naming the scene and the likely cause: the up or D given by hand, or
/// world-to-camera files) a floor that puts posed cameras of `s` more than kBelowFloorToleranceM below it.
void checkCamerasAboveFloor(const SourceScene& s, const Eigen::Vector3d& up, double floor_offset, bool manual);

}  // namespace import_detail
}  // namespace pose_aware_depth
