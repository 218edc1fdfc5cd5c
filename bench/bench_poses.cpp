// Pose-pool generation, trajectory planning and evaluation, and IMU simulation speed.
//
// Run: <build>/bench/bench_poses [--benchmark_repetitions=3 --benchmark_report_aggregates_only=true]
// Pool generation includes building the rooms (makeScene, one per 30 rows) and the free-position
// rejection; it is timed on 1 and 2 threads. All timings are wall-clock (UseRealTime): CPU time
// would count only the calling thread.
#include <cstdint>

#include <benchmark/benchmark.h>

#include "pose_aware_depth/core/synth/imu_simulation.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "pose_aware_depth/core/synth/trajectory.h"

namespace pad = pose_aware_depth;

namespace {

void BM_PosePool(benchmark::State& state) {
  const pad::PosePreset preset = pad::posePreset("interiornet");
  const int rows = 3000;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pad::generatePosePool(preset, rows, ++seed, {}, static_cast<int>(state.range(0))));
  }
  state.SetItemsProcessed(state.iterations() * rows);  // items = pool rows
}
BENCHMARK(BM_PosePool)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_TrajectoryPlan60s(benchmark::State& state) {
  const pad::Scene scene = pad::makeScene(3, 2);
  pad::TrajectoryParams p = pad::trajectoryParamsForPreset("scannet");
  p.duration_s = 60.0;
  std::uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(pad::Trajectory(scene, p, ++seed));
}
BENCHMARK(BM_TrajectoryPlan60s)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_TrajectoryAt(benchmark::State& state) {
  pad::TrajectoryParams p = pad::trajectoryParamsForPreset("scannet");
  p.duration_s = 60.0;
  const pad::Trajectory traj(pad::makeScene(3, 2), p, 1);
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(traj.at(t));
    t += 0.0137;
    if (t > 60.0) t = 0.0;
  }
}
BENCHMARK(BM_TrajectoryAt)->UseRealTime();

void BM_SimulateImu60s(benchmark::State& state) {
  pad::TrajectoryParams p = pad::trajectoryParamsForPreset("scannet");
  p.duration_s = 60.0;
  const pad::Trajectory traj(pad::makeScene(3, 2), p, 1);
  pad::ImuParams imu;
  imu.accel_noise_sd = 0.02;
  imu.gyro_noise_sd = 0.002;
  for (auto _ : state) benchmark::DoNotOptimize(pad::simulateImu(traj, imu, 3));
  state.SetItemsProcessed(state.iterations() * 12001);  // items = IMU samples (60 s at 200 Hz)
}
BENCHMARK(BM_SimulateImu60s)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
