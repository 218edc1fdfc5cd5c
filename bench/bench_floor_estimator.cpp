// Floor estimator speed (floor_estimator.h): one 640 x 480 frame, and a 100-frame sequence (the import
// default: up to 100 frames per scene), on one thread, Kinect-sized frames of a generated room.
//
// Run: <build>/bench/bench_floor_estimator [--benchmark_repetitions=3 --benchmark_report_aggregates_only=true]
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "pose_aware_depth/core/floor/floor_estimator.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;

namespace {

/// 100 posed 640 x 480 depth frames (fx = 585) that see the floor, rendered once.
const std::vector<pad::FloorFrame>& frames() {
  static const std::vector<pad::FloorFrame> f = [] {
    pad::SceneParams params;
    params.furniture_per_10m2 = 2.5;
    const pad::Scene scene = pad::makeScene(1, 0, params);
    const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(640, 480, 585.0);
    const Eigen::AlignedBox3d b = pad::sceneFreeBounds(scene);
    std::mt19937_64 rng(1);
    auto unit = [&]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    pad::RenderOptions ro;
    ro.threads = 0;
    std::vector<pad::FloorFrame> out;
    while (out.size() < 100) {
      const Eigen::Vector3d p(b.min().x() + unit() * b.sizes().x(), b.min().y() + unit() * b.sizes().y(),
                              1.2 + 0.5 * unit());
      if (!pad::isCameraPositionFree(scene, p, 0.3)) continue;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = pad::worldFromCameraRotation(unit() * 6.28, (70 + 30 * unit()) * M_PI / 180, 0.1 * (unit() - 0.5));
      T.translation() = p;
      pad::FloorFrame fr;
      fr.depth = pad::renderFrame(scene, k, T, ro).depth;
      fr.intrinsics = k;
      fr.T_world_cam = T;
      out.push_back(fr);
    }
    return out;
  }();
  return f;
}

void BM_SingleFrame640x480(benchmark::State& state) {
  const pad::FloorFrame& f = frames()[1];  // frame 1 sees the floor
  for (auto _ : state) benchmark::DoNotOptimize(pad::estimateFloorSingleFrame(f.depth, f.intrinsics));
}
BENCHMARK(BM_SingleFrame640x480)->Unit(benchmark::kMillisecond);

void BM_Sequence100Frames640x480(benchmark::State& state) {
  const std::vector<pad::FloorFrame>& f = frames();
  for (auto _ : state) benchmark::DoNotOptimize(pad::estimateFloor(f));
}
BENCHMARK(BM_Sequence100Frames640x480)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
