// IMU gravity estimator cost per sample (filter and orientation paths) and per query, with a full
// 5 s history at 200 Hz (1001 states).
//
// Run: <build>/bench/bench_imu_gravity_estimator [--benchmark_repetitions=5
//      --benchmark_report_aggregates_only=true]
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"

namespace pad = pose_aware_depth;

namespace {

// A gently rocking sensor: enough rotation that the exponential map and the slerp do real work.
pad::ImuMeasurement sampleAt(double t, bool with_orientation) {
  pad::ImuMeasurement s;
  s.stamp_s = t;
  const double a = 0.1 * std::sin(2 * M_PI * 0.7 * t);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(a, Eigen::Vector3d(1, 0.3, 0).normalized()));
  s.orientation = q;
  s.has_orientation = with_orientation;
  s.linear_acceleration = q.conjugate() * Eigen::Vector3d(0.2, 0.0, 9.81);
  s.angular_velocity = Eigen::Vector3d(0.44 * std::cos(2 * M_PI * 0.7 * t), 0.1, 0.02);
  return s;
}

void addSamples(benchmark::State& state, bool with_orientation) {
  std::vector<pad::ImuMeasurement> samples;
  for (int i = 0; i < 4000; ++i) samples.push_back(sampleAt(i / 200.0, with_orientation));
  pad::ImuGravityEstimator est;
  size_t i = 0;
  double offset = 0.0;
  for (auto _ : state) {
    pad::ImuMeasurement s = samples[i];
    s.stamp_s += offset;
    benchmark::DoNotOptimize(est.add(s));
    if (++i == samples.size()) {
      i = 0;
      offset += samples.size() / 200.0;  // keep stamps increasing
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_AddFilterSample(benchmark::State& state) { addSamples(state, false); }
void BM_AddOrientationSample(benchmark::State& state) { addSamples(state, true); }

void BM_GravityAtInterpolated(benchmark::State& state) {
  pad::ImuGravityEstimator est;
  for (int i = 0; i <= 2000; ++i) est.add(sampleAt(i / 200.0, false));  // history: [5, 10] s
  Eigen::Vector3d g;
  double age;
  double t = 5.0;
  for (auto _ : state) {
    t += 0.0123;
    if (t >= 10.0) t -= 5.0;
    benchmark::DoNotOptimize(est.gravityAt(t, &g, &age));
    benchmark::DoNotOptimize(g);
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(BM_AddFilterSample);
BENCHMARK(BM_AddOrientationSample);
BENCHMARK(BM_GravityAtInterpolated);
BENCHMARK_MAIN();
