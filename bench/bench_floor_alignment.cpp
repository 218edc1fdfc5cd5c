// Floor-prior alignment cost per frame at the default model size (160x120, one thread), on a rendered
// furnished room with the floor in view (the fit accepts it: counter ok = 1): scale only
// (relative_depth) and scale + shift (relative_inverse_depth), plane test included. The budget is 2 ms
// per frame (docs/PERFORMANCE.md).
//
// Run: <build>/bench/bench_floor_alignment [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
#include <cmath>

#include <benchmark/benchmark.h>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/floor/floor_alignment.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;

namespace {

struct Frame {
  cv::Mat raw_depth, raw_inverse;
  pad::CameraIntrinsics k;
  pad::CameraPose pose;
};

const Frame& frame() {
  static const Frame f = [] {
    Frame f;
    const pad::Scene s = pad::makeScene(16, 2);
    const Eigen::AlignedBox3d b = pad::sceneFreeBounds(s);
    f.k = pad::CameraIntrinsics::centred(160, 120, 130.0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = pad::worldFromCameraRotation(-0.8, 75 * M_PI / 180.0, 0.05);
    T.translation() = Eigen::Vector3d(b.center().x(), b.center().y(), 1.3);
    for (double dx = 0; !pad::isCameraPositionFree(s, T.translation(), 0.3) && dx < 3; dx += 0.1) {
      T.translation().x() = b.center().x() + dx;
    }
    const cv::Mat depth = pad::renderFrame(s, f.k, T).depth;
    f.pose = pad::poseFromWorldTransform(T);
    f.raw_depth = depth * 0.37;
    f.raw_inverse.create(depth.size(), CV_32FC1);
    for (int i = 0; i < depth.rows * depth.cols; ++i) f.raw_inverse.at<float>(i) = 2.0f / depth.at<float>(i) + 0.3f;
    return f;
  }();
  return f;
}

void run(benchmark::State& state, pad::DepthOutputKind kind) {
  const Frame& f = frame();
  const cv::Mat& raw = kind == pad::DepthOutputKind::kRelativeInverseDepth ? f.raw_inverse : f.raw_depth;
  pad::FloorAlignmentResult r;
  for (auto _ : state) {
    r = pad::alignToFloor(raw, f.k, f.pose, kind);
    benchmark::DoNotOptimize(r.alignment.scale);
  }
  state.counters["ok"] = r.ok;
  state.counters["support"] = r.support;
  state.counters["candidates"] = r.candidates;
}

void BM_FloorAlignScale160x120(benchmark::State& s) { run(s, pad::DepthOutputKind::kRelativeDepth); }
void BM_FloorAlignScaleShift160x120(benchmark::State& s) { run(s, pad::DepthOutputKind::kRelativeInverseDepth); }
BENCHMARK(BM_FloorAlignScale160x120)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FloorAlignScaleShift160x120)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
