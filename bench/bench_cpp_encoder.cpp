// CPP encoder speed (320x240, one thread) and accuracy against the double-precision definition.
//
// Run: <build>/bench/bench_cpp_encoder [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
// Before the timings it prints the maximum |encoder - cppReferenceValue| over every pixel for a sweep
// of poses (pitch 0..180 deg step 30, roll -170..180 deg step 70, seven heights inside and outside
// the room; see maxAbsError for the pixels skipped); each timed case also carries its own max_abs_err.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <benchmark/benchmark.h>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;

pad::CameraIntrinsics benchIntrinsics() {
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  k.cx = 160.0;  // the CONVENTIONS.md reference camera
  k.cy = 120.0;
  return k;
}

// Over every pixel. For a pose outside the room, pixels within rounding of the horizon (|s| < 1e-12)
// are skipped: there the definition jumps between the fallback and M = +inf (s = 0), and which one a
// pixel gets depends on the last bit of s, in the reference as much as in the encoder.
double maxAbsError(const pad::CppEncoder& enc, const pad::CameraPose& pose) {
  std::vector<float> buf(enc.floatCount());
  const pad::CppEncodeStatus st = enc.encodeInto(pose, buf.data(), buf.size());
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(pose.pitch, pose.roll);
  const Eigen::Matrix3d kinv = enc.intrinsics().Kinv();
  double worst = 0.0;
  const int w = enc.width(), h = enc.height();
  for (int c = 0; c < enc.channels(); ++c) {
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        if (st.outside_room && std::fabs(g.dot(kinv * Eigen::Vector3d(u, v, 1.0))) < 1e-12) continue;
        const double ref = pad::cppReferenceValue(enc.intrinsics(), enc.options(), pose, u, v, c);
        const double got = buf[(static_cast<size_t>(c) * h + v) * w + u];
        worst = std::max(worst, std::fabs(got - ref));
      }
    }
  }
  return worst;
}

void printAccuracySweep() {
  for (pad::CppVariant variant : {pad::CppVariant::kAtan, pad::CppVariant::kClip}) {
    pad::CppEncoderOptions opt;
    opt.variant = variant;
    const pad::CppEncoder enc(benchIntrinsics(), opt);
    double worst = 0.0;
    int poses = 0;
    for (double pitch_deg = 0.0; pitch_deg <= 180.0; pitch_deg += 30.0) {
      for (double roll_deg = -170.0; roll_deg <= 180.0; roll_deg += 70.0) {
        for (double h : {0.05, 0.3, 1.2, 1.5, 2.9, -0.5, 3.5}) {
          worst = std::max(worst, maxAbsError(enc, pad::CameraPose{pitch_deg * kDeg, roll_deg * kDeg, h}));
          ++poses;
        }
      }
    }
    std::printf("accuracy %-5s 320x240: max |encoder - double reference| = %.3g over %d poses x 76800 px\n",
                pad::cppVariantName(variant), worst, poses);
  }
}

void runEncode(benchmark::State& state, pad::CppVariant variant, const pad::CameraPose& pose) {
  pad::CppEncoderOptions opt;
  opt.variant = variant;
  const pad::CppEncoder enc(benchIntrinsics(), opt);
  std::vector<float> buf(enc.floatCount());
  for (auto _ : state) {
    const pad::CppEncodeStatus st = enc.encodeInto(pose, buf.data(), buf.size());
    benchmark::DoNotOptimize(buf.data());
    benchmark::DoNotOptimize(st);
    benchmark::ClobberMemory();
  }
  state.counters["max_abs_err"] = maxAbsError(enc, pose);
  state.counters["px_per_s"] =
      benchmark::Counter(static_cast<double>(enc.width()) * enc.height(), benchmark::Counter::kIsIterationInvariantRate);
}

// A general pose (roll != 0: s varies along every row), the reference pose 2 of CONVENTIONS.md.
const pad::CameraPose kTilted{60.0 * kDeg, 10.0 * kDeg, 1.2};

void BM_CppAtan_320x240(benchmark::State& state) { runEncode(state, pad::CppVariant::kAtan, kTilted); }
void BM_CppClip_320x240(benchmark::State& state) { runEncode(state, pad::CppVariant::kClip, kTilted); }
void BM_CppNaive_320x240(benchmark::State& state) { runEncode(state, pad::CppVariant::kNaive, kTilted); }
// roll = 0: s is constant along rows, one double value per row.
void BM_CppAtanRoll0_320x240(benchmark::State& state) {
  runEncode(state, pad::CppVariant::kAtan, pad::CameraPose{90.0 * kDeg, 0.0, 1.5});
}
// Below the floor: the kernel that checks and counts fallback pixels.
void BM_CppAtanOutsideRoom_320x240(benchmark::State& state) {
  runEncode(state, pad::CppVariant::kAtan, pad::CameraPose{60.0 * kDeg, 10.0 * kDeg, -0.5});
}
// encode() with its allocation of the output cv::Mat.
void BM_CppAtanAllocating_320x240(benchmark::State& state) {
  const pad::CppEncoder enc(benchIntrinsics());
  for (auto _ : state) {
    pad::CppMap m = enc.encode(kTilted);
    benchmark::DoNotOptimize(m.planes[0].data);
  }
}

// For comparison: the straightforward implementation (double s, double std::atan per pixel).
void BM_ScalarDoubleStdAtan_320x240(benchmark::State& state) {
  const pad::CameraIntrinsics k = benchIntrinsics();
  const Eigen::Vector3d g = pad::gravityFromPitchRoll(kTilted.pitch, kTilted.roll);
  std::vector<float> buf(static_cast<size_t>(k.width) * k.height);
  const double h = kTilted.height, c = 3.0;
  for (auto _ : state) {
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        const double s = g.x() * (u - k.cx) / k.fx + g.y() * (v - k.cy) / k.fy + g.z();
        const double m = s > 0 ? h / s : s < 0 ? (c - h) / -s : HUGE_VAL;
        buf[static_cast<size_t>(v) * k.width + u] = static_cast<float>(std::atan(m));
      }
    }
    benchmark::DoNotOptimize(buf.data());
    benchmark::ClobberMemory();
  }
}

BENCHMARK(BM_CppAtan_320x240)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CppClip_320x240)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CppNaive_320x240)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CppAtanRoll0_320x240)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CppAtanOutsideRoom_320x240)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CppAtanAllocating_320x240)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScalarDoubleStdAtan_320x240)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  printAccuracySweep();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
