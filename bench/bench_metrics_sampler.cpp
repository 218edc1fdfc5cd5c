// Throughput of the depth metrics accumulator and the subset sampler (not run by the tests).
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "pose_aware_depth/core/evaluation/depth_metrics.h"
#include "pose_aware_depth/core/training/subset_sampler.h"

namespace pad = pose_aware_depth;

namespace {

// A 640x480 frame: ground truth 0.5..12 m with ~5 % NaN, prediction within -40 %..+50 %.
void makeFrame(cv::Mat* pred, cv::Mat* gt) {
  std::mt19937_64 rng(1);
  auto unit = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  gt->create(480, 640, CV_32FC1);
  pred->create(480, 640, CV_32FC1);
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const double g = 0.5 + 11.5 * unit();
      gt->at<float>(v, u) = unit() < 0.05 ? NAN : static_cast<float>(g);
      pred->at<float>(v, u) = static_cast<float>(g * (0.6 + 0.9 * unit()));
    }
  }
}

void BM_MetricsAddFrame640x480(benchmark::State& state) {
  cv::Mat pred, gt;
  makeFrame(&pred, &gt);
  pad::DepthMetricsAccumulator acc;
  const pad::CameraPose pose{1.6, 0.05, 1.5};
  for (auto _ : state) acc.addFrame(pred, gt, pose);
  benchmark::DoNotOptimize(acc.result());
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}
BENCHMARK(BM_MetricsAddFrame640x480)->Unit(benchmark::kMillisecond);

std::vector<pad::PoseSample> pool(int n) {
  std::mt19937_64 rng(2);
  auto unit = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<pad::PoseSample> rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    rows[i].id = i;
    rows[i].scene_id = i % 100;
    rows[i].pitch = 1.0 + 1.1 * unit();
    rows[i].roll = -0.3 + 0.6 * unit();
    rows[i].position.z() = 0.8 + 1.2 * unit();
  }
  return rows;
}

void BM_SubsetUniform100kPool10k(benchmark::State& state) {
  const auto rows = pool(100000);
  std::uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(pad::sampleSubset(rows, pad::SubsetKind::kUniform, 10000, ++seed));
}
BENCHMARK(BM_SubsetUniform100kPool10k)->Unit(benchmark::kMillisecond);

void BM_SubsetNatural100kPool10k(benchmark::State& state) {
  const auto rows = pool(100000);
  std::uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(pad::sampleSubset(rows, pad::SubsetKind::kNatural, 10000, ++seed));
}
BENCHMARK(BM_SubsetNatural100kPool10k)->Unit(benchmark::kMillisecond);

}  // namespace
BENCHMARK_MAIN();
