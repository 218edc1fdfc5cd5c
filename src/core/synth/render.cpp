// The ray-cast renderer. Acceleration: every object's bounding box is projected into the image
// (clipped at a near plane) and listed in the 16 x 16-pixel tiles it covers, so a pixel tests only the
// floor, the ceiling and the objects of its tile. The ray tests themselves are the ones castRay() uses
// (scene_intersect.h), so rendered depth and castRay agree exactly.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>
#include <vector>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/pixel_encoding.h"
#include "pose_aware_depth/core/synth/render.h"
#include "scene_intersect.h"
#include "scene_rng.h"

namespace pose_aware_depth {

namespace {

using scene_detail::hitBox;
using scene_detail::hitCylinder;
using scene_detail::hitPlaneZ;
using scene_detail::hitWall;

constexpr int kTile = 16;
/// Near plane for the projection of bounding boxes; hits closer than this to the camera plane are
/// never needed (cameras keep a clearance of centimetres or more).
constexpr double kNearZ = 1e-4;

struct Tiles {
  int nx = 0, ny = 0;
  std::vector<std::vector<int>> walls, boxes, cylinders;
};

class Projector {
 public:
  Projector(const Eigen::Matrix3d& R, const Eigen::Vector3d& o, const CameraIntrinsics& k)
      : Rt_(R.transpose()), o_(o), k_(k) {}

  /// Pixel rectangle (inclusive, clamped) covered by the part of `box` in front of the near plane.
  bool rect(const Eigen::AlignedBox3d& box, int* u0, int* u1, int* v0, int* v1) const {
    std::array<Eigen::Vector3d, 8> c;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d pw((i & 1) ? box.max().x() : box.min().x(),
                               (i & 2) ? box.max().y() : box.min().y(),
                               (i & 4) ? box.max().z() : box.min().z());
      c[i] = Rt_ * (pw - o_);
    }
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    bool any = false;
    auto add = [&](const Eigen::Vector3d& p) {
      const double u = k_.fx * p.x() / p.z() + k_.cx, v = k_.fy * p.y() / p.z() + k_.cy;
      umin = std::min(umin, u);
      umax = std::max(umax, u);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
      any = true;
    };
    for (int i = 0; i < 8; ++i)
      if (c[i].z() >= kNearZ) add(c[i]);
    // Edges crossing the near plane contribute their crossing point (the clipped hull's new vertices).
    for (int i = 0; i < 8; ++i) {
      for (int bit = 1; bit < 8; bit <<= 1) {
        const int j = i | bit;
        if (j == i) continue;
        const double zi = c[i].z(), zj = c[j].z();
        if ((zi < kNearZ) != (zj < kNearZ)) {
          const double a = (kNearZ - zi) / (zj - zi);
          Eigen::Vector3d p = c[i] + a * (c[j] - c[i]);
          p.z() = kNearZ;
          add(p);
        }
      }
    }
    if (!any) return false;
    const double W = k_.width, H = k_.height;
    if (umax < -1.0 || umin > W || vmax < -1.0 || vmin > H) return false;
    *u0 = static_cast<int>(std::max(0.0, std::floor(umin) - 1.0));
    *u1 = static_cast<int>(std::min(W - 1.0, std::ceil(umax) + 1.0));
    *v0 = static_cast<int>(std::max(0.0, std::floor(vmin) - 1.0));
    *v1 = static_cast<int>(std::min(H - 1.0, std::ceil(vmax) + 1.0));
    return *u0 <= *u1 && *v0 <= *v1;
  }

 private:
  Eigen::Matrix3d Rt_;
  Eigen::Vector3d o_;
  CameraIntrinsics k_;
};

void listInTiles(const Projector& proj, const Eigen::AlignedBox3d& box, int index,
                 std::vector<std::vector<int>>* lists, int nx) {
  int u0, u1, v0, v1;
  if (!proj.rect(box, &u0, &u1, &v0, &v1)) return;
  for (int ty = v0 / kTile; ty <= v1 / kTile; ++ty)
    for (int tx = u0 / kTile; tx <= u1 / kTile; ++tx) (*lists)[ty * nx + tx].push_back(index);
}

Tiles buildTiles(const Scene& scene, const Projector& proj, const CameraIntrinsics& k) {
  Tiles t;
  t.nx = (k.width + kTile - 1) / kTile;
  t.ny = (k.height + kTile - 1) / kTile;
  const std::size_t n = static_cast<std::size_t>(t.nx) * t.ny;
  t.walls.resize(n);
  t.boxes.resize(n);
  t.cylinders.resize(n);
  if (scene.empty_room) return t;
  const double c = scene.ceiling_m;
  for (std::size_t i = 0; i < scene.walls.size(); ++i) {
    const WallSegment& w = scene.walls[i];
    Eigen::AlignedBox3d b;
    const double e = scene_detail::kWallSeamEps;
    if (w.axis == 0) b = Eigen::AlignedBox3d(Eigen::Vector3d(w.coord, w.lo - e, 0.0), Eigen::Vector3d(w.coord, w.hi + e, c));
    else b = Eigen::AlignedBox3d(Eigen::Vector3d(w.lo - e, w.coord, 0.0), Eigen::Vector3d(w.hi + e, w.coord, c));
    listInTiles(proj, b, static_cast<int>(i), &t.walls, t.nx);
  }
  for (std::size_t i = 0; i < scene.boxes.size(); ++i)
    listInTiles(proj, scene.boxes[i].box, static_cast<int>(i), &t.boxes, t.nx);
  for (std::size_t i = 0; i < scene.cylinders.size(); ++i) {
    const SceneCylinder& cy = scene.cylinders[i];
    const Eigen::AlignedBox3d b(Eigen::Vector3d(cy.centre.x() - cy.radius, cy.centre.y() - cy.radius, cy.z_min),
                                Eigen::Vector3d(cy.centre.x() + cy.radius, cy.centre.y() + cy.radius, cy.z_max));
    listInTiles(proj, b, static_cast<int>(i), &t.cylinders, t.nx);
  }
  return t;
}

/// Screen-space ambient occlusion (RenderOptions::ambient_occlusion). Four pairs of opposite
/// neighbours (horizontal, vertical, both diagonals) at a radius of about 0.1 m in the image
/// (f * 0.1 / depth px, clamped to [2, 12]). On a plane the inverse depth is affine in the image, so the
/// mean inverse depth of a symmetric pair equals the pixel's; a pixel BEHIND the chord of a pair (mean
/// inverse depth more than 1 % above its own) sits in a crease: a corner, the floor at the foot of an
/// object. Pairs spanning more than 0.5 m of depth are silhouettes and are ignored. The linear intensity
/// is scaled by 1 - 0.4 * creased pairs / 4, applied to the 8-bit values through the 2.2 gamma. Planes and
/// convex edges are left unchanged. A pure function of the depth and colour buffers, so the renderer
/// stays deterministic for any thread count.
void applyAmbientOcclusion(const CameraIntrinsics& k, const cv::Mat& depth, cv::Mat* rgb) {
  static const int du[4] = {1, 1, 0, -1};
  static const int dv[4] = {0, 1, 1, 1};
  static const double kDiag = 0.7071067811865476;
  const int W = depth.cols, H = depth.rows;
  const double f = 0.5 * (k.fx + k.fy);
  float gains[5];
  for (int i = 0; i <= 4; ++i) gains[i] = std::pow(1.0f - 0.4f * static_cast<float>(i) / 4.0f, 1.0f / 2.2f);
  for (int v = 0; v < H; ++v) {
    const float* drow = depth.ptr<float>(v);
    std::uint8_t* crow = rgb->ptr<std::uint8_t>(v);
    for (int u = 0; u < W; ++u) {
      const float z = drow[u];
      if (!std::isfinite(z) || z <= 0.0f) continue;
      const double r = std::min(12.0, std::max(2.0, f * 0.1 / z));
      int creased = 0;
      for (int i = 0; i < 4; ++i) {
        const double scale = (du[i] != 0 && dv[i] != 0) ? kDiag : 1.0;
        const int ou = static_cast<int>(std::lround(du[i] * r * scale));
        const int ov = static_cast<int>(std::lround(dv[i] * r * scale));
        if (u - ou < 0 || u + ou < 0 || u - ou >= W || u + ou >= W || v - ov < 0 || v + ov >= H) continue;
        const float za = depth.ptr<float>(v + ov)[u + ou], zb = depth.ptr<float>(v - ov)[u - ou];
        if (!std::isfinite(za) || !std::isfinite(zb) || za <= 0.0f || zb <= 0.0f) continue;
        if (std::abs(za - z) > 0.5f || std::abs(zb - z) > 0.5f) continue;
        if (0.5 * (1.0 / za + 1.0 / zb) * z > 1.01) ++creased;
      }
      if (creased == 0) continue;
      const float gain = gains[creased];
      for (int c = 0; c < 3; ++c) {
        crow[3 * u + c] = static_cast<std::uint8_t>(std::lround(crow[3 * u + c] * gain));
      }
    }
  }
}

struct RenderJob {
  const Scene* scene;
  CameraIntrinsics k;
  Eigen::Matrix3d R;
  Eigen::Vector3d o;
  const Tiles* tiles;
  RenderOptions opt;
  std::uint64_t noise_key;
  cv::Mat* rgb;
  cv::Mat* depth;

  void renderTileRow(int ty) const {
    const Scene& sc = *scene;
    const double ceiling = sceneCeilingHeight(sc);
    const PixelEncoder encoder(opt.noise_sigma, noise_key);
    const float exposure = static_cast<float>(opt.exposure) * sc.exposure;  // room exposure: 1 unless realism
    // d(u, v) = R (x_u, y_v, 1) = base + x_u * ex + y_v * ey.
    const Eigen::Vector3d ex = R.col(0), ey = R.col(1), base = R.col(2);
    const int v_begin = ty * kTile, v_end = std::min(k.height, v_begin + kTile);
    for (int tx = 0; tx < tiles->nx; ++tx) {
      const std::size_t tile = static_cast<std::size_t>(ty) * tiles->nx + tx;
      const std::vector<int>& walls = tiles->walls[tile];
      const std::vector<int>& boxes = tiles->boxes[tile];
      const std::vector<int>& cyls = tiles->cylinders[tile];
      const int u_begin = tx * kTile, u_end = std::min(k.width, u_begin + kTile);
      for (int v = v_begin; v < v_end; ++v) {
        const double yv = (v - k.cy) / k.fy;
        float* drow = depth->ptr<float>(v);
        std::uint8_t* crow = rgb->ptr<std::uint8_t>(v);
        for (int u = u_begin; u < u_end; ++u) {
          const double xu = (u - k.cx) / k.fx;
          const Eigen::Vector3d d = base + xu * ex + yv * ey;
          double best = 1e30;
          Eigen::Vector3d n;
          int mat = -1;
          int kind = 0;  // 0: axis-aligned face, 1: cylinder side
          double cyl_r = 0.0;
          Eigen::Vector2d cyl_c;
          if (hitPlaneZ(0.0, o, d, &best, &n)) mat = sc.floor_material;
          if (hitPlaneZ(ceiling, o, d, &best, &n)) mat = sc.ceiling_material;
          if (!walls.empty() || !boxes.empty() || !cyls.empty()) {
            for (int i : walls)
              if (hitWall(sc.walls[i], o, d, &best, &n)) mat = sc.walls[i].material;
            const Eigen::Vector3d inv = scene_detail::inverseDirection(d);
            for (int i : boxes)
              if (hitBox(sc.boxes[i].box, o, d, inv, &best, &n)) {
                mat = sc.boxes[i].material;
                kind = 0;
              }
            for (int i : cyls) {
              const SceneCylinder& c = sc.cylinders[i];
              if (hitCylinder(c, o, d, &best, &n)) {
                mat = c.material;
                kind = n.z() == 0.0 ? 1 : 0;
                cyl_r = c.radius;
                cyl_c = c.centre;
              }
            }
          }
          std::uint8_t* px = crow + 3 * u;
          if (mat < 0) {
            drow[u] = std::numeric_limits<float>::quiet_NaN();
            px[0] = px[1] = px[2] = 0;
            continue;
          }
          drow[u] = static_cast<float>(best);
          const Eigen::Vector3d p = o + best * d;
          double s, t;
          if (kind == 1) {
            s = std::atan2(p.y() - cyl_c.y(), p.x() - cyl_c.x()) * cyl_r;
            t = p.z();
          } else if (n.x() != 0.0) {
            s = p.y();
            t = p.z();
          } else if (n.y() != 0.0) {
            s = p.x();
            t = p.z();
          } else {
            s = p.x();
            t = p.y();
          }
          const Material& m = sc.materials[static_cast<std::size_t>(mat)];
          Eigen::Vector3f colour = materialAlbedo(m, s, t);
          if (opt.shading) {
            Eigen::Vector3f irr = sc.ambient * static_cast<float>(0.85 + 0.15 * n.z());
            for (const PointLight& l : sc.lights) {
              const Eigen::Vector3d L = l.position - p;
              const double d2 = L.squaredNorm();
              const double ndl = n.dot(L);
              if (ndl > 0.0 && d2 > 1e-12) {
                const double f = ndl / std::sqrt(d2) / (1.0 + d2 / (l.falloff_m * l.falloff_m));
                irr += l.intensity * static_cast<float>(f);
              }
            }
            colour = colour.cwiseProduct(irr);
            if (m.specular > 0.0f) {
              // Blinn-Phong: half vector of the light and view directions, highlight in the light's colour.
              const Eigen::Vector3d view = -d.normalized();
              for (const PointLight& l : sc.lights) {
                const Eigen::Vector3d L = l.position - p;
                const double d2 = L.squaredNorm();
                if (n.dot(L) <= 0.0 || d2 <= 1e-12) continue;
                const Eigen::Vector3d h = (L / std::sqrt(d2) + view).normalized();
                const double nh = std::max(0.0, n.dot(h));
                const double f = std::pow(nh, static_cast<double>(m.shininess)) / (1.0 + d2 / (l.falloff_m * l.falloff_m));
                colour += l.intensity * static_cast<float>(m.specular * f);
              }
            }
          }
          colour *= exposure;
          encoder.encode(colour, static_cast<std::uint64_t>(v) * k.width + u, px);
        }
      }
    }
  }
};

}  // namespace

void validateCameraPose(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  if (!R.allFinite() || !T.translation().allFinite())
    throw InputError("camera pose T_world_cam: non-finite values; give a finite rigid transform");
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6 || R.determinant() < 0.0) {
    std::ostringstream s;
    s << "camera pose T_world_cam: rotation is not orthonormal with determinant +1 (|R^T R - I| = "
      << err << "); give a proper rotation matrix";
    throw InputError(s.str());
  }
}

void validateRenderOptions(const RenderOptions& options) {
  if (!(options.noise_sigma >= 0.0) || !std::isfinite(options.noise_sigma))
    throw InputError("render options: noise_sigma must be finite and >= 0 (8-bit levels)");
  if (!(options.exposure > 0.0) || !std::isfinite(options.exposure))
    throw InputError("render options: exposure must be finite and > 0");
}

RenderedFrame renderFrame(const Scene& scene, const CameraIntrinsics& intrinsics,
                          const Eigen::Isometry3d& T_world_cam, const RenderOptions& options) {
  intrinsics.validate("render intrinsics");
  validateCameraPose(T_world_cam);
  validateRenderOptions(options);
  if (scene.materials.empty())
    throw InputError("render: the scene has no materials; build it with makeScene()");

  RenderedFrame out;
  out.rgb.create(intrinsics.height, intrinsics.width, CV_8UC3);
  out.depth.create(intrinsics.height, intrinsics.width, CV_32FC1);

  const Eigen::Matrix3d R = T_world_cam.linear();
  const Eigen::Vector3d o = T_world_cam.translation();
  const Projector proj(R, o, intrinsics);
  const Tiles tiles = buildTiles(scene, proj, intrinsics);

  RenderJob job{&scene, intrinsics, R, o, &tiles, options,
                renderNoiseKey(scene.dataset_seed, scene.scene_id, options.frame_id),
                &out.rgb, &out.depth};

  int threads = options.threads;
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, tiles.ny);
  if (threads <= 1) {
    for (int ty = 0; ty < tiles.ny; ++ty) job.renderTileRow(ty);
    if (options.ambient_occlusion) applyAmbientOcclusion(intrinsics, out.depth, &out.rgb);
    return out;
  }
  // Interleaved tile rows balance the load (the floor half and the furniture half cost differently).
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int k = 0; k < threads; ++k) {
    pool.emplace_back([&job, &tiles, k, threads]() {
      for (int ty = k; ty < tiles.ny; ty += threads) job.renderTileRow(ty);
    });
  }
  for (auto& th : pool) th.join();
  if (options.ambient_occlusion) applyAmbientOcclusion(intrinsics, out.depth, &out.rgb);
  return out;
}

}  // namespace pose_aware_depth
