#pragma once
// Ray tracing furnished rooms with Embree: one BVH per catalogue model (built on first use, kept for
// the renderer's lifetime) instanced into one scene per room together with the room shell.
//
// Pixel (u, v) casts r = R_world_cam K^-1 (u, v, 1)^T from the camera centre, as render.h does; the
// hit parameter along that non-unit ray is the z-depth (CONVENTIONS.md), NaN where the ray leaves the
// room through a window or door (the outside is drawn in sky colours but has no depth). Colour: the
// model's texture (bilinear, alpha-tested cut-outs skipped) or MTL colour, the shell's procedural
// materials; shading: the room's point lights with shadow rays, ambient light scaled by a few
// ambient-occlusion rays, Blinn-Phong highlights of materials with a specular colour; then an
// automatic exposure (the frame's mean brightness brought to a target) times RenderOptions::exposure,
// and the encoder of pixel_encoding.h (gamma, sensor noise).
//
// Determinism: each pixel is a pure function of (room, intrinsics, pose, options); ambient-occlusion
// directions and noise are hashed from (seed, scene id, frame id, pixel), so any thread count gives
// byte-identical images.
#include <memory>

#include <Eigen/Geometry>

#include "pose_aware_depth/core/furniture/asset_library.h"
#include "pose_aware_depth/core/furniture/furnished_room.h"
#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/synth/render.h"

namespace pose_aware_depth {

struct FurnishedRenderOptions {
  int ambient_occlusion_rays = 2;    ///< per pixel; 0: none
  double ambient_occlusion_m = 0.5;  ///< AO ray length
  bool shadows = true;               ///< shadow rays to the lights that have them
  bool auto_exposure = true;         ///< scale the frame's mean linear brightness to 0.2 first
};

/// A room's Embree scene (prepared once, rendered from many cameras; thread-safe to render).
class FurnishedRoomScene {
 public:
  ~FurnishedRoomScene();
  const FurnishedRoom& room() const { return room_; }
  struct Impl;  ///< the Embree objects (private to src/core/furniture)
  const Impl* impl() const { return impl_.get(); }

 private:
  friend class FurnitureRenderer;
  FurnishedRoomScene() = default;
  FurnishedRoom room_;
  std::unique_ptr<Impl> impl_;
};

class FurnitureRenderer {
 public:
  /// The library must outlive the renderer. InputError when Embree cannot start on this CPU.
  explicit FurnitureRenderer(const AssetLibrary& library);
  ~FurnitureRenderer();
  FurnitureRenderer(const FurnitureRenderer&) = delete;
  FurnitureRenderer& operator=(const FurnitureRenderer&) = delete;

  const AssetLibrary& library() const { return library_; }
  struct Impl;  ///< the Embree device and model BVHs (private to src/core/furniture)

  /// Builds the room's scene (its models' BVHs on first use). Thread-safe.
  std::shared_ptr<const FurnishedRoomScene> prepare(const FurnishedRoom& room) const;

  /// Renders the room seen by a camera with these intrinsics at T_world_cam (optical -> world).
  /// options.threads bands of rows; options.ambient_occlusion is ignored (occlusion is ray traced
  /// here, furnished_options). InputError for invalid intrinsics or a non-rigid pose.
  RenderedFrame render(const FurnishedRoomScene& scene, const CameraIntrinsics& intrinsics,
                       const Eigen::Isometry3d& T_world_cam, const RenderOptions& options = {},
                       const FurnishedRenderOptions& furnished_options = {}) const;

 private:
  const AssetLibrary& library_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pose_aware_depth
