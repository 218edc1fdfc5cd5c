#include "pose_aware_depth/core/synth/pose_presets.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <sstream>
#include <thread>

#include "pose_aware_depth/core/base/error.h"
#include "pose_rng.h"

namespace pose_aware_depth {
namespace {

constexpr double kDeg = M_PI / 180.0;

PoseDistribution uniformDist(double lo, double hi) {
  PoseDistribution d;
  d.kind = PoseDistribution::Kind::kUniform;
  d.min = lo;
  d.max = hi;
  d.mean = 0.5 * (lo + hi);
  d.sd = (hi - lo) / std::sqrt(12.0);
  d.tail_mean = d.mean;
  d.tail_sd = d.sd;
  return d;
}

PoseDistribution normalDist(double mean, double sd, double lo, double hi, double tail_weight = 0.0,
                            double tail_mean = 0.0, double tail_sd = 0.0) {
  PoseDistribution d;
  d.kind = PoseDistribution::Kind::kNormal;
  d.mean = mean;
  d.sd = sd;
  d.min = lo;
  d.max = hi;
  d.tail_weight = tail_weight;
  d.tail_mean = tail_weight > 0.0 ? tail_mean : mean;
  d.tail_sd = tail_weight > 0.0 ? tail_sd : sd;
  return d;
}

// Defaults chosen to match the description of each dataset (see docs/POSE_PRESETS.md):
// InteriorNet's renders are mostly level with a long tail of tilted views; ScanNet's hand-held
// sweeps look down at furniture and roll freely.
PosePreset interiorNetPreset() {
  PosePreset p;
  p.name = "interiornet";
  p.pitch = normalDist(92 * kDeg, 8 * kDeg, 10 * kDeg, 170 * kDeg, 0.15, 90 * kDeg, 25 * kDeg);
  p.roll = normalDist(0.0, 1.5 * kDeg, -10 * kDeg, 10 * kDeg);
  p.height = normalDist(1.35, 0.4, 0.5, 2.2);
  return p;
}

PosePreset scanNetPreset() {
  PosePreset p;
  p.name = "scannet";
  p.pitch = normalDist(75 * kDeg, 12 * kDeg, 15 * kDeg, 150 * kDeg, 0.05, 75 * kDeg, 30 * kDeg);
  p.roll = normalDist(0.0, 5 * kDeg, -25 * kDeg, 25 * kDeg);
  p.height = normalDist(1.4, 0.2, 1.0, 1.8);
  return p;
}

PosePreset uniformPreset() {
  PosePreset p;
  p.name = "uniform";
  p.pitch = uniformDist(30 * kDeg, 150 * kDeg);
  p.roll = uniformDist(-30 * kDeg, 30 * kDeg);
  p.height = uniformDist(0.3, 2.4);
  return p;
}

void requireFinite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw InputError("pose preset: " + what + " must be finite");
}

void validateDistribution(const PoseDistribution& d, const std::string& axis, double lo_limit,
                          double hi_limit, const char* unit_note) {
  requireFinite(d.min, axis + " min");
  requireFinite(d.max, axis + " max");
  if (d.min > d.max) throw InputError("pose preset: " + axis + " min must not exceed max");
  if (d.min < lo_limit || d.max > hi_limit) {
    std::ostringstream s;
    s << "pose preset: " << axis << " range must lie within " << unit_note;
    throw InputError(s.str());
  }
  if (d.kind == PoseDistribution::Kind::kNormal) {
    requireFinite(d.mean, axis + " mean");
    requireFinite(d.sd, axis + " sd");
    requireFinite(d.tail_weight, axis + " tail-weight");
    if (!(d.sd > 0.0)) throw InputError("pose preset: " + axis + " sd must be > 0");
    if (d.tail_weight < 0.0 || d.tail_weight > 1.0) {
      throw InputError("pose preset: " + axis + " tail-weight must be in [0, 1]");
    }
    if (d.tail_weight > 0.0) {
      requireFinite(d.tail_mean, axis + " tail-mean");
      requireFinite(d.tail_sd, axis + " tail-sd");
      if (!(d.tail_sd > 0.0)) throw InputError("pose preset: " + axis + " tail-sd must be > 0");
    }
  }
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
}

void describeDistribution(std::ostringstream& o, const char* axis, const PoseDistribution& d,
                          double scale, const char* unit) {
  o << axis << ": " << distributionKindName(d.kind);
  if (d.kind == PoseDistribution::Kind::kNormal) {
    o << " mean " << fmt(d.mean / scale) << " sd " << fmt(d.sd / scale) << unit;
    if (d.tail_weight > 0.0) {
      o << ", tail " << fmt(d.tail_weight) << " x normal(" << fmt(d.tail_mean / scale) << ", "
        << fmt(d.tail_sd / scale) << unit << ")";
    }
    o << ", truncated to";
  }
  o << " [" << fmt(d.min / scale) << ", " << fmt(d.max / scale) << "]" << unit << "\n";
}

}  // namespace

std::vector<std::string> posePresetNames() { return {"interiornet", "scannet", "uniform"}; }

PosePreset posePreset(const std::string& name) {
  if (name == "interiornet") return interiorNetPreset();
  if (name == "scannet") return scanNetPreset();
  if (name == "uniform") return uniformPreset();
  throw InputError("unknown pose preset '" + name + "': use interiornet, scannet or uniform");
}

void validatePosePreset(const PosePreset& p) {
  validateDistribution(p.pitch, "pitch", 0.0, M_PI, "[0, 180] deg");
  validateDistribution(p.roll, "roll", -M_PI, M_PI, "[-180, 180] deg");
  validateDistribution(p.height, "height", 0.0, 1e3, "(0, 1000] m");
  requireFinite(p.clearance_m, "clearance-m");
  requireFinite(p.ceiling_margin_m, "ceiling-margin-m");
  if (p.clearance_m < 0.0) throw InputError("pose preset: clearance-m must be >= 0");
  if (p.ceiling_margin_m < 0.0) throw InputError("pose preset: ceiling-margin-m must be >= 0");
  if (p.height.max <= p.clearance_m) {
    throw InputError("pose preset: height max must exceed clearance-m (cameras keep clearance-m "
                     "from the floor)");
  }
  if (p.frames_per_scene < 1) throw InputError("pose preset: frames-per-scene must be >= 1");
}

const char* distributionKindName(PoseDistribution::Kind kind) {
  return kind == PoseDistribution::Kind::kUniform ? "uniform" : "normal";
}

PoseDistribution::Kind parseDistributionKind(const std::string& name) {
  if (name == "uniform") return PoseDistribution::Kind::kUniform;
  if (name == "normal") return PoseDistribution::Kind::kNormal;
  throw InputError("unknown distribution kind '" + name + "': use uniform or normal");
}

const std::vector<PresetParameter>& presetParameters() {
  static const std::vector<PresetParameter> table = [] {
    std::vector<PresetParameter> t;
    struct Axis {
      const char* name;
      const char* unit_flag;  // "deg" or "m"
      double to_si;
      PoseDistribution PosePreset::*member;
    };
    const Axis axes[] = {{"pitch", "deg", kDeg, &PosePreset::pitch},
                         {"roll", "deg", kDeg, &PosePreset::roll},
                         {"height", "m", 1.0, &PosePreset::height}};
    struct Field {
      const char* name;
      const char* help;
      double PoseDistribution::*member;
      bool angle_scaled;  // tail-weight is a probability, never scaled
    };
    const Field fields[] = {
        {"min", "lower truncation bound (uniform: range start)", &PoseDistribution::min, true},
        {"max", "upper truncation bound (uniform: range end)", &PoseDistribution::max, true},
        {"mean", "mean of the main normal component", &PoseDistribution::mean, true},
        {"sd", "standard deviation of the main normal component", &PoseDistribution::sd, true},
        {"tail-weight", "probability of the wide tail component, [0, 1]",
         &PoseDistribution::tail_weight, false},
        {"tail-mean", "mean of the tail component", &PoseDistribution::tail_mean, true},
        {"tail-sd", "standard deviation of the tail component", &PoseDistribution::tail_sd, true},
    };
    for (const Axis& a : axes) {
      for (const Field& f : fields) {
        PresetParameter p;
        p.flag = std::string(a.name) + "-" + f.name + (f.angle_scaled ? std::string("-") + a.unit_flag : "");
        p.help = std::string(a.name) + ": " + f.help;
        p.to_si = f.angle_scaled ? a.to_si : 1.0;
        auto am = a.member;
        auto fm = f.member;
        p.ref = [am, fm](PosePreset& preset) -> double& { return (preset.*am).*fm; };
        t.push_back(p);
      }
    }
    PresetParameter c;
    c.flag = "clearance-m";
    c.help = "minimum distance of the camera from any surface (walls, furniture, floor, ceiling)";
    c.ref = [](PosePreset& preset) -> double& { return preset.clearance_m; };
    t.push_back(c);
    PresetParameter m;
    m.flag = "ceiling-margin-m";
    m.help = "heights stay at most ceiling - max(margin, clearance) in each room";
    m.ref = [](PosePreset& preset) -> double& { return preset.ceiling_margin_m; };
    t.push_back(m);
    return t;
  }();
  return table;
}

std::string describePosePreset(const PosePreset& p) {
  std::ostringstream o;
  o << "preset " << p.name << "\n";
  describeDistribution(o, "  pitch ", p.pitch, kDeg, " deg");
  describeDistribution(o, "  roll  ", p.roll, kDeg, " deg");
  describeDistribution(o, "  height", p.height, 1.0, " m");
  o << "  yaw   : uniform [-180, 180) deg\n";
  o << "  clearance " << fmt(p.clearance_m) << " m, ceiling margin " << fmt(p.ceiling_margin_m)
    << " m, " << p.frames_per_scene << " frames per scene\n";
  return o.str();
}

double samplePoseDistribution(const PoseDistribution& d, double lo, double hi,
                              const std::function<double()>& uniform01,
                              const std::function<double()>& normal01) {
  const double a = std::max(lo, d.min), b = std::min(hi, d.max);
  if (!(a < b)) {
    if (a == b) return a;
    return d.min > hi ? hi : lo;  // the hard limits [lo, hi] win over the preset's range
  }
  if (d.kind == PoseDistribution::Kind::kUniform) return a + (b - a) * uniform01();
  for (int tries = 0; tries < 256; ++tries) {
    const bool tail = d.tail_weight > 0.0 && uniform01() < d.tail_weight;
    const double v = tail ? d.tail_mean + d.tail_sd * normal01() : d.mean + d.sd * normal01();
    if (v >= a && v <= b) return v;
  }
  // The interval lies far out in the tails: acceptance is below ~1 %, uniform is a fair stand-in.
  return a + (b - a) * uniform01();
}

std::vector<PoseSample> generatePosePool(const PosePreset& preset, int count, std::uint64_t seed,
                                         const SceneParams& scene_params, int threads) {
  return generatePosePoolIn(preset, count, seed, [&](int s) { return makeScene(seed, s, scene_params); }, threads);
}

std::vector<PoseSample> generatePosePoolIn(const PosePreset& preset, int count, std::uint64_t seed,
                                           const SceneSource& scenes, int threads) {
  validatePosePreset(preset);
  if (count < 0) throw InputError("pose pool: count must be >= 0");
  std::vector<PoseSample> rows(static_cast<size_t>(count));
  if (count == 0) return rows;
  const int fps = preset.frames_per_scene;
  const int scene_count = (count + fps - 1) / fps;
  int n_threads = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  n_threads = std::max(1, std::min(n_threads, scene_count));

  std::atomic<int> next_scene{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto worker = [&]() {
    try {
      for (;;) {
        const int s = next_scene.fetch_add(1);
        if (s >= scene_count) return;
        {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (error) return;
        }
        const Scene scene = scenes(s);
        const double ceiling = sceneCeilingHeight(scene);
        const Eigen::AlignedBox3d bounds = sceneFreeBounds(scene);
        const double z_lo = preset.clearance_m;
        const double z_hi = ceiling - std::max(preset.ceiling_margin_m, preset.clearance_m);
        if (!(z_hi > z_lo)) {
          std::ostringstream m;
          m << "pose pool: scene " << s << " has a " << ceiling << " m ceiling, too low for "
            << "clearance-m " << preset.clearance_m << " and ceiling-margin-m "
            << preset.ceiling_margin_m << "; lower them or raise the scene's minimum ceiling";
          throw InputError(m.str());
        }
        const int first = s * fps, last = std::min(count, first + fps);
        for (int i = first; i < last; ++i) {
          pose_detail::PoseRng rng(pose_detail::hashKey(seed, pose_detail::kStreamPoolRow,
                                                        static_cast<std::uint64_t>(i)));
          const std::function<double()> u01 = [&rng] { return rng.uniform(); };
          const std::function<double()> n01 = [&rng] { return rng.normal(); };
          PoseSample& row = rows[static_cast<size_t>(i)];
          row.id = i;
          row.scene_id = s;
          // Fixed draw order (yaw, pitch, roll, then positions) keeps rows reproducible.
          row.yaw = rng.uniform(-M_PI, M_PI);
          row.pitch = samplePoseDistribution(preset.pitch, 0.0, M_PI, u01, n01);
          row.roll = samplePoseDistribution(preset.roll, -M_PI, M_PI, u01, n01);
          if (row.roll <= -M_PI) row.roll = M_PI;  // keep (-pi, pi]
          bool placed = false;
          for (int h_try = 0; h_try < 20 && !placed; ++h_try) {
            const double z = samplePoseDistribution(preset.height, z_lo, z_hi, u01, n01);
            // Only x, y are redrawn for a given height, so furniture does not bias the heights
            // (low heights collide more often, but a free x, y exists in any realistic room).
            for (int xy_try = 0; xy_try < 200; ++xy_try) {
              const Eigen::Vector3d p(rng.uniform(bounds.min().x(), bounds.max().x()),
                                      rng.uniform(bounds.min().y(), bounds.max().y()), z);
              if (isCameraPositionFree(scene, p, preset.clearance_m)) {
                row.position = p;
                placed = true;
                break;
              }
            }
          }
          if (!placed) {
            std::ostringstream m;
            m << "pose pool: no free camera position found in scene " << s << " (row " << i
              << ") after 4000 tries with clearance-m " << preset.clearance_m
              << "; lower --clearance-m or the furniture density";
            throw InputError(m.str());
          }
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  if (n_threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < n_threads; ++t) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
  return rows;
}

}  // namespace pose_aware_depth
