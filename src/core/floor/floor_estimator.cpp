// Up and floor from depth images (floor_estimator.h).
#include "pose_aware_depth/core/floor/floor_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"
#include "../base/splitmix_rng.h"

namespace pose_aware_depth {

namespace {

constexpr double kDeg = M_PI / 180.0;
// Normals scored per RANSAC hypothesis in the clustering; the cluster's refinement uses all.
constexpr std::size_t kScoringSubset = 20000;
// Second difference of 1/z relative to 1/z above which a pixel counts as a depth edge or crease (1/z is
// affine in (u, v) on a plane, so a plane gives 0 up to noise).
constexpr double kEdgeRelative = 0.03;
// Dominant directions this much farther from the reference up than the closest one still compete for
// up by their support.
constexpr double kUpTieDeg = 15.0;

struct Cloud {
  std::vector<Eigen::Vector3d> p;  // world points
  std::vector<Eigen::Vector3d> n;  // unit normals facing the camera that saw the point, world
};

void checkFrame(const FloorFrame& f, std::size_t i) {
  const std::string what = "floor estimator frame " + std::to_string(i);
  if (f.depth.empty() || f.depth.type() != CV_32FC1)
    throw InputError(what + ": depth must be a non-empty CV_32FC1 image in metres, got " +
                     matTypeName(f.depth.type()));
  f.intrinsics.validate(what + " intrinsics");
  if (f.depth.cols != f.intrinsics.width || f.depth.rows != f.intrinsics.height) {
    std::ostringstream s;
    s << what << ": depth is " << f.depth.cols << "x" << f.depth.rows << " but its intrinsics are "
      << f.intrinsics.width << "x" << f.intrinsics.height;
    throw InputError(s.str());
  }
  const Eigen::Matrix4d& M = f.T_world_cam.matrix();
  if (!M.allFinite()) throw InputError(what + ": T_world_cam is not finite");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6 || R.determinant() < 0.0)
    throw InputError(what + ": T_world_cam is not a rigid transform (|R^T R - I| = " + std::to_string(err) +
                     "); re-orthonormalise the rotation first");
}

// Inverse depth averaged over the valid pixels of a (2 r + 1)^2 box (options.smooth_px); pixels
// that were invalid stay NaN.
cv::Mat smoothedDepth(const cv::Mat& depth, const FloorEstimatorOptions& o) {
  cv::Mat inv(depth.size(), CV_32FC1), valid(depth.size(), CV_32FC1);
  for (int v = 0; v < depth.rows; ++v) {
    const float* d = depth.ptr<float>(v);
    float* i = inv.ptr<float>(v);
    float* m = valid.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      const bool ok = std::isfinite(d[u]) && d[u] >= o.min_depth_m && d[u] <= o.max_depth_m && d[u] > 0;
      i[u] = ok ? 1.0f / d[u] : 0.0f;
      m[u] = ok ? 1.0f : 0.0f;
    }
  }
  const cv::Size box(2 * o.smooth_px + 1, 2 * o.smooth_px + 1);
  cv::Mat inv_sum, count;
  cv::boxFilter(inv, inv_sum, CV_32F, box, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::boxFilter(valid, count, CV_32F, box, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::Mat out(depth.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  for (int v = 0; v < depth.rows; ++v) {
    const float* m = valid.ptr<float>(v);
    const float* s = inv_sum.ptr<float>(v);
    const float* c = count.ptr<float>(v);
    float* z = out.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u)
      if (m[u] > 0.0f && s[u] > 0.0f) z[u] = c[u] / s[u];
  }
  return out;
}

void addFramePoints(const FloorFrame& frame, const FloorEstimatorOptions& o, Cloud* cloud) {
  FloorFrame smoothed;
  if (o.smooth_px > 0) {
    smoothed = frame;
    smoothed.depth = smoothedDepth(frame.depth, o);
  }
  const FloorFrame& f = o.smooth_px > 0 ? smoothed : frame;
  const int W = f.depth.cols, H = f.depth.rows;
  const int step = o.normal_step_px > 0 ? o.normal_step_px : std::max(2, W / 40);
  const double budget = std::max(1, o.max_points_per_frame);
  const int stride = std::max(1, static_cast<int>(std::floor(std::sqrt(static_cast<double>(W) * H / budget))));
  const CameraIntrinsics& k = f.intrinsics;
  const Eigen::Matrix3d R = f.T_world_cam.rotation();
  const Eigen::Vector3d t = f.T_world_cam.translation();
  auto depthAt = [&](int u, int v) -> double {
    const double z = f.depth.at<float>(v, u);
    return (std::isfinite(z) && z >= o.min_depth_m && z <= o.max_depth_m) ? z : -1.0;
  };
  auto point = [&](int u, int v, double z) {
    return Eigen::Vector3d(z * (u - k.cx) / k.fx, z * (v - k.cy) / k.fy, z);
  };
  // The normal from neighbours at +-step, or at +-max(1, step / 2) where the wide stencil crosses a
  // depth edge or crease (a thin strip of floor between furniture keeps its points; they are
  // noisier on noisy depth, which the horizontal cone and the robust plane fits absorb).
  const int fine = std::max(1, step / 2);
  auto normalAt = [&](int u, int v, double z0, int s, Eigen::Vector3d* n) {
    if (u - s < 0 || u + s >= W || v - s < 0 || v + s >= H) return false;
    const double zl = depthAt(u - s, v), zr = depthAt(u + s, v);
    const double zu = depthAt(u, v - s), zd = depthAt(u, v + s);
    if (zl <= 0 || zr <= 0 || zu <= 0 || zd <= 0) return false;
    const double i0 = 1.0 / z0;
    if (std::abs(1.0 / zl + 1.0 / zr - 2.0 * i0) > kEdgeRelative * i0 ||
        std::abs(1.0 / zu + 1.0 / zd - 2.0 * i0) > kEdgeRelative * i0)
      return false;
    *n = (point(u + s, v, zr) - point(u - s, v, zl)).cross(point(u, v + s, zd) - point(u, v - s, zu));
    return true;
  };
  for (int v = fine + stride / 2; v < H - fine; v += stride) {
    for (int u = fine + stride / 2; u < W - fine; u += stride) {
      const double z0 = depthAt(u, v);
      if (z0 <= 0) continue;
      Eigen::Vector3d n;
      if (!normalAt(u, v, z0, step, &n) && !normalAt(u, v, z0, fine, &n)) continue;
      const Eigen::Vector3d p = point(u, v, z0);
      const double len = n.norm();
      if (!(len > 0.0)) continue;
      n /= len;
      if (n.dot(p) > 0.0) n = -n;  // face the camera (at the origin of its frame)
      cloud->p.push_back(R * p + t);
      cloud->n.push_back(R * n);
    }
  }
}

struct Cluster {
  Eigen::Vector3d dir;
  std::size_t count = 0;
};

/// Dominant normal directions: sequential seeded RANSAC on the sphere.
std::vector<Cluster> clusterNormals(const Cloud& c, const FloorEstimatorOptions& o, rng_detail::SplitMixRng* rng) {
  const std::size_t n = c.n.size();
  const double cos_a = std::cos(o.cluster_angle_deg * kDeg);
  std::vector<char> taken(n, 0);
  const std::size_t stride = std::max<std::size_t>(1, n / kScoringSubset);
  std::vector<Cluster> out;
  const std::size_t min_count =
      std::max<std::size_t>(10, static_cast<std::size_t>(std::ceil(o.min_cluster_fraction * n)));
  for (int k = 0; k < o.max_clusters; ++k) {
    std::vector<std::size_t> subset;
    for (std::size_t i = 0; i < n; i += stride)
      if (!taken[i]) subset.push_back(i);
    if (subset.size() < 10) break;
    std::size_t best_count = 0;
    Eigen::Vector3d best = Eigen::Vector3d::Zero();
    for (int h = 0; h < o.cluster_hypotheses; ++h) {
      const Eigen::Vector3d& d = c.n[subset[rng->next() % subset.size()]];
      std::size_t count = 0;
      for (std::size_t i : subset) count += c.n[i].dot(d) > cos_a;
      if (count > best_count) {
        best_count = count;
        best = d;
      }
    }
    // Refine on all remaining normals: the cone's mean, twice.
    std::size_t count = 0;
    for (int it = 0; it < 3; ++it) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      count = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (!taken[i] && c.n[i].dot(best) > cos_a) {
          sum += c.n[i];
          ++count;
        }
      if (count == 0 || sum.norm() == 0.0) break;
      if (it < 2) best = sum.normalized();
    }
    if (count < min_count) break;
    for (std::size_t i = 0; i < n; ++i)
      if (!taken[i] && c.n[i].dot(best) > cos_a) taken[i] = 1;
    out.push_back({best, count});
  }
  return out;
}

struct PlaneFit {
  HorizontalPlane plane;
  double extent_sigma = 0.0;  // sqrt of the smaller in-plane eigenvalue of the inlier scatter, m
  double weight = 0.0;        // inverse variance of the normal: n extent^2 / rms^2 (for refining up)
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

// Tukey biweight tuning (95 % efficiency) and the floor of its scale: exact synthetic depth has a MAD
// of ~0, and a scale below the millimetre quantisation of depth PNGs would drop good points.
constexpr double kTukeyC = 4.685;
constexpr double kMinScaleM = 0.002;

/// Robust plane through the points (iteratively reweighted PCA with Tukey weights, scale from the
/// residuals' MAD), starting from the plane perpendicular to `up` at the points' median height. A
/// height window can hold two parallel surfaces a few centimetres apart (a rug on the floor, objects
/// on a table); plain PCA would tilt between them, the robust fit keeps the majority surface.
bool fitPlane(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& up, PlaneFit* fit) {
  if (pts.size() < 3) return false;
  Eigen::Vector3d nrm = up;
  std::vector<double> r(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) r[i] = up.dot(pts[i]);
  double d = median(r);
  double c = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d evals = Eigen::Vector3d::Zero();
  for (int it = 0; it < 6; ++it) {
    for (std::size_t i = 0; i < pts.size(); ++i) r[i] = std::abs(nrm.dot(pts[i]) - d);
    c = std::max(kMinScaleM, kTukeyC * 1.4826 * median(r));
    double wsum = 0.0;
    mean.setZero();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (r[i] >= c) continue;
      const double q = 1.0 - (r[i] / c) * (r[i] / c);
      mean += q * q * pts[i];
      wsum += q * q;
    }
    if (!(wsum > 0.0)) return false;
    mean /= wsum;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (r[i] >= c) continue;
      const double q = 1.0 - (r[i] / c) * (r[i] / c);
      cov += q * q * (pts[i] - mean) * (pts[i] - mean).transpose();
    }
    cov /= wsum;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    if (es.info() != Eigen::Success) return false;
    nrm = es.eigenvectors().col(0);
    if (nrm.dot(up) < 0) nrm = -nrm;
    d = nrm.dot(mean);
    evals = es.eigenvalues();
  }
  int n = 0;
  double ss = 0.0;
  for (const auto& p : pts) {
    const double e = nrm.dot(p) - d;
    if (std::abs(e) < c) {
      ++n;
      ss += e * e;
    }
  }
  if (n < 3) return false;
  fit->plane.normal = nrm;
  fit->plane.offset = up.dot(mean);
  fit->plane.inliers = n;
  fit->plane.rms_m = std::sqrt(ss / n);
  fit->extent_sigma = std::sqrt(std::max(0.0, evals(1)));
  const double sigma = std::max(1e-3, fit->plane.rms_m);
  fit->weight = n * fit->extent_sigma * fit->extent_sigma / (sigma * sigma);
  return true;
}

struct PlaneSearch {
  std::vector<PlaneFit> planes;  // accepted, in order of support
  std::size_t horizontal = 0;
};

/// Horizontal planes for this up: points whose normal is near up, grouped by height.
PlaneSearch findHorizontalPlanes(const Cloud& c, const Eigen::Vector3d& up, const FloorEstimatorOptions& o) {
  const double cos_h = std::cos(o.horizontal_angle_deg * kDeg);
  const double tol = o.inlier_distance_m;
  std::vector<std::pair<double, std::size_t>> hs;  // (height along up, index)
  for (std::size_t i = 0; i < c.p.size(); ++i)
    if (c.n[i].dot(up) > cos_h) hs.emplace_back(up.dot(c.p[i]), i);
  std::sort(hs.begin(), hs.end());
  PlaneSearch out;
  out.horizontal = hs.size();
  const std::size_t min_support = std::max<std::size_t>(
      static_cast<std::size_t>(std::max(3, o.min_floor_points)),
      static_cast<std::size_t>(std::ceil(o.min_floor_fraction * static_cast<double>(hs.size()))));
  for (int k = 0; k < 32 && hs.size() >= min_support; ++k) {
    // The densest window of width 2 tol.
    std::size_t best_lo = 0, best_n = 0;
    for (std::size_t lo = 0, hi = 0; lo < hs.size(); ++lo) {
      if (hi < lo) hi = lo;
      while (hi < hs.size() && hs[hi].first - hs[lo].first <= 2.0 * tol) ++hi;
      if (hi - lo > best_n) {
        best_n = hi - lo;
        best_lo = lo;
      }
    }
    if (best_n < min_support) break;
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(best_n);
    for (std::size_t j = best_lo; j < best_lo + best_n; ++j) pts.push_back(c.p[hs[j].second]);
    PlaneFit fit;
    const bool ok = fitPlane(pts, up, &fit);
    // Absorb the heights near the chosen window (the noise tails of the same surface) so that they do
    // not come back as a separate plane just below or above it.
    const double centre_h = 0.5 * (hs[best_lo].first + hs[best_lo + best_n - 1].first);
    std::vector<std::pair<double, std::size_t>> rest;
    rest.reserve(hs.size() - best_n);
    for (const auto& h : hs)
      if (std::abs(h.first - centre_h) > 2.5 * tol) rest.push_back(h);
    hs.swap(rest);
    if (ok && static_cast<std::size_t>(fit.plane.inliers) >= min_support) out.planes.push_back(fit);
  }
  return out;
}

}  // namespace

FloorEstimate estimateFloor(const std::vector<FloorFrame>& frames, const FloorEstimatorOptions& o) {
  if (frames.empty()) throw InputError("floor estimator: no frames given");
  if (!(o.inlier_distance_m > 0.0) || !(o.max_depth_m > o.min_depth_m) || o.max_frames < 1 || o.smooth_px < 0)
    throw InputError("floor estimator: options need inlier_distance_m > 0, max_depth_m > min_depth_m, "
                     "max_frames >= 1 and smooth_px >= 0");
  for (std::size_t i = 0; i < frames.size(); ++i) checkFrame(frames[i], i);
  const bool single = frames.size() == 1;
  const std::string fix =
      !o.manual_fix.empty() ? o.manual_fix
      : single ? "set the camera pose by hand (--pitch-deg, --roll-deg, --cam-height-m)"
               : "set the floor by hand (--up X,Y,Z --floor-offset D, in the poses' world frame)";

  std::vector<std::size_t> use;
  const std::size_t nf = frames.size(), mf = static_cast<std::size_t>(o.max_frames);
  if (nf <= mf) {
    for (std::size_t i = 0; i < nf; ++i) use.push_back(i);
  } else {
    for (std::size_t k = 0; k < mf; ++k)
      use.push_back(mf == 1 ? 0 : static_cast<std::size_t>(std::llround(k * (nf - 1.0) / (mf - 1.0))));
  }

  FloorEstimate est;
  est.frames_used = static_cast<int>(use.size());
  Cloud cloud;
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  for (std::size_t i : use) {
    addFramePoints(frames[i], o, &cloud);
    ref += frames[i].T_world_cam.rotation() * Eigen::Vector3d(0.0, -1.0, 0.0);
  }
  if (o.up_hint.allFinite() && o.up_hint.norm() > 1e-12) ref = o.up_hint;
  if (!(ref.norm() > 1e-9)) throw InputError("floor estimator: the cameras' image axes cancel out (no average up); "
                                             "give an up hint or " + fix);
  ref.normalize();
  est.reference_up = ref;
  est.points = static_cast<int>(cloud.p.size());

  std::ostringstream none;
  if (cloud.p.size() < 50) {
    none << "floor estimator: only " << cloud.p.size() << " usable depth points (valid depth in ["
         << o.min_depth_m << ", " << o.max_depth_m << "] m with a smooth neighbourhood); cannot find the floor: "
         << fix;
    throw InputError(none.str());
  }

  rng_detail::SplitMixRng rng(rng_detail::mix64(o.seed ^ 0xF1003E57ull));
  const std::vector<Cluster> clusters = clusterNormals(cloud, o, &rng);
  // The closest dominant direction to the reference; among those nearly as close (within
  // kUpTieDeg), the best supported: at a steep pitch with a strong roll a side wall can be about as
  // close to the image's up as the floor, and the floor then fills far more of the view.
  const double cos_max = std::cos(o.max_up_angle_deg * kDeg);
  double best_angle = M_PI;
  for (const Cluster& c : clusters)
    if (c.dir.dot(ref) >= cos_max) best_angle = std::min(best_angle, std::acos(std::min(1.0, c.dir.dot(ref))));
  const Cluster* cand = nullptr;
  for (const Cluster& c : clusters) {
    if (c.dir.dot(ref) < cos_max || std::acos(std::min(1.0, c.dir.dot(ref))) > best_angle + kUpTieDeg * kDeg) continue;
    if (!cand || c.count > cand->count) cand = &c;
  }
  if (!cand) {
    none << "floor estimator: no dominant plane faces up (" << clusters.size()
         << " dominant surface directions, none within " << o.max_up_angle_deg
         << " deg of the cameras' average up); cannot find the floor: " << fix;
    throw InputError(none.str());
  }
  Eigen::Vector3d up = cand->dir;

  PlaneSearch search;
  for (int it = 0; it <= std::max(0, o.refine_iterations); ++it) {
    search = findHorizontalPlanes(cloud, up, o);
    if (search.planes.empty()) break;
    if (it == std::max(0, o.refine_iterations)) break;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const PlaneFit& f : search.planes) sum += f.weight * f.plane.normal;
    up = sum.normalized();
  }
  est.horizontal_points = static_cast<int>(search.horizontal);
  if (search.planes.empty()) {
    none << "floor estimator: no horizontal plane with enough support (" << search.horizontal
         << " points on upward-facing surfaces; a floor needs at least " << o.min_floor_points << " and "
         << 100.0 * o.min_floor_fraction << " % of them within +-" << o.inlier_distance_m
         << " m of one height); cannot find the floor: " << fix;
    throw InputError(none.str());
  }
  std::sort(search.planes.begin(), search.planes.end(),
            [](const PlaneFit& a, const PlaneFit& b) { return a.plane.offset < b.plane.offset; });
  for (const PlaneFit& f : search.planes) est.planes.push_back(f.plane);
  const PlaneFit& floor = search.planes.front();

  // Final floor offset with up fixed: Tukey location of the heights near the floor plane.
  const double cos_h = std::cos(o.horizontal_angle_deg * kDeg);
  std::vector<std::size_t> near;
  for (std::size_t i = 0; i < cloud.p.size(); ++i)
    if (cloud.n[i].dot(up) > cos_h && std::abs(up.dot(cloud.p[i]) - floor.plane.offset) <= o.inlier_distance_m)
      near.push_back(i);
  std::vector<double> hs(near.size());
  for (std::size_t j = 0; j < near.size(); ++j) hs[j] = up.dot(cloud.p[near[j]]);
  double D = median(hs), c = kMinScaleM;
  for (int it = 0; it < 6; ++it) {
    std::vector<double> r(hs.size());
    for (std::size_t j = 0; j < hs.size(); ++j) r[j] = std::abs(hs[j] - D);
    c = std::min(o.inlier_distance_m, std::max(kMinScaleM, kTukeyC * 1.4826 * median(r)));
    double num = 0.0, den = 0.0;
    for (std::size_t j = 0; j < hs.size(); ++j) {
      if (r[j] >= c) continue;
      const double q = 1.0 - (r[j] / c) * (r[j] / c);
      num += q * q * hs[j];
      den += q * q;
    }
    if (!(den > 0.0)) break;
    D = num / den;
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int n_in = 0;
  double ss = 0.0;
  for (std::size_t j = 0; j < hs.size(); ++j) {
    const double e = hs[j] - D;
    if (std::abs(e) >= c) continue;
    centroid += cloud.p[near[j]];
    ss += e * e;
    ++n_in;
  }
  if (n_in > 0) centroid /= n_in;
  est.up = up;
  est.floor_offset = D;
  est.inliers = n_in;
  est.residual_m = n_in > 0 ? std::sqrt(ss / n_in) : 0.0;
  est.floor_centroid = centroid;
  est.floor_tilt_rad = std::acos(std::min(1.0, std::max(-1.0, floor.plane.normal.dot(up))));
  est.angle_to_reference_rad = std::acos(std::min(1.0, std::max(-1.0, up.dot(ref))));
  const double sqrt_n = std::sqrt(std::max(1, n_in));
  const double formal_up = floor.extent_sigma > 0 ? est.residual_m / (sqrt_n * floor.extent_sigma) : M_PI;
  est.up_sigma_rad = std::min(M_PI, std::hypot(formal_up, est.floor_tilt_rad));
  est.offset_sigma_m = est.residual_m / sqrt_n;
  return est;
}

FloorEstimate estimateFloorSingleFrame(const cv::Mat& depth, const CameraIntrinsics& intrinsics,
                                       const FloorEstimatorOptions& options) {
  FloorFrame f;
  f.depth = depth;
  f.intrinsics = intrinsics;
  return estimateFloor({f}, options);
}

CameraPose poseFromFloor(const Eigen::Vector3d& up, double floor_offset, const Eigen::Isometry3d& T_world_cam) {
  if (!up.allFinite() || !(up.norm() > 1e-12))
    throw InputError("floor: the up vector must be finite and non-zero");
  const Eigen::Vector3d u = up.normalized();
  const Eigen::Vector3d g = -(T_world_cam.rotation().transpose() * u);
  return poseFromGravity(g, u.dot(T_world_cam.translation()) - floor_offset);
}

CameraPose poseFromFloor(const FloorEstimate& floor, const Eigen::Isometry3d& T_world_cam) {
  return poseFromFloor(floor.up, floor.floor_offset, T_world_cam);
}

Eigen::Isometry3d floorWorldFromWorld(const Eigen::Vector3d& up, double floor_offset) {
  if (!up.allFinite() || !(up.norm() > 1e-12) || !std::isfinite(floor_offset))
    throw InputError("floor: the up vector must be finite and non-zero and the floor offset finite");
  const Eigen::Vector3d u = up.normalized();
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  if (u.z() < -1.0 + 1e-12) {
    // up = -z: any half turn about a horizontal axis takes it to +z.
    A.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  } else {
    A.linear() = Eigen::Quaterniond::FromTwoVectors(u, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  A.translation() = Eigen::Vector3d(0.0, 0.0, -floor_offset);
  return A;
}

CameraPose poseSigmaFromFloor(const FloorEstimate& floor, const Eigen::Isometry3d& T_world_cam) {
  const CameraPose p = poseFromFloor(floor, T_world_cam);
  CameraPose s;
  s.pitch = floor.up_sigma_rad;
  const double st = std::sin(p.pitch);
  s.roll = st > floor.up_sigma_rad / M_PI ? std::min(M_PI, floor.up_sigma_rad / st) : M_PI;
  Eigen::Vector3d d = T_world_cam.translation() - floor.floor_centroid;
  d -= floor.up.dot(d) * floor.up;
  s.height = std::hypot(floor.offset_sigma_m, floor.up_sigma_rad * d.norm());
  return s;
}

}  // namespace pose_aware_depth
