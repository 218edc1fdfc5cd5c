// Rendering a prepared furnished room (furnished_render.h): primary rays for depth and surface,
// shading with shadowed point lights, ray-traced ambient occlusion, automatic exposure, then the
// shared pixel encoder.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>
#include <vector>

#include "../synth/scene_rng.h"
#include "embree_scene.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/pixel_encoding.h"

namespace pose_aware_depth {
namespace {

using scene_detail::mix64;

/// sRGB byte -> linear.
struct SrgbLut {
  std::array<float, 256> v;
  SrgbLut() {
    for (int i = 0; i < 256; ++i) {
      const float c = i / 255.0f;
      v[i] = c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
    }
  }
};
const SrgbLut& srgbLut() {
  static const SrgbLut lut;
  return lut;
}

/// Bilinear, wrapping, in linear RGB.
Eigen::Vector3f sampleTexture(const ModelTexture& t, float u, float v) {
  const float fx = (u - std::floor(u)) * t.width - 0.5f;
  const float fy = (1.0f - (v - std::floor(v))) * t.height - 0.5f;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  const float ax = fx - x0, ay = fy - y0;
  const SrgbLut& lut = srgbLut();
  Eigen::Vector3f out = Eigen::Vector3f::Zero();
  for (int dy = 0; dy < 2; ++dy) {
    for (int dx = 0; dx < 2; ++dx) {
      const int x = ((x0 + dx) % t.width + t.width) % t.width;
      const int y = ((y0 + dy) % t.height + t.height) % t.height;
      const std::uint8_t* p = &t.rgba[(static_cast<std::size_t>(y) * t.width + x) * 4];
      const float w = (dx ? ax : 1.0f - ax) * (dy ? ay : 1.0f - ay);
      out += w * Eigen::Vector3f(lut.v[p[0]], lut.v[p[1]], lut.v[p[2]]);
    }
  }
  return out;
}

/// One lane of a camera-ray packet's result.
struct Hit {
  unsigned geom = RTC_INVALID_GEOMETRY_ID, inst = RTC_INVALID_GEOMETRY_ID, prim = 0;
  float u = 0.0f, v = 0.0f;
  Eigen::Vector3f ng = Eigen::Vector3f::Zero();
};

struct Surface {
  Eigen::Vector3f albedo;
  Eigen::Vector3f specular = Eigen::Vector3f::Zero();
  float shininess = 32.0f;
  Eigen::Vector3f normal;     ///< shading normal, world, facing the camera
  Eigen::Vector3f geometric;  ///< geometric normal, world, facing the camera
  bool outside = false;
};

constexpr int kShadowRays = 2;  ///< shadow rays per pixel, to its two strongest lights

class FrameJob {
 public:
  FrameJob(const FurnishedRoomScene& scene, const FurnishedRoomScene::Impl& impl, const AssetLibrary& lib,
           const CameraIntrinsics& k, const Eigen::Isometry3d& T, const RenderOptions& o,
           const FurnishedRenderOptions& fo)
      : room_(scene.room()), impl_(impl), lib_(lib), k_(k), R_(T.linear()), o_(T.translation()), opt_(o), fo_(fo),
        ao_key_(scene_detail::hashKey(room_.seed, static_cast<std::uint64_t>(room_.scene_id), o.frame_id, 0xA0C1ull)) {
    linear_.assign(static_cast<std::size_t>(k.width) * k.height * 3, 0.0f);
  }

  /// Traces row v into depth and the linear colour buffer: camera rays in packets of 8 pixels (the
  /// same packets for any thread count), then each pixel's shading rays one by one.
  void traceRow(int v, cv::Mat* depth) {
    float* drow = depth->ptr<float>(v);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    const double yv = (v - k_.cy) / k_.fy;
    for (int u0 = 0; u0 < k_.width; u0 += 8) {
      alignas(32) RTCRayHit8 rh;
      alignas(32) int valid[8];  // Embree reads the mask and the packet with aligned 8-wide loads
      Eigen::Vector3d dirs[8];
      for (int i = 0; i < 8; ++i) {
        const int u = std::min(u0 + i, k_.width - 1);
        valid[i] = u0 + i < k_.width ? -1 : 0;
        const double xu = (u - k_.cx) / k_.fx;
        dirs[i] = R_.col(2) + xu * R_.col(0) + yv * R_.col(1);
        rh.ray.org_x[i] = static_cast<float>(o_.x());
        rh.ray.org_y[i] = static_cast<float>(o_.y());
        rh.ray.org_z[i] = static_cast<float>(o_.z());
        rh.ray.dir_x[i] = static_cast<float>(dirs[i].x());
        rh.ray.dir_y[i] = static_cast<float>(dirs[i].y());
        rh.ray.dir_z[i] = static_cast<float>(dirs[i].z());
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
        rh.ray.time[i] = 0.0f;
        rh.ray.mask[i] = 0xFFFFFFFFu;
        rh.ray.id[i] = 0;
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect8(valid, impl_.scene, &ctx, &rh);
      std::array<Pending, 8> pending;
      for (int i = 0; i < 8 && u0 + i < k_.width; ++i) {
        const int u = u0 + i;
        const Eigen::Vector3d& d = dirs[i];
        float* px = &linear_[(static_cast<std::size_t>(v) * k_.width + u) * 3];
        Hit hit;
        hit.geom = rh.hit.geomID[i];
        hit.inst = rh.hit.instID[0][i];
        hit.prim = rh.hit.primID[i];
        hit.u = rh.hit.u[i];
        hit.v = rh.hit.v[i];
        hit.ng = Eigen::Vector3f(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
        Surface s;
        if (hit.geom != RTC_INVALID_GEOMETRY_ID) s = surfaceAt(hit, o_ + static_cast<double>(rh.ray.tfar[i]) * d, d);
        if (hit.geom == RTC_INVALID_GEOMETRY_ID || s.outside) {
          drow[u] = std::numeric_limits<float>::quiet_NaN();
          const Eigen::Vector3f c = skyColour(d);
          for (int c3 = 0; c3 < 3; ++c3) px[c3] = c[c3];
          continue;
        }
        const float t = rh.ray.tfar[i];
        drow[u] = t;
        if (!opt_.shading) {
          for (int c3 = 0; c3 < 3; ++c3) px[c3] = s.albedo[c3];
          continue;
        }
        prepareShade(s, o_ + static_cast<double>(t) * d, d, static_cast<std::uint64_t>(v) * k_.width + u,
                     &pending[static_cast<std::size_t>(i)]);
      }
      std::array<Eigen::Vector3f, 8> colour;
      finishShade(&pending, &colour);
      for (int i = 0; i < 8 && u0 + i < k_.width; ++i) {
        if (!pending[static_cast<std::size_t>(i)].active) continue;
        float* px = &linear_[(static_cast<std::size_t>(v) * k_.width + u0 + i) * 3];
        for (int c3 = 0; c3 < 3; ++c3) px[c3] = colour[static_cast<std::size_t>(i)][c3];
      }
    }
  }

  /// Mean luminance of row v (before exposure).
  double rowLuminance(int v) const {
    double sum = 0.0;
    const float* px = &linear_[static_cast<std::size_t>(v) * k_.width * 3];
    for (int u = 0; u < k_.width; ++u) sum += 0.2126 * px[3 * u] + 0.7152 * px[3 * u + 1] + 0.0722 * px[3 * u + 2];
    return sum;
  }

  void encodeRow(int v, float gain, const PixelEncoder& enc, cv::Mat* rgb) const {
    std::uint8_t* crow = rgb->ptr<std::uint8_t>(v);
    const float* px = &linear_[static_cast<std::size_t>(v) * k_.width * 3];
    for (int u = 0; u < k_.width; ++u) {
      const Eigen::Vector3f c(px[3 * u] * gain, px[3 * u + 1] * gain, px[3 * u + 2] * gain);
      enc.encode(c, static_cast<std::uint64_t>(v) * k_.width + u, crow + 3 * u);
    }
  }

 private:
  Eigen::Vector3f skyColour(const Eigen::Vector3d& d) const {
    const double up = d.z() / d.norm();
    if (up < -0.02) return Eigen::Vector3f(0.34f, 0.38f, 0.28f) * room_.sky.mean();  // the ground outside
    const float a = static_cast<float>(std::min(1.0, up * 2.0));
    return room_.sky * (1.1f + 0.5f * a);
  }

  Surface surfaceAt(const Hit& rh, const Eigen::Vector3d& p, const Eigen::Vector3d& d) const {
    Surface s;
    const Eigen::Vector3f df = d.cast<float>();
    if (rh.inst == RTC_INVALID_GEOMETRY_ID) {
      // The shell: quad = triangle / 2.
      const ShellQuad& q = room_.shell[rh.prim / 2];
      s.outside = q.outside;
      // Floors and ceilings use world x, y so that patterns run on across quads.
      const bool horizontal = std::abs(q.edge_s.z()) < 1e-9 && std::abs(q.edge_t.z()) < 1e-9;
      const Material& m = room_.shell_materials[static_cast<std::size_t>(q.material)];
      // Texture coordinates in world metres (floors: x, y; walls: their horizontal axis and z), so
      // patterns run on across the quads of a surface.
      const bool along_x = std::abs(q.edge_s.x()) + std::abs(q.edge_t.x()) > std::abs(q.edge_s.y()) + std::abs(q.edge_t.y());
      s.albedo = horizontal ? materialAlbedo(m, p.x(), p.y()) : materialAlbedo(m, along_x ? p.x() : p.y(), p.z());
      s.specular = Eigen::Vector3f::Constant(m.specular);
      s.shininess = m.shininess;
      s.geometric = q.edge_s.cross(q.edge_t).normalized().cast<float>();
    } else {
      const FurnishedInstance& inst = impl_.instances[rh.inst];
      const FurnitureModel& model = lib_.models[static_cast<std::size_t>(inst.model)];
      const furniture_detail::ModelBvh& bvh = impl_.renderer->models[static_cast<std::size_t>(inst.model)];
      const ModelMesh& mesh = model.meshes[static_cast<std::size_t>(bvh.mesh_of_geometry[rh.geom])];
      const ModelMaterial& mat = model.materials[static_cast<std::size_t>(mesh.material)];
      const std::uint32_t* tri = &mesh.indices[3u * rh.prim];
      const float b1 = rh.u, b2 = rh.v, b0 = 1.0f - b1 - b2;
      if (mat.texture >= 0 && !mesh.uvs.empty()) {
        const float* uv = mesh.uvs.data();
        const float tu = b0 * uv[2 * tri[0]] + b1 * uv[2 * tri[1]] + b2 * uv[2 * tri[2]];
        const float tv = b0 * uv[2 * tri[0] + 1] + b1 * uv[2 * tri[1] + 1] + b2 * uv[2 * tri[2] + 1];
        s.albedo = sampleTexture(model.textures[static_cast<std::size_t>(mat.texture)], tu, tv);
      } else {
        s.albedo = mat.diffuse;
      }
      // OBJ specular colours are often an exporter's default: a faint highlight only.
      s.specular = 0.25f * mat.specular;
      s.shininess = mat.shininess;
      s.geometric = (inst.rotation * rh.ng).normalized();
      if (!mesh.normals.empty()) {
        const float* n = mesh.normals.data();
        Eigen::Vector3f ns(b0 * n[3 * tri[0]] + b1 * n[3 * tri[1]] + b2 * n[3 * tri[2]],
                           b0 * n[3 * tri[0] + 1] + b1 * n[3 * tri[1] + 1] + b2 * n[3 * tri[2] + 1],
                           b0 * n[3 * tri[0] + 2] + b1 * n[3 * tri[1] + 2] + b2 * n[3 * tri[2] + 2]);
        const float len = ns.norm();
        s.normal = len > 1e-12f ? Eigen::Vector3f(inst.rotation * (ns / len)) : s.geometric;
      } else {
        s.normal = s.geometric;
      }
    }
    if (!s.geometric.allFinite()) s.geometric = -df.normalized();
    if (s.geometric.dot(df) > 0.0f) s.geometric = -s.geometric;  // two-sided: face the camera
    if (s.outside) return s;
    if (!s.normal.allFinite() || rh.inst == RTC_INVALID_GEOMETRY_ID) s.normal = s.geometric;
    if (s.normal.dot(s.geometric) < 0.0f) s.normal = -s.normal;
    return s;
  }

  /// Shadow and occlusion rays of one pixel, traced later in packets with its neighbours'.
  struct Pending {
    bool active = false;
    Eigen::Vector3f albedo = Eigen::Vector3f::Zero();
    Eigen::Vector3f direct = Eigen::Vector3f::Zero();    ///< unshadowed light
    Eigen::Vector3f specular = Eigen::Vector3f::Zero();  ///< added as is
    std::array<Eigen::Vector3f, kShadowRays> shadowed;   ///< light that passes when its ray is free
    std::array<Eigen::Vector3d, kShadowRays> to_light;
    int n_shadowed = 0;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    Eigen::Vector3d t1, t2, ng;  ///< the occlusion rays' frame
    std::uint64_t ao_hash = 0;
    int ao_open = 0;
  };

  Eigen::Vector3d aoDirection(const Pending& q, int i) const {
    // Cosine-weighted about the geometric normal, stratified in azimuth.
    const int n = fo_.ambient_occlusion_rays;
    const std::uint64_t hi = mix64(q.ao_hash + static_cast<std::uint64_t>(i));
    const double r1 = (i + scene_detail::unitFromBits(hi)) / n;
    const double r2 = scene_detail::unitFromBits(mix64(hi));
    const double phi = 2.0 * M_PI * r1, sr = std::sqrt(r2);
    return q.t1 * (std::cos(phi) * sr) + q.t2 * (std::sin(phi) * sr) + q.ng * std::sqrt(1.0 - r2);
  }

  /// Direct light of a surface point; the two strongest shadowed lights wait for their rays.
  void prepareShade(const Surface& s, const Eigen::Vector3d& p, const Eigen::Vector3d& d, std::uint64_t pixel,
                    Pending* q) const {
    const Eigen::Vector3d ng = s.geometric.cast<double>();
    const Eigen::Vector3d ns = s.normal.cast<double>();
    q->active = true;
    q->albedo = s.albedo;
    q->ng = ng;
    // Offset along the normal against self-intersection, growing with the distance (float hits).
    q->origin = p + ng * (2e-4 + 2e-5 * (p - o_).norm());
    q->t1 = (std::abs(ng.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX()).cross(ng).normalized();
    q->t2 = ng.cross(q->t1);
    q->ao_hash = mix64(ao_key_ ^ (pixel * 0x9E3779B97F4A7C15ull));
    q->ao_open = 0;
    struct Contribution {
      float weight;
      Eigen::Vector3f value;
      int light;
    };
    std::array<Contribution, 16> c;
    int nc = 0;
    const Eigen::Vector3d view = -d.normalized();
    const bool shiny = s.specular.maxCoeff() > 0.0f;
    // Half-vector cosines below this give highlights under 1e-3: their pow is skipped.
    const double spec_cutoff = shiny ? std::pow(1e-3, 1.0 / std::max(1.0f, s.shininess)) : 1.0;
    Eigen::Vector3f spec = Eigen::Vector3f::Zero();
    for (std::size_t li = 0; li < room_.lights.size(); ++li) {
      const RoomLight& l = room_.lights[li];
      const Eigen::Vector3d L = l.position - p;
      const double d2 = L.squaredNorm();
      if (d2 < 1e-12) continue;
      const double inv = 1.0 / std::sqrt(d2);
      const double ndl = ns.dot(L) * inv;
      if (ndl <= 0.0 || ng.dot(L) <= 0.0) continue;
      const double fall = 1.0 / (1.0 + d2 / (l.falloff_m * l.falloff_m));
      const Eigen::Vector3f value = l.intensity * static_cast<float>(ndl * fall);
      if (shiny) {
        const Eigen::Vector3d hv = (L * inv + view).normalized();
        const double nh = ns.dot(hv);
        if (nh > spec_cutoff) spec += l.intensity * static_cast<float>(std::pow(nh, static_cast<double>(s.shininess)) * fall);
      }
      if (fo_.shadows && l.shadows && nc < static_cast<int>(c.size()))
        c[static_cast<std::size_t>(nc++)] = {value.sum(), value, static_cast<int>(li)};
      else
        q->direct += value;
    }
    std::sort(c.begin(), c.begin() + nc, [](const Contribution& a, const Contribution& b) {
      return a.weight != b.weight ? a.weight > b.weight : a.light < b.light;
    });
    q->n_shadowed = 0;
    for (int i = 0; i < nc; ++i) {
      const Contribution& ci = c[static_cast<std::size_t>(i)];
      if (q->n_shadowed < kShadowRays) {
        q->shadowed[static_cast<std::size_t>(q->n_shadowed)] = ci.value;
        q->to_light[static_cast<std::size_t>(q->n_shadowed)] =
            room_.lights[static_cast<std::size_t>(ci.light)].position - q->origin;
        ++q->n_shadowed;
      } else {
        q->direct += ci.value;
      }
    }
    q->specular = s.specular.cwiseProduct(spec);
  }

  /// Traces slot `slot` of the packet's occlusion rays (kind 0: ambient occlusion, 1: shadows) and
  /// returns, per lane, whether the ray was free.
  void occlusionPacket(std::array<Pending, 8>* packet, int kind, int slot, std::array<bool, 8>* free_out) const {
    alignas(32) RTCRay8 r;
    alignas(32) int valid[8];
    bool any = false;
    for (int i = 0; i < 8; ++i) {
      const Pending& q = (*packet)[static_cast<std::size_t>(i)];
      const bool on = q.active && (kind == 0 ? slot < fo_.ambient_occlusion_rays : slot < q.n_shadowed);
      valid[i] = on ? -1 : 0;
      any = any || on;
      const Eigen::Vector3d dir = !on ? Eigen::Vector3d::UnitZ()
                                  : kind == 0 ? aoDirection(q, slot) : q.to_light[static_cast<std::size_t>(slot)];
      r.org_x[i] = static_cast<float>(q.origin.x());
      r.org_y[i] = static_cast<float>(q.origin.y());
      r.org_z[i] = static_cast<float>(q.origin.z());
      r.dir_x[i] = static_cast<float>(dir.x());
      r.dir_y[i] = static_cast<float>(dir.y());
      r.dir_z[i] = static_cast<float>(dir.z());
      r.tnear[i] = 0.0f;
      r.tfar[i] = kind == 0 ? static_cast<float>(fo_.ambient_occlusion_m) : 1.0f - 1e-3f;
      r.time[i] = 0.0f;
      r.mask[i] = 0xFFFFFFFFu;
      r.id[i] = 0;
      r.flags[i] = 0;
    }
    for (int i = 0; i < 8; ++i) (*free_out)[static_cast<std::size_t>(i)] = false;
    if (!any) return;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rtcOccluded8(valid, impl_.scene, &ctx, &r);
    for (int i = 0; i < 8; ++i) (*free_out)[static_cast<std::size_t>(i)] = valid[i] && r.tfar[i] >= 0.0f;
  }

  /// Traces the packet's shadow and occlusion rays and returns each lane's linear colour.
  void finishShade(std::array<Pending, 8>* packet, std::array<Eigen::Vector3f, 8>* colour) const {
    std::array<bool, 8> free_ray;
    for (int slot = 0; slot < fo_.ambient_occlusion_rays; ++slot) {
      occlusionPacket(packet, 0, slot, &free_ray);
      for (int i = 0; i < 8; ++i) (*packet)[static_cast<std::size_t>(i)].ao_open += free_ray[static_cast<std::size_t>(i)];
    }
    for (int i = 0; i < 8; ++i) {
      Pending& q = (*packet)[static_cast<std::size_t>(i)];
      const float ao = fo_.ambient_occlusion_rays > 0
                           ? 0.2f + 0.8f * static_cast<float>(q.ao_open) / fo_.ambient_occlusion_rays
                           : 1.0f;
      q.direct += room_.ambient * ao;
    }
    for (int slot = 0; slot < kShadowRays; ++slot) {
      occlusionPacket(packet, 1, slot, &free_ray);
      for (int i = 0; i < 8; ++i) {
        Pending& q = (*packet)[static_cast<std::size_t>(i)];
        if (free_ray[static_cast<std::size_t>(i)]) q.direct += q.shadowed[static_cast<std::size_t>(slot)];
      }
    }
    for (int i = 0; i < 8; ++i) {
      const Pending& q = (*packet)[static_cast<std::size_t>(i)];
      (*colour)[static_cast<std::size_t>(i)] = q.albedo.cwiseProduct(q.direct) + q.specular;
    }
  }

  const FurnishedRoom& room_;
  const FurnishedRoomScene::Impl& impl_;
  const AssetLibrary& lib_;
  CameraIntrinsics k_;
  Eigen::Matrix3d R_;
  Eigen::Vector3d o_;
  RenderOptions opt_;
  FurnishedRenderOptions fo_;
  std::uint64_t ao_key_;
  std::vector<float> linear_;
};

}  // namespace

RenderedFrame FurnitureRenderer::render(const FurnishedRoomScene& scene, const CameraIntrinsics& intrinsics,
                                        const Eigen::Isometry3d& T_world_cam, const RenderOptions& options,
                                        const FurnishedRenderOptions& fo) const {
  intrinsics.validate("render intrinsics");
  validateCameraPose(T_world_cam);
  validateRenderOptions(options);
  if (fo.ambient_occlusion_rays < 0 || fo.ambient_occlusion_rays > 64 || !(fo.ambient_occlusion_m > 0.0))
    throw InputError("render options: ambient occlusion needs 0..64 rays and a length > 0");
  if (!scene.impl() || scene.impl()->renderer != impl_.get())
    throw InputError("render: the room scene was prepared by another renderer");

  RenderedFrame out;
  out.rgb.create(intrinsics.height, intrinsics.width, CV_8UC3);
  out.depth.create(intrinsics.height, intrinsics.width, CV_32FC1);
  FrameJob job(scene, *scene.impl(), library_, intrinsics, T_world_cam, options, fo);
  int threads = options.threads;
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, intrinsics.height));
  auto run = [&](auto&& rowFn) {
    if (threads == 1) {
      for (int v = 0; v < intrinsics.height; ++v) rowFn(v);
      return;
    }
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        for (int v = t; v < intrinsics.height; v += threads) rowFn(v);
      });
    for (auto& th : pool) th.join();
  };
  run([&](int v) { job.traceRow(v, &out.depth); });
  // Exposure from the whole frame, summed row by row in a fixed order (thread-count independent).
  float gain = static_cast<float>(options.exposure);
  if (fo.auto_exposure) {
    double sum = 0.0;
    for (int v = 0; v < intrinsics.height; ++v) sum += job.rowLuminance(v);
    const double mean = sum / (static_cast<double>(intrinsics.width) * intrinsics.height);
    gain *= static_cast<float>(std::min(6.0, std::max(0.25, 0.2 / std::max(mean, 1e-6))));
  }
  const PixelEncoder encoder(options.noise_sigma, renderNoiseKey(scene.room().seed, scene.room().scene_id, options.frame_id));
  run([&](int v) { job.encodeRow(v, gain, encoder, &out.rgb); });
  return out;
}

}  // namespace pose_aware_depth
