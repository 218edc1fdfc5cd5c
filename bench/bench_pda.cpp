// Augmentation cost per 320x240 RGB + depth sample, single thread (OpenCV's own threading is switched
// off in main, so the figure is what one data-loader worker pays).
//   build: cmake --build <build> --target bench_pda -j1
//   run:   <build>/bench/bench_pda --benchmark_min_time=2
// Target for PDA: <= 2 ms per sample (the official PyTorch implementation takes ~6 ms).
// Read the CPU column on a loaded machine (wall time there mostly measures waiting for a core). It
// includes the kernel's time to fault in fresh pages, which is what separates BM_PdaRandom from
// BM_PdaRandomReusedOutput: glibc hands the freed ~0.6 MB of outputs back to the kernel after every
// sample (heap trimming), so each new sample faults ~107 pages in. Reusing a PdaResult, or raising
// glibc's thresholds (MALLOC_TRIM_THRESHOLD_=67108864 MALLOC_MMAP_THRESHOLD_=16777216 or mallopt in
// the trainer's main), makes both the same (measured 1.1 ms CPU each, getrusage, 2 vCPU at load ~9).
#include <cmath>
#include <random>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/augment/crop_augmentation.h"
#include "pose_aware_depth/core/augment/flip_augmentation.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/core/base/random_draws.h"

namespace pad = pose_aware_depth;

namespace {

// Noise RGB and a smooth depth field (a tilted plane with a step and ~2 % NaN), so the depth loop
// sees the bilinear case, the fallback and invalid pixels in realistic proportions.
pad::RgbdSample makeSample() {
  const int W = 320, H = 240;
  std::mt19937_64 rng(1);
  pad::RgbdSample s;
  s.intrinsics = pad::CameraIntrinsics::centred(W, H, 300.0);
  s.rgb.create(H, W, CV_8UC3);
  cv::randu(s.rgb, 0, 256);
  s.depth.create(H, W, CV_32FC1);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      float z = 2.0f + 0.01f * u + 0.02f * v;
      if (u > 200 && v > 100 && v < 180) z *= 0.5f;  // an object in front
      if (pad::unitDraw(rng) < 0.02) z = std::numeric_limits<float>::quiet_NaN();
      s.depth.at<float>(v, u) = z;
    }
  }
  s.pose = pad::CameraPose{85.0 * M_PI / 180.0, 2.0 * M_PI / 180.0, 1.5};
  return s;
}

void BM_PdaRandom(benchmark::State& state) {
  const pad::RgbdSample s = makeSample();
  std::mt19937_64 rng(2);
  for (auto _ : state) {
    pad::PdaResult r = pad::randomPerspectiveAugmentation(s, rng);
    benchmark::DoNotOptimize(r.sample.depth.data);
  }
}
BENCHMARK(BM_PdaRandom)->Unit(benchmark::kMillisecond);

// The same into one reused PdaResult (what a training loop should do): no fresh output pages.
void BM_PdaRandomReusedOutput(benchmark::State& state) {
  const pad::RgbdSample s = makeSample();
  std::mt19937_64 rng(2);
  pad::PdaResult r;
  for (auto _ : state) {
    pad::randomPerspectiveAugmentation(s, rng, &r);
    benchmark::DoNotOptimize(r.sample.depth.data);
  }
}
BENCHMARK(BM_PdaRandomReusedOutput)->Unit(benchmark::kMillisecond);

void BM_PdaSourceMapOnly(benchmark::State& state) {
  const pad::RgbdSample s = makeSample();
  const Eigen::Matrix3d R = pad::pdaRotation({0.07, -0.05, 0.09});
  for (auto _ : state) {
    cv::Mat m = pad::pdaSourceMap(s.intrinsics, R);
    benchmark::DoNotOptimize(m.data);
  }
}
BENCHMARK(BM_PdaSourceMapOnly)->Unit(benchmark::kMillisecond);

void BM_PdaIdentity(benchmark::State& state) {
  const pad::RgbdSample s = makeSample();
  for (auto _ : state) {
    pad::PdaResult r = pad::applyPerspectiveAugmentation(s, pad::PdaAngles{});
    benchmark::DoNotOptimize(r.sample.depth.data);
  }
}
BENCHMARK(BM_PdaIdentity)->Unit(benchmark::kMillisecond);

void BM_CdaRandom(benchmark::State& state) {
  const pad::RgbdSample s = makeSample();
  std::mt19937_64 rng(3);
  for (auto _ : state) {
    pad::CdaResult r = pad::randomCropAugmentation(s, rng);
    benchmark::DoNotOptimize(r.sample.depth.data);
  }
}
BENCHMARK(BM_CdaRandom)->Unit(benchmark::kMillisecond);

void BM_Flip(benchmark::State& state) {
  const pad::RgbdSample s = makeSample();
  for (auto _ : state) {
    pad::RgbdSample r = pad::flipHorizontally(s);
    benchmark::DoNotOptimize(r.depth.data);
  }
}
BENCHMARK(BM_Flip)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // the figure is per worker thread: no OpenCV parallel_for inside
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("opencv_threads", std::to_string(cv::getNumThreads()));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
