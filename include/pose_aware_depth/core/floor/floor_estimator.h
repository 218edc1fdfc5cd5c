#pragma once
// Gravity's "up" and the floor plane from depth images: the pose prior (pitch, roll, height) of real
// RGB-D data that comes without one (public datasets, a bag without an IMU), and a check of an
// IMU-derived prior against what the depth shows.
//
// Frames: each frame is a z-depth image (CV_32FC1, metres, NaN invalid; CONVENTIONS.md), its pinhole
// intrinsics and T_world_cam (optical camera -> an ARBITRARY world frame, e.g. a SLAM map whose z is not
// up). A single frame uses T_world_cam = identity: the "world" is then the camera's optical frame.
//
// Result: `up` (unit, world frame) and `floor_offset` D such that a world point p lies
//   height(p) = up . p - D   metres above the floor (floor: up . p = D).
// For a camera at T_world_cam = (R, t): gravity in its optical frame g = -R^T up, height = up . t - D;
// hence pitch and roll by camera_pose.h (poseFromGravity). For a single frame (T = identity) the
// camera's height is -D and g = -up.
//
// Method (deterministic: all sampling is seeded):
//  1. Pixels on a grid (at most max_points_per_frame per frame; up to max_frames frames, evenly spread)
//     are back-projected with a local normal from the depth at +-normal_step_px (skipped at depth
//     edges), turned to face the camera that saw them.
//  2. Normal clustering on the sphere (seeded RANSAC over the normals, cone cluster_angle_deg): the
//     dominant directions (walls, floor, table tops, ceiling). The up candidate is the dominant
//     direction closest to the cameras' average up (the mean of the image -y axes in the world; for
//     hand-held and robot cameras it averages near up), or to options.up_hint when set; it must lie
//     within max_up_angle_deg of it. Directions within 15 deg of the closest one compete by support
//     (a single frame at a steep pitch and strong roll sees a side wall about as close to its image up
//     as the floor, which then fills far more of the view).
//  3. Horizontal planes: points whose normal is within horizontal_angle_deg of up, grouped by height
//     (window of +-inlier_distance_m); each group with enough support gets a plane fit (PCA, with an
//     inlier re-selection). Up is refined to the support-weighted mean of those planes' normals, and
//     steps 3 repeat (refine_iterations).
//  4. Floor = the LOWEST horizontal plane with enough support (min_floor_points and
//     min_floor_fraction of the horizontal points), not the largest: a counter or table top can fill
//     more of the view than the floor. D = up . (centroid of its inliers).
// When no horizontal plane has enough support, estimateFloor throws InputError that names the
// manual fix (options.manual_fix, or a default naming --up X,Y,Z --floor-offset D for a sequence and
// --pitch-deg / --roll-deg / --cam-height-m for a single frame).
//
// Limits: a floor that is never visible cannot be found; the lowest visible upward-facing plane (e.g.
// a table) is then taken for it and the height is wrong by that plane's height. Upward-facing points
// below the floor (mirror reflections in real depth) that form a coherent plane would be taken for it.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

struct FloorEstimatorOptions {
  int max_points_per_frame = 4000;  ///< about this many grid-subsampled pixels per frame (stride floor(sqrt(W H / n)))
  int max_frames = 100;             ///< frames used from a longer sequence, evenly spread
  double min_depth_m = 0.2;         ///< depth outside [min, max] is ignored
  double max_depth_m = 8.0;
  /// Neighbour distance for normals, pixels; 0: max(2, width / 40) (a wide baseline: Kinect-like depth
  /// noise of ~1 cm at 2.5 m tilts normals from closer neighbours out of the horizontal cone).
  int normal_step_px = 0;
  /// Box radius (pixels) over which inverse depth is averaged (valid pixels only) before points and
  /// normals are taken; 0: off. For depth with pixel-independent noise of a few percent (a network's
  /// prediction, a noisy sensor), where the neighbours' differences would otherwise be mostly noise and
  /// the edge test would drop most pixels. Inverse depth is affine in (u, v) on a plane, so a plane
  /// stays a plane away from its edges.
  int smooth_px = 0;
  double cluster_angle_deg = 12.0;     ///< cone of a normal cluster
  int cluster_hypotheses = 200;        ///< RANSAC draws per cluster
  int max_clusters = 8;
  double min_cluster_fraction = 0.03;  ///< a dominant direction holds at least this share of normals
  /// The up candidate must lie within this angle of the cameras' average up (or of up_hint).
  double max_up_angle_deg = 75.0;
  /// When non-zero: use this (world frame, any length) instead of the cameras' average up, e.g. the
  /// up of an IMU-derived prior that is being checked.
  Eigen::Vector3d up_hint = Eigen::Vector3d::Zero();
  double horizontal_angle_deg = 20.0;  ///< normals within this of up count as horizontal surfaces
  double inlier_distance_m = 0.03;     ///< half-width of a plane's height window / inlier distance
  int refine_iterations = 3;
  int min_floor_points = 50;           ///< a floor needs at least this many inliers
  double min_floor_fraction = 0.02;    ///< ... and this share of the horizontal points
  std::uint64_t seed = 1;
  /// Named in the error when no floor is found; empty: a default (see above).
  std::string manual_fix;
};

/// One depth frame of the input.
struct FloorFrame {
  cv::Mat depth;                  ///< CV_32FC1, metres (z-depth), NaN invalid
  CameraIntrinsics intrinsics;    ///< of the depth image
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();  ///< optical camera -> world
};

/// A horizontal (upward-facing) plane found on the way; the floor is one of them.
struct HorizontalPlane {
  double offset = 0.0;     ///< up . p of its inliers' centroid, metres (world frame)
  int inliers = 0;
  double rms_m = 0.0;      ///< RMS distance of the inliers to their own fitted plane
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< its own fitted normal (world)
};

struct FloorEstimate {
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< unit, world frame
  double floor_offset = 0.0;  ///< D: floor = {p : up . p = D}, metres
  int inliers = 0;            ///< floor points within inlier_distance_m of the floor plane
  double residual_m = 0.0;    ///< RMS of up . p - D over the floor inliers
  /// Angle between the floor's own fitted normal and `up` (rad): large when the floor disagrees with
  /// the other horizontal planes (a sloped floor, bad poses).
  double floor_tilt_rad = 0.0;
  /// 1-sigma uncertainty of up (rad) and of D (m): the fit's standard errors (inlier noise / sqrt(n)
  /// over the planes' extent) combined with floor_tilt_rad; they do not see systematic depth errors.
  double up_sigma_rad = 0.0;
  double offset_sigma_m = 0.0;
  Eigen::Vector3d floor_centroid = Eigen::Vector3d::Zero();  ///< of the floor inliers (world)
  int points = 0;             ///< points with a valid depth and normal that were used
  int horizontal_points = 0;  ///< of those, on horizontal surfaces
  int frames_used = 0;
  /// The cameras' average up (or the hint) and the angle between it and `up` (rad).
  Eigen::Vector3d reference_up = Eigen::Vector3d::UnitZ();
  double angle_to_reference_rad = 0.0;
  std::vector<HorizontalPlane> planes;  ///< horizontal planes with support, lowest first
};

/// Estimates up and the floor from the frames (at least one). InputError for no frames, a depth image
/// that is not CV_32FC1 or does not match its intrinsics, a non-rigid T_world_cam, and when no floor is
/// found (the message names the manual fix).
FloorEstimate estimateFloor(const std::vector<FloorFrame>& frames, const FloorEstimatorOptions& options = {});

/// The same for one frame (T_world_cam = identity: up is in the camera's optical frame).
FloorEstimate estimateFloorSingleFrame(const cv::Mat& depth, const CameraIntrinsics& intrinsics,
                                       const FloorEstimatorOptions& options = {});

/// Pitch, roll, height of a camera at T_world_cam (in the estimate's world frame).
CameraPose poseFromFloor(const FloorEstimate& floor, const Eigen::Isometry3d& T_world_cam);
/// The same from a user's up (any length, non-zero) and floor offset D.
CameraPose poseFromFloor(const Eigen::Vector3d& up, double floor_offset, const Eigen::Isometry3d& T_world_cam);

/// The rigid transform A from the estimate's world to a floor world (z = up, floor at z = 0), with the
/// smallest rotation taking up to +z: A * T_world_cam is the T_world_cam of the dataset format
/// (poseFromWorldTransform(A * T) == poseFromFloor(up, D, T)). InputError for a zero or non-finite up.
Eigen::Isometry3d floorWorldFromWorld(const Eigen::Vector3d& up, double floor_offset);

/// 1-sigma uncertainty of a camera's pitch, roll (rad) and height (m) from the estimate's up_sigma_rad
/// and offset_sigma_m: pitch ~ up_sigma, roll ~ up_sigma / sin(pitch) (capped at pi), height
/// combines offset_sigma with up_sigma times the camera's horizontal distance to the floor centroid.
CameraPose poseSigmaFromFloor(const FloorEstimate& floor, const Eigen::Isometry3d& T_world_cam);

}  // namespace pose_aware_depth
