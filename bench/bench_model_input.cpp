// The predictor's steps around the network forward, at the nodelet's typical sizes (640x480 camera,
// 160x120 model): ModelInputBuilder::build (crop, INTER_AREA resize, RGB scaling, CPP map) and
// depthToSource (bilinear back to the camera resolution, NaN outside the crop). Sources: 640x480
// (factor 4) and 1280x720 (cropped to 960x720, factor 6).
//
// Run: <build>/bench/bench_model_input [--benchmark_repetitions=5 --benchmark_report_aggregates_only=true]
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "pose_aware_depth/core/geometry/model_input.h"

namespace pad = pose_aware_depth;

namespace {

cv::Mat noiseRgb(int w, int h) {
  cv::Mat m(h, w, CV_8UC3);
  cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(255));
  return m;
}

pad::ModelInputSpec spec160(pad::PoseEncoding e) {
  pad::ModelInputSpec s;
  s.width = 160;
  s.height = 120;
  s.encoding = e;
  return s;
}

// Arguments: source width, source height (the source is cropped to 4:3 when its aspect differs).
void BM_BuildCpp(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const cv::Mat rgb = noiseRgb(w, h);
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(w, h, 0.9 * w);
  pad::ModelInputBuilder b(spec160(pad::PoseEncoding::kCpp));
  std::vector<float> out(b.floatCount());
  const pad::CameraPose pose{1.4, 0.05, 1.3};
  for (auto _ : state) {
    b.build(rgb, k, &pose, out.data());
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_BuildCpp)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMicrosecond);

void BM_DepthToSource(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const pad::ModelGeometry g =
      pad::modelGeometry(pad::CameraIntrinsics::centred(w, h, 0.9 * w), spec160(pad::PoseEncoding::kCpp));
  cv::Mat model(120, 160, CV_32FC1);
  cv::randu(model, 1.0f, 10.0f);
  for (auto _ : state) {
    const cv::Mat out = pad::depthToSource(model, g);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_DepthToSource)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // the nodelet's worker measures its own thread; OpenCV's pool would hide CPU time
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
