#pragma once
// Private to core/furniture: the Embree objects behind FurnitureRenderer and FurnishedRoomScene.
#include <embree3/rtcore.h>

#include <memory>
#include <mutex>
#include <vector>

#include "pose_aware_depth/core/furniture/furnished_render.h"

namespace pose_aware_depth {
namespace furniture_detail {

/// What an alpha-tested mesh's filter function needs to look its texels up.
struct AlphaMesh {
  const ModelMesh* mesh = nullptr;
  const ModelTexture* texture = nullptr;
};

/// One model's BVH: its meshes as Embree geometries (glass left out), geomID -> mesh index.
struct ModelBvh {
  RTCScene scene = nullptr;
  std::vector<int> mesh_of_geometry;
  std::vector<std::unique_ptr<AlphaMesh>> alpha;
};

/// Alpha of a texture at (u, v) (nearest texel, wrapping), in [0, 255].
int textureAlpha(const ModelTexture& t, float u, float v);

}  // namespace furniture_detail

struct FurnitureRenderer::Impl {
  RTCDevice device = nullptr;
  std::vector<furniture_detail::ModelBvh> models;
  std::unique_ptr<std::once_flag[]> built;
  std::mutex error_mutex;
};

/// Per instance in the room scene (indexed by its Embree geometry id): the piece and its rotation.
struct FurnishedInstance {
  int piece = -1;
  int model = -1;
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
};

struct FurnishedRoomScene::Impl {
  RTCScene scene = nullptr;
  unsigned shell_geometry = RTC_INVALID_GEOMETRY_ID;
  std::vector<FurnishedInstance> instances;  ///< by geometry id (the shell's slot is unused)
  const FurnitureRenderer::Impl* renderer = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

}  // namespace pose_aware_depth
