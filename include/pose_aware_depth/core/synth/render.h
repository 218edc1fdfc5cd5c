#pragma once
// Ray-cast renderer for the procedural scenes of scene.h: RGB and exact z-depth from the same ray.
//
// Pixel (u, v) (integer pixel centres, CONVENTIONS.md) casts r_cam = K^-1 (u, v, 1)^T, r_z = 1, from the
// camera centre along R_world_cam r_cam; the hit parameter t along that (non-unit) ray is the z-depth.
// Shading: procedural albedo (scene.h Material) times ambient plus unshadowed Lambertian point lights,
// plus a Blinn-Phong highlight for materials with specular > 0, times the options' and the room's
// exposure, encoded with a 2.2 gamma to 8 bits; optional Gaussian sensor noise per pixel and channel,
// optional ambient occlusion (RenderOptions::ambient_occlusion).
//
// Determinism: each pixel is a pure function of (scene, intrinsics, pose, options); the noise of pixel
// i, channel c comes from a hash of (scene.dataset_seed, scene.scene_id, options.frame_id, i), never
// from a shared RNG, so any thread count and any run give byte-identical images.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {

struct RenderOptions {
  int threads = 1;             ///< row bands rendered in parallel; <= 0: std::thread::hardware_concurrency
  double noise_sigma = 0.0;    ///< sensor noise standard deviation in 8-bit levels (0..255 scale); 0: none
  std::uint64_t frame_id = 0;  ///< keys the sensor noise together with the scene's seed and id
  double exposure = 1.0;       ///< linear gain applied before the gamma
  bool shading = true;         ///< false: flat albedo (no lights), for debugging textures
  /// Screen-space ambient occlusion from the depth buffer (`synth --realism ao`): a pixel lying behind
  /// the chord of opposite neighbours at ~0.1 m (a crease: corners, the floor at the foot of objects) is
  /// darkened by up to 40 %; planes and convex edges are unchanged (render.cpp). Off: today's look.
  bool ambient_occlusion = false;
};

struct RenderedFrame {
  /// CV_8UC3, height x width, channel order R, G, B (not OpenCV's BGR: convert with
  /// cv::cvtColor(..., cv::COLOR_RGB2BGR) before cv::imwrite; dataset_io does this).
  cv::Mat rgb;
  /// CV_32FC1, height x width, z-depth in metres along the optical axis; NaN where the ray hits
  /// nothing (never inside a closed room; only rays parallel to the planes of an empty room).
  cv::Mat depth;
};

/// Renders the scene seen by a camera with these intrinsics whose optical frame is at T_world_cam
/// (optical camera -> world; world z up, floor z = 0). Throws InputError for invalid intrinsics or a
/// non-finite / non-orthonormal rotation. The camera should be at a free position
/// (isCameraPositionFree); from inside an object the object is invisible.
RenderedFrame renderFrame(const Scene& scene, const CameraIntrinsics& intrinsics,
                          const Eigen::Isometry3d& T_world_cam, const RenderOptions& options = {});

/// Throws InputError unless T_world_cam is a finite rigid transform (rotation orthonormal to 1e-6,
/// determinant +1): what every renderer checks before casting rays.
void validateCameraPose(const Eigen::Isometry3d& T_world_cam);

/// Throws InputError unless the options both renderers share are usable (noise_sigma finite and >= 0,
/// exposure finite and > 0).
void validateRenderOptions(const RenderOptions& options);

/// Linear albedo (RGB, [0, 1]) of `material` at a surface point with texture coordinates
/// (s, t) in metres (the two world axes spanning the face; for a cylinder side arc length and z).
/// Exposed for tests and previews.
Eigen::Vector3f materialAlbedo(const Material& material, double s, double t);

}  // namespace pose_aware_depth
