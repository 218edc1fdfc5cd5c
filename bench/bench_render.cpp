// Rendering speed of the procedural scenes (issue 3 targets, 2 threads, 320x240: >= 100 frames/s
// rendering only, >= 50 frames/s with the PNGs written). Poses: an `interiornet` pool, so the views
// are the ones the datasets contain. Figures go to docs/PERFORMANCE.md.
//
//   <build>/bench/bench_render --benchmark_min_time=2
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_frames.h"

#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;

namespace {

struct Fixture {
  std::vector<pad::PoseSample> rows;
  std::vector<pad::Scene> scenes;  // indexed by scene id
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  bool ambient_occlusion = false;
  explicit Fixture(int realism) : ambient_occlusion(realism != 0) {
    pad::SceneParams params;
    params.realism = realism;
    rows = pad::generatePosePool(pad::posePreset("interiornet"), 240, 42, params, 1);
    int max_scene = 0;
    for (const auto& r : rows) max_scene = std::max(max_scene, r.scene_id);
    for (int s = 0; s <= max_scene; ++s) scenes.push_back(pad::makeScene(42, s, params));
  }
};

const Fixture& fixture(bool realism = false) {
  static const Fixture plain(0);
  static const Fixture real(pad::kRealismAllScene);  // `padepth synth --realism all`
  return realism ? real : plain;
}

/// Frames rendered by `threads` workers pulling rows (as padepth synth does), optionally writing PNGs.
void renderFrames(benchmark::State& state, bool write, bool realism = false) {
  const Fixture& fx = fixture(realism);
  const int threads = static_cast<int>(state.range(0));
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("padepth_bench_render_" + std::to_string(::getpid()))).string();
  if (write) pad::createDatasetFolder(dir, true);
  bench_frames::renderInWorkers(state, threads, [&](std::size_t k) {
    const pad::PoseSample& row = fx.rows[k % fx.rows.size()];
    pad::RenderOptions opt;
    opt.frame_id = static_cast<std::uint64_t>(row.id);
    opt.ambient_occlusion = fx.ambient_occlusion;
    const pad::RenderedFrame f = pad::renderFrame(fx.scenes[row.scene_id], fx.k, row.worldFromCamera(), opt);
    if (write) pad::writeFrameImages(dir, row.id, f.rgb, f.depth, 1);
    benchmark::DoNotOptimize(f.depth.data);
  });
  if (write) std::filesystem::remove_all(dir);
}

void BM_RenderOnly(benchmark::State& state) { renderFrames(state, false); }
void BM_RenderAndWritePng(benchmark::State& state) { renderFrames(state, true); }
/// Render only with every realism option on (materials, clutter, thin, exposure, ambient occlusion).
void BM_RenderOnlyRealism(benchmark::State& state) { renderFrames(state, false, true); }

/// One frame split over row bands inside renderFrame (latency of a single frame).
void BM_RenderOneFrameRowThreads(benchmark::State& state) {
  const Fixture& fx = fixture();
  pad::RenderOptions opt;
  opt.threads = static_cast<int>(state.range(0));
  std::size_t i = 0;
  for (auto _ : state) {
    const pad::PoseSample& row = fx.rows[i++ % fx.rows.size()];
    const pad::RenderedFrame f = pad::renderFrame(fx.scenes[row.scene_id], fx.k, row.worldFromCamera(), opt);
    benchmark::DoNotOptimize(f.rgb.data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_MakeScene(benchmark::State& state) {
  int id = 0;
  for (auto _ : state) {
    const pad::Scene s = pad::makeScene(7, id++ % 1000);
    benchmark::DoNotOptimize(s.boxes.data());
  }
}

}  // namespace

BENCHMARK(BM_RenderOnly)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderOnlyRealism)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderAndWritePng)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderOneFrameRowThreads)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MakeScene)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
