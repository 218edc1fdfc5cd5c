// Per-frame cost of the pose self-check's floor observation (at the default model size, 160x120) and
// of the depth confidence (without the flipped forward: at 160x120; at 640x480 per full-resolution
// pixel; and, as the nodelet does it, at 160x120 resized to 640x480), one thread, on a rendered
// furnished room. The flipped forward of confidence_flip is one more network forward
// (inference_latency_ms in the nodelet's diagnostics), not measured here.
//
// Run: <build>/bench/bench_pose_check_confidence [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
#include <cmath>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/outputs/depth_confidence.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/core/floor/pose_self_check.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;

namespace {

struct Frame {
  cv::Mat depth;
  pad::CameraIntrinsics k;
  pad::CameraPose pose;
};

Frame frame(int width, int height) {
  Frame f;
  const pad::Scene s = pad::makeScene(16, 2);
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(s);
  f.k = pad::CameraIntrinsics::centred(width, height, 0.8125 * width);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pad::worldFromCameraRotation(0.7, 75 * M_PI / 180.0, 0.05);
  T.translation() = Eigen::Vector3d(b.center().x(), b.center().y(), 1.3);
  for (double dx = 0; !pad::isCameraPositionFree(s, T.translation(), 0.3) && dx < 3; dx += 0.1) {
    T.translation().x() = b.center().x() + dx;
  }
  f.depth = pad::renderFrame(s, f.k, T).depth;
  f.pose = pad::poseFromWorldTransform(T);
  return f;
}

void BM_ObserveFloor160x120(benchmark::State& state) {
  static const Frame f = frame(160, 120);
  pad::FloorObservation o;
  for (auto _ : state) {
    o = pad::observeFloor(f.depth, f.k, f.pose);
    benchmark::DoNotOptimize(o.height);
  }
  state.counters["ok"] = o.ok;
  state.counters["support"] = o.support;
}

void confidence(benchmark::State& state, int width, int height) {
  const Frame f = frame(width, height);
  cv::Mat c;
  for (auto _ : state) {
    c = pad::depthConfidence(f.depth, f.k, &f.pose, cv::Mat());
    benchmark::DoNotOptimize(c.data);
  }
}
void BM_Confidence160x120(benchmark::State& s) { confidence(s, 160, 120); }
void BM_Confidence640x480(benchmark::State& s) { confidence(s, 640, 480); }

// The nodelet's way for a 640x480 camera and a 160x120 model: the confidence of the model-size
// prediction, resized like the depth (depthToSource: bilinear into the crop, here the whole image),
// then 0 where the published depth is invalid.
void BM_Confidence160x120To640x480(benchmark::State& state) {
  const Frame f = frame(160, 120);
  const Frame full = frame(640, 480);
  pad::ModelGeometry g;
  g.source = full.k;
  g.model = f.k;
  g.crop = {0, 0, 640, 480};
  g.width = 160;
  g.height = 120;
  cv::Mat c;
  for (auto _ : state) {
    c = pad::depthToSource(pad::depthConfidence(f.depth, f.k, &f.pose, cv::Mat()), g);
    for (int v = 0; v < c.rows; ++v) {
      float* p = c.ptr<float>(v);
      const float* d = full.depth.ptr<float>(v);
      for (int u = 0; u < c.cols; ++u)
        if (!(std::isfinite(p[u]) && std::isfinite(d[u]))) p[u] = 0.0f;
    }
    benchmark::DoNotOptimize(c.data);
  }
}

BENCHMARK(BM_ObserveFloor160x120)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Confidence160x120)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Confidence640x480)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Confidence160x120To640x480)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
