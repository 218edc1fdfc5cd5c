#pragma once
// Public RGB-D datasets into the dataset folder format (dataset_io.h, docs/DATASET.md): what
// `padepth import` runs.
//
// 7-Scenes (and ScanNet's exported frames, same layout): a folder of frame-XXXXXX.color.{png,jpg},
// frame-XXXXXX.depth.png (uint16 millimetres, 0 and 65535 invalid) and frame-XXXXXX.pose.txt (4x4
// camera-to-world, row-major text), or seq-NN/ sub-folders of such frames (scene id NN each). The
// intrinsics come from camera-intrinsics.txt (3x3; in the sequence folder, else in the source folder),
// default fx = fy = 585, cx = 320, cy = 240. The depth is imported as it is: in 7-Scenes it is not
// registered to the colour camera (docs/DATASET.md says what that means).
//
// TUM RGB-D: rgb.txt and depth.txt ("stamp path" lines, '#' comments), depth PNG uint16 with scale
// 5000 (z = value / 5000 m, 0 invalid), groundtruth.txt ("stamp tx ty tz qx qy qz qw": optical colour
// camera -> motion-capture world) and accelerometer.txt ("stamp ax ay az") when present. Each colour
// frame takes the depth and ground truth with the nearest stamp within max_gap_s. Intrinsics: given,
// or the fr1 / fr2 / fr3 defaults of the dataset's site (fr1: 517.3, 516.5, 318.6, 255.3; fr2: 520.9,
// 521.0, 325.1, 249.7; fr3: 535.4, 539.2, 320.1, 247.6), the camera taken from the folder name
// (..._freiburg1_...) unless named. fr1 and fr2 colour images are distorted (published k1, k2, p1,
// p2, k3: fr1 0.2624, -0.9531, -0.0054, 0.0026, 1.1633; fr2 0.2312, -0.7849, -0.0033, -0.0001, 0.9172):
// they are undistorted with OpenCV (colour bilinear, depth nearest) when asked, refused otherwise.
//
// Pose: from a given up and floor offset (in the source's world frame), else from the floor estimator
// over each scene's frames (floor_estimator.h); each frame's T_world_cam is then moved into a floor
// world (z up, floor z = 0; floorWorldFromWorld), so T and pitch / roll / height agree. A TUM sequence
// without ground truth gets a per-frame single-frame estimate (accelerometer as the up hint when
// present; a still accelerometer's specific force points up, assumed in the optical frame).
// Pose matrices are re-orthonormalised (SVD) when within rigid_tolerance of a rotation, refused
// beyond it with the file named.
//
// Frames: per sequence, source order (sorted frame number or stamp); every > 1 keeps the frames whose
// index i (0-based, in that order) has i % every == 0; each kept frame is one row, ids 0, 1, 2, ...
// in output order. A frame that cannot be read is an InputError naming its file.
// Splits: by scene (splitScenes) when there are several; a single scene is split into contiguous
// blocks of time: train = the first frames, then validation, then test (the last 15 %), so
// neighbouring frames never straddle train and test.
// Output: checked first (output_path.h: never the source or a folder holding it; an existing folder
// only with `overwrite` and only a dataset folder padepth wrote), written to a staging folder beside
// `out` and renamed at the end (staging_folder.h): complete or absent, also when stopped by SIGINT /
// SIGTERM (checked between frames).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/floor/floor_estimator.h"

namespace pose_aware_depth {

enum class ImportFormat { kSevenScenes, kTum };
/// "7scenes" or "tum"; InputError otherwise.
ImportFormat parseImportFormat(const std::string& name);

struct ImportOptions {
  ImportFormat format = ImportFormat::kSevenScenes;
  std::string src;
  std::string out;
  bool overwrite = false;  ///< replace an existing `out`, only when it is a dataset folder padepth wrote
  int every = 1;  ///< >= 1
  /// The floor by hand (world frame of the source's poses): up (any length) and D with up . p = D.
  bool manual_floor = false;
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double floor_offset = 0.0;
  /// Intrinsics by hand (fx, fy, cx, cy; the size comes from the images); else the format's default.
  bool manual_intrinsics = false;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  /// TUM: "fr1", "fr2", "fr3", or empty (from the folder name).
  std::string tum_camera;
  /// TUM distortion: "" (refuse distorted cameras), "published" (the camera's coefficients), "none"
  /// (declare the images rectified), or "k1,k2,p1,p2,k3".
  std::string distortion;
  double max_gap_s = 0.02;         ///< TUM association
  bool skip_unmatched = false;     ///< TUM: skip (and count) colour frames without a match instead of failing
  double rigid_tolerance = 1e-2;   ///< max |R - orthonormalised R| accepted
  std::uint64_t split_seed = 1;
  int png_level = 1;
  FloorEstimatorOptions floor;
};

struct ImportedScene {
  int scene_id = 0;
  std::string source;       ///< the folder or file the scene came from
  std::size_t frames = 0;   ///< rows written
  bool estimated = false;   ///< floor from the estimator (else given or per frame)
  FloorEstimate floor;      ///< when estimated
};

struct ImportReport {
  std::size_t frames = 0;
  std::size_t skipped_unmatched = 0;
  std::vector<ImportedScene> scenes;
  std::vector<int> train_scenes, val_scenes, test_scenes;  ///< by scene (several scenes)
  std::size_t train_frames = 0, val_frames = 0, test_frames = 0;
  std::string split_kind;   ///< "by scene" or "by contiguous time blocks"
  CameraIntrinsics intrinsics;  ///< of the first frame
  std::size_t duplicate_stamps = 0;  ///< TUM: colour frames whose stamp repeats an earlier one (skipped)
  /// What was skipped or assumed on the way (an empty seq-NN folder, duplicate stamps), one line each.
  std::vector<std::string> notes;
};

/// Runs the import. InputError (naming the file, line or frame and the fix) for any bad input; on
/// failure nothing is left at `out`.
ImportReport importDataset(const ImportOptions& options);

/// Nearly rigid 4x4 -> rigid: R by SVD (U V^T, det +1). InputError "<what>: ..." when the bottom row is
/// not 0 0 0 1 (within tolerance), a value is not finite, or max |R - U V^T| > tolerance.
Eigen::Isometry3d orthonormalisePose(const Eigen::Matrix4d& M, double tolerance, const std::string& what);

}  // namespace pose_aware_depth
