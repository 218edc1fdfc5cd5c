#include "pose_aware_depth/core/augment/perspective_augmentation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/random_draws.h"

namespace pose_aware_depth {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// Depth is interpolated only where the four neighbours' ray distances satisfy max <= kBlend * min.
constexpr float kBlendRatio = 1.05f;

void validateRotation(const Eigen::Matrix3d& R, const std::string& what) {
  if (!R.allFinite()) throw InputError(what + ": rotation matrix has non-finite entries");
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (orth > 1e-6 || det <= 0.0) {
    std::ostringstream s;
    s << what << ": matrix is not a rotation (max |R^T R - I| = " << orth << ", det = " << det
      << "); build it with pdaRotation()";
    throw InputError(s.str());
  }
}

bool isExactIdentity(const Eigen::Matrix3d& R) { return R == Eigen::Matrix3d::Identity(); }

// A source depth value is usable when finite and positive (NaN compares false).
inline bool usableDepth(float z) { return z > 0.0f && z < std::numeric_limits<float>::infinity(); }

// q = K R K^-1 q' is a projective function of q': along a row only u' changes, so the homogeneous q is
// base(v') + u' * step with step = (K R K^-1) column 0. Computed in double, stored as float.
void buildSourceMap(const CameraIntrinsics& k, const Eigen::Matrix3d& R, cv::Mat* map) {
  const int W = k.width, H = k.height;
  map->create(H, W, CV_32FC2);
  const Eigen::Matrix3d M = k.K() * R * k.Kinv();
  const Eigen::Vector3d step = M.col(0);
  // Below this |z| the projected q is tens of thousands of pixels away or behind the camera: outside
  // either way; the guard also keeps the float conversion finite.
  const double min_z = 1e-6;
  const double lo_x = -static_cast<double>(W), hi_x = 2.0 * W;
  const double lo_y = -static_cast<double>(H), hi_y = 2.0 * H;
  for (int v = 0; v < H; ++v) {
    const Eigen::Vector3d base = M.col(1) * v + M.col(2);
    float* out = map->ptr<float>(v);
    // Branch-free so that the compiler can vectorise the division.
    for (int u = 0; u < W; ++u) {
      const double hx = base.x() + step.x() * u;
      const double hy = base.y() + step.y() * u;
      const double hz = base.z() + step.z() * u;
      const bool ahead = hz > min_z;
      const double inv = 1.0 / (ahead ? hz : 1.0);
      // Far-away positions are clamped (still outside): keeps them representable and cheap for
      // remap's border handling.
      const double qx = std::min(std::max(hx * inv, lo_x), hi_x);
      const double qy = std::min(std::max(hy * inv, lo_y), hi_y);
      out[2 * u] = ahead ? static_cast<float>(qx) : -1.0f;
      out[2 * u + 1] = ahead ? static_cast<float>(qy) : -1.0f;
    }
  }
}

// ||K^-1 (u, v, 1)|| = sqrt(((u - cx) / fx)^2 + ((v - cy) / fy)^2 + 1), the ray length per metre of
// z-depth, and its inverse, per pixel. They depend only on the intrinsics, so each thread keeps the
// tables for the last intrinsics it saw (a trainer uses one camera model for every sample).
struct RayNormTables {
  CameraIntrinsics k;
  bool ready = false;
  cv::Mat norm, inv_norm;  // CV_32FC1

  void update(const CameraIntrinsics& in) {
    if (ready && in.fx == k.fx && in.fy == k.fy && in.cx == k.cx && in.cy == k.cy &&
        in.width == k.width && in.height == k.height) {
      return;
    }
    k = in;
    norm.create(k.height, k.width, CV_32FC1);
    inv_norm.create(k.height, k.width, CV_32FC1);
    for (int v = 0; v < k.height; ++v) {
      const double y = (v - k.cy) / k.fy;
      float* n = norm.ptr<float>(v);
      float* i = inv_norm.ptr<float>(v);
      for (int u = 0; u < k.width; ++u) {
        const double x = (u - k.cx) / k.fx;
        const double len = std::sqrt(x * x + y * y + 1.0);
        n[u] = static_cast<float>(len);
        i[u] = static_cast<float>(1.0 / len);
      }
    }
    ready = true;
  }
};

// Per-thread scratch: re-allocating the ~1 MB of map and tables for every sample costs more than the
// warp itself (fresh pages fault in), so they live as long as the thread.
struct PdaScratch {
  RayNormTables norms;
  cv::Mat map;   // CV_32FC2
  cv::Mat dist;  // CV_32FC1, source ray distances
};
PdaScratch& scratch() {
  thread_local PdaScratch s;
  return s;
}

bool overlaps(const cv::Mat& a, const cv::Mat& b) {
  return !a.empty() && !b.empty() && a.datastart < b.dataend && b.datastart < a.dataend;
}

// Output buffers are reused when their size and type match, except where they overlap any input
// buffer (an in-place warp cannot work).
void prepareOutput(const RgbdSample& in, cv::Mat* out, int type) {
  if (overlaps(*out, in.rgb) || overlaps(*out, in.depth) || overlaps(*out, in.valid)) out->release();
  out->create(in.rgb.rows, in.rgb.cols, type);
}

void identityInto(const RgbdSample& s, PdaResult* r) {
  r->sample.intrinsics = s.intrinsics;
  r->sample.pose = s.pose;
  prepareOutput(s, &r->sample.rgb, CV_8UC3);
  prepareOutput(s, &r->sample.depth, CV_32FC1);
  prepareOutput(s, &r->sample.valid, CV_8UC1);
  s.rgb.copyTo(r->sample.rgb);
  s.depth.copyTo(r->sample.depth);
  if (s.valid.empty()) {
    r->sample.valid.setTo(cv::Scalar(255));
  } else {
    s.valid.copyTo(r->sample.valid);
  }
  // Same invalid-depth policy as the general path: invalid values become NaN (NaN itself is copied
  // bit for bit), and depth is NaN wherever the mask says padding.
  for (int v = 0; v < s.depth.rows; ++v) {
    float* d = r->sample.depth.ptr<float>(v);
    const uchar* m = r->sample.valid.ptr<uchar>(v);
    for (int u = 0; u < s.depth.cols; ++u) {
      if (std::isnan(d[u])) continue;
      if (!usableDepth(d[u]) || m[u] != 255) d[u] = kNaN;
    }
  }
}

}  // namespace

Eigen::Matrix3d pdaRotation(const PdaAngles& g) {
  if (!std::isfinite(g.a) || !std::isfinite(g.b) || !std::isfinite(g.c)) {
    std::ostringstream s;
    s << "PDA angles (a " << g.a << ", b " << g.b << ", c " << g.c << " rad) must be finite";
    throw InputError(s.str());
  }
  const double ca = std::cos(g.a), sa = std::sin(g.a);
  const double cb = std::cos(g.b), sb = std::sin(g.b);
  const double cc = std::cos(g.c), sc = std::sin(g.c);
  Eigen::Matrix3d rx, ry, rz;
  rx << 1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca;
  ry << cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb;
  rz << cc, -sc, 0.0, sc, cc, 0.0, 0.0, 0.0, 1.0;
  return rx * ry * rz;
}

PdaAngles samplePdaAngles(std::mt19937_64& rng, double max_angle) {
  if (!std::isfinite(max_angle) || max_angle < 0.0 || max_angle > kPdaMaxAngleLimitRad) {
    std::ostringstream s;
    s << "PDA maximum angle " << max_angle << " rad must be finite and in [0, " << kPdaMaxAngleLimitRad
      << "] (the paper uses " << kPdaDefaultMaxAngleRad << ")";
    throw InputError(s.str());
  }
  PdaAngles g;
  g.a = uniformDraw(rng, -max_angle, max_angle);
  g.b = uniformDraw(rng, -max_angle, max_angle);
  g.c = uniformDraw(rng, -max_angle, max_angle);
  return g;
}

CameraPose rotatedPose(const CameraPose& pose, const Eigen::Matrix3d& R) {
  if (!std::isfinite(pose.pitch) || !std::isfinite(pose.roll) || !std::isfinite(pose.height)) {
    std::ostringstream s;
    s << "PDA pose (pitch " << pose.pitch << " rad, roll " << pose.roll << " rad, height " << pose.height
      << " m) must be finite";
    throw InputError(s.str());
  }
  validateRotation(R, "PDA rotation");
  if (isExactIdentity(R)) return pose;
  // g is a direction: it transforms like a point, p_new = R^T p_old.
  const Eigen::Vector3d g_new = R.transpose() * gravityFromPitchRoll(pose.pitch, pose.roll);
  return poseFromGravity(g_new, pose.height);
}

cv::Mat pdaSourceMap(const CameraIntrinsics& intrinsics, const Eigen::Matrix3d& R) {
  intrinsics.validate("PDA source map intrinsics");
  validateRotation(R, "PDA rotation");
  cv::Mat map;
  buildSourceMap(intrinsics, R, &map);
  return map;
}

void applyPerspectiveAugmentation(const RgbdSample& s, const Eigen::Matrix3d& R, PdaResult* out) {
  if (out == nullptr) throw InputError("PDA output: the result pointer is null");
  validateRgbdSample(s, "PDA input sample");
  validateRotation(R, "PDA rotation");
  PdaResult& r = *out;
  r.rotation = R;
  r.angles = PdaAngles{};
  if (isExactIdentity(R)) {
    identityInto(s, &r);
    return;
  }

  const CameraIntrinsics& k = s.intrinsics;
  const int W = k.width, H = k.height;
  r.sample.intrinsics = k;
  r.sample.pose = rotatedPose(s.pose, R);
  prepareOutput(s, &r.sample.rgb, CV_8UC3);
  prepareOutput(s, &r.sample.depth, CV_32FC1);
  prepareOutput(s, &r.sample.valid, CV_8UC1);

  PdaScratch& work = scratch();
  buildSourceMap(k, R, &work.map);
  cv::remap(s.rgb, r.sample.rgb, work.map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  work.norms.update(k);
  const cv::Mat& norm = work.norms.norm;
  const cv::Mat& inv_norm = work.norms.inv_norm;

  // Source ray distances d = z ||K^-1 q||, NaN where the depth is unusable or the mask says padding.
  const bool has_mask = !s.valid.empty();
  work.dist.create(H, W, CV_32FC1);
  for (int v = 0; v < H; ++v) {
    const float* z = s.depth.ptr<float>(v);
    const float* n = norm.ptr<float>(v);
    const uchar* m = has_mask ? s.valid.ptr<uchar>(v) : nullptr;
    float* d = work.dist.ptr<float>(v);
    for (int u = 0; u < W; ++u) {
      const bool ok = usableDepth(z[u]) && (m == nullptr || m[u] == 255);
      d[u] = ok ? z[u] * n[u] : kNaN;
    }
  }

  const float max_x = W - 0.5f, max_y = H - 0.5f;
  const size_t dstep = work.dist.step1();
  const float* dist = work.dist.ptr<float>(0);
  for (int v = 0; v < H; ++v) {
    const float* q = work.map.ptr<float>(v);
    const float* inv = inv_norm.ptr<float>(v);
    float* zout = r.sample.depth.ptr<float>(v);
    uchar* mout = r.sample.valid.ptr<uchar>(v);
    for (int u = 0; u < W; ++u) {
      const float qx = q[2 * u], qy = q[2 * u + 1];
      if (!(qx >= -0.5f && qx < max_x && qy >= -0.5f && qy < max_y)) {
        zout[u] = kNaN;
        mout[u] = 0;
        continue;
      }
      // Nearest source pixel: q + 0.5 >= 0 here, so truncation is floor (std::floor is a libm call
      // on baseline x86-64). The clamp only guards float rounding at the far edge.
      const int xn = std::min(static_cast<int>(qx + 0.5f), W - 1);
      const int yn = std::min(static_cast<int>(qy + 0.5f), H - 1);
      if (has_mask && s.valid.ptr<uchar>(yn)[xn] != 255) {
        zout[u] = kNaN;
        mout[u] = 0;
        continue;
      }
      mout[u] = 255;
      // The nearest distance (NaN when invalid) unless the 2x2 neighbourhood can be blended.
      float d = dist[yn * dstep + xn];
      // floor(q) from the nearest pixel: q is within half a pixel of it.
      const int x0 = qx < xn ? xn - 1 : xn, y0 = qy < yn ? yn - 1 : yn;
      if (x0 >= 0 && y0 >= 0 && x0 + 1 < W && y0 + 1 < H) {
        const float* p = dist + y0 * dstep + x0;
        const float d00 = p[0], d01 = p[1], d10 = p[dstep], d11 = p[dstep + 1];
        const float lo = std::min(std::min(d00, d01), std::min(d10, d11));
        const float hi = std::max(std::max(d00, d01), std::max(d10, d11));
        // NaN fails every comparison, so one invalid neighbour rules the blend out (std::min/max
        // may drop a NaN, hence the explicit checks). Bitwise & keeps this branch-free.
        const bool blend = (d00 > 0.0f) & (d01 > 0.0f) & (d10 > 0.0f) & (d11 > 0.0f) &
                           (hi <= kBlendRatio * lo);
        if (blend) {
          const float fx = qx - x0, fy = qy - y0;
          const float top = d00 + (d01 - d00) * fx;
          const float bottom = d10 + (d11 - d10) * fx;
          d = top + (bottom - top) * fy;
        }
      }
      zout[u] = d * inv[u];  // NaN stays NaN
    }
  }
}

PdaResult applyPerspectiveAugmentation(const RgbdSample& sample, const Eigen::Matrix3d& R) {
  PdaResult r;
  applyPerspectiveAugmentation(sample, R, &r);
  return r;
}

PdaResult applyPerspectiveAugmentation(const RgbdSample& sample, const PdaAngles& angles) {
  PdaResult r = applyPerspectiveAugmentation(sample, pdaRotation(angles));
  r.angles = angles;
  return r;
}

void applyPerspectiveAugmentation(const RgbdSample& sample, const PdaAngles& angles, PdaResult* out) {
  applyPerspectiveAugmentation(sample, pdaRotation(angles), out);
  out->angles = angles;
}

PdaResult randomPerspectiveAugmentation(const RgbdSample& sample, std::mt19937_64& rng,
                                        double max_angle) {
  PdaResult r;
  randomPerspectiveAugmentation(sample, rng, &r, max_angle);
  return r;
}

void randomPerspectiveAugmentation(const RgbdSample& sample, std::mt19937_64& rng, PdaResult* out,
                                   double max_angle) {
  if (out == nullptr) throw InputError("PDA output: the result pointer is null");
  validateRgbdSample(sample, "PDA input sample");
  const PdaAngles angles = samplePdaAngles(rng, max_angle);
  applyPerspectiveAugmentation(sample, angles, out);
}

}  // namespace pose_aware_depth
