// Embree device, per-model BVHs (built once, on first use) and room scenes (furnished_render.h).
#include <cmath>
#include <sstream>

#include "embree_scene.h"
#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace furniture_detail {

int textureAlpha(const ModelTexture& t, float u, float v) {
  if (t.width <= 0 || t.height <= 0) return 255;
  float fu = u - std::floor(u), fv = v - std::floor(v);
  int x = static_cast<int>(fu * t.width), y = static_cast<int>((1.0f - fv) * t.height);
  x = std::min(std::max(x, 0), t.width - 1);
  y = std::min(std::max(y, 0), t.height - 1);
  return t.rgba[(static_cast<std::size_t>(y) * t.width + x) * 4 + 3];
}

namespace {

/// Rejects hits on cut-out texels (leaves, lace) of alpha-tested meshes, for camera and shadow rays.
void alphaFilter(const RTCFilterFunctionNArguments* args) {
  const AlphaMesh* am = static_cast<const AlphaMesh*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned prim = RTCHitN_primID(args->hit, args->N, i);
    const float b1 = RTCHitN_u(args->hit, args->N, i), b2 = RTCHitN_v(args->hit, args->N, i);
    const std::uint32_t* tri = &am->mesh->indices[3u * prim];
    const float* uv = am->mesh->uvs.data();
    const float b0 = 1.0f - b1 - b2;
    const float u = b0 * uv[2 * tri[0]] + b1 * uv[2 * tri[1]] + b2 * uv[2 * tri[2]];
    const float v = b0 * uv[2 * tri[0] + 1] + b1 * uv[2 * tri[1] + 1] + b2 * uv[2 * tri[2] + 1];
    if (textureAlpha(*am->texture, u, v) < 128) args->valid[i] = 0;
  }
}

void checkDevice(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) {
    std::ostringstream m;
    m << "Embree: " << what << " failed (error " << static_cast<int>(e) << ")";
    throw InputError(m.str());
  }
}

void buildModel(RTCDevice device, const FurnitureModel& model, ModelBvh* out) {
  out->scene = rtcNewScene(device);
  for (std::size_t k = 0; k < model.meshes.size(); ++k) {
    const ModelMesh& mesh = model.meshes[k];
    const ModelMaterial& mat = model.materials[static_cast<std::size_t>(mesh.material)];
    // Glass (MTL d < 0.5 without a texture) is left out: rays and daylight pass through it.
    if (mat.opacity < 0.5f && mat.texture < 0) continue;
    if (mesh.triangleCount() == 0) continue;
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, mesh.positions.data(), 0,
                               3 * sizeof(float), mesh.vertexCount());
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.indices.data(), 0,
                               3 * sizeof(std::uint32_t), mesh.triangleCount());
    if (mat.texture >= 0 && model.textures[static_cast<std::size_t>(mat.texture)].has_alpha && !mesh.uvs.empty()) {
      out->alpha.emplace_back(new AlphaMesh{&mesh, &model.textures[static_cast<std::size_t>(mat.texture)]});
      rtcSetGeometryUserData(g, out->alpha.back().get());
      rtcSetGeometryIntersectFilterFunction(g, alphaFilter);
      rtcSetGeometryOccludedFilterFunction(g, alphaFilter);
    }
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(out->scene, g);
    rtcReleaseGeometry(g);
    if (out->mesh_of_geometry.size() <= id) out->mesh_of_geometry.resize(id + 1, -1);
    out->mesh_of_geometry[id] = static_cast<int>(k);
  }
  rtcCommitScene(out->scene);
  checkDevice(device, "building a model's BVH");
}

}  // namespace
}  // namespace furniture_detail

FurnishedRoomScene::~FurnishedRoomScene() = default;

FurnitureRenderer::FurnitureRenderer(const AssetLibrary& library) : library_(library), impl_(new Impl) {
  // Builds run on the thread that needs them (one Embree thread): renders already use every core.
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device)
    throw InputError("Embree: cannot create a device (rtcNewDevice failed: does this CPU support SSE2?)");
  impl_->models.resize(library.models.size());
  impl_->built.reset(new std::once_flag[library.models.size()]);
}

FurnitureRenderer::~FurnitureRenderer() {
  for (auto& m : impl_->models)
    if (m.scene) rtcReleaseScene(m.scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

std::shared_ptr<const FurnishedRoomScene> FurnitureRenderer::prepare(const FurnishedRoom& room) const {
  std::shared_ptr<FurnishedRoomScene> out(new FurnishedRoomScene);
  out->room_ = room;
  out->impl_.reset(new FurnishedRoomScene::Impl);
  FurnishedRoomScene::Impl& s = *out->impl_;
  s.renderer = impl_.get();
  RTCDevice device = impl_->device;
  s.scene = rtcNewScene(device);
  // Robust traversal: rays through the seams of the shell's quads must not escape the room.
  rtcSetSceneFlags(s.scene, RTC_SCENE_FLAG_ROBUST);

  const std::vector<ShellQuad>& quads = out->room_.shell;
  if (!quads.empty()) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), 4 * quads.size()));
    unsigned* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(unsigned), 2 * quads.size()));
    for (std::size_t q = 0; q < quads.size(); ++q) {
      const ShellQuad& sq = quads[q];
      const Eigen::Vector3d c[4] = {sq.corner, sq.corner + sq.edge_s, sq.corner + sq.edge_s + sq.edge_t,
                                    sq.corner + sq.edge_t};
      for (int k = 0; k < 4; ++k)
        for (int a = 0; a < 3; ++a) v[12 * q + 3 * k + a] = static_cast<float>(c[k][a]);
      const unsigned b = static_cast<unsigned>(4 * q);
      const unsigned tri[6] = {b, b + 1, b + 2, b, b + 2, b + 3};
      for (int k = 0; k < 6; ++k) idx[6 * q + k] = tri[k];
    }
    rtcCommitGeometry(g);
    s.shell_geometry = rtcAttachGeometry(s.scene, g);
    rtcReleaseGeometry(g);
  }
  for (std::size_t i = 0; i < out->room_.pieces.size(); ++i) {
    const PlacedPiece& p = out->room_.pieces[i];
    if (p.model < 0 || p.model >= static_cast<int>(library_.models.size()))
      throw InputError("furnished room: piece " + std::to_string(i) + " names model " + std::to_string(p.model) +
                       ", which the library does not have (was the room composed with another library?)");
    furniture_detail::ModelBvh& bvh = impl_->models[static_cast<std::size_t>(p.model)];
    std::call_once(impl_->built[static_cast<std::size_t>(p.model)],
                   [&] { furniture_detail::buildModel(device, library_.models[static_cast<std::size_t>(p.model)], &bvh); });
    RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, bvh.scene);
    rtcSetGeometryTimeStepCount(inst, 1);
    const Eigen::Isometry3d T = p.worldFromLocal();
    float xfm[12];
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row) xfm[3 * col + row] = static_cast<float>(T.linear()(row, col));
    for (int row = 0; row < 3; ++row) xfm[9 + row] = static_cast<float>(T.translation()[row]);
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcCommitGeometry(inst);
    const unsigned id = rtcAttachGeometry(s.scene, inst);
    rtcReleaseGeometry(inst);
    if (s.instances.size() <= id) s.instances.resize(id + 1);
    s.instances[id].piece = static_cast<int>(i);
    s.instances[id].model = p.model;
    s.instances[id].rotation = T.linear().cast<float>();
  }
  rtcCommitScene(s.scene);
  furniture_detail::checkDevice(device, "building a room's scene");
  return out;
}

}  // namespace pose_aware_depth
