// Cost of the gravity-aware obstacle band and virtual scan per frame (issue target: <= 1 ms at the
// model's resolution, 160x120), on a rendered room view pitched 10 deg down and rolled 5 deg; also at
// 320x240 and 640x480 (the nodelet's default output_resolution is the camera's). Arguments: width,
// outputs (1 = cloud, 2 = scan, 3 = both). Figures go to docs/PERFORMANCE.md.
//
//   <build>/bench/bench_obstacle_band --benchmark_min_time=1
#include <vector>

#include <benchmark/benchmark.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/outputs/obstacle_band.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;

void obstacleBand(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int outputs = static_cast<int>(state.range(1));
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(width, width * 3 / 4, 300.0 * width / 320.0);
  const pad::Scene scene = pad::makeScene(18, 0);
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(scene);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pad::worldFromCameraRotation(0.4, 80 * kDeg, 5 * kDeg);
  T.translation() = Eigen::Vector3d(b.center().x(), b.center().y(), 1.2);
  const pad::RenderedFrame f = pad::renderFrame(scene, k, T);
  const pad::CameraPose pose = pad::poseFromWorldTransform(T);
  pad::ObstacleBand band;
  std::vector<Eigen::Vector3f> pts;
  pad::VirtualScan scan;
  for (auto _ : state) {
    band.compute(f.depth, k, pose, (outputs & 1) ? &pts : nullptr, (outputs & 2) ? &scan : nullptr);
    benchmark::DoNotOptimize(pts.data());
    benchmark::DoNotOptimize(scan.ranges.data());
  }
  state.counters["band_points"] = static_cast<double>(pts.size());
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK(obstacleBand)
    ->ArgNames({"width", "outputs"})
    ->Args({160, 3})
    ->Args({160, 1})
    ->Args({160, 2})
    ->Args({320, 3})
    ->Args({640, 3})
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
