// Rendering speed of furnished rooms (issue 30 target: 320x240, 2 threads, >= 20 frames/s on a
// furnished room, rendering only; the catalogues loaded once, <= 30 s). Poses: a `uniform` pool drawn
// in the rooms, as `padepth synth --scenes furniture --preset uniform` renders them. The rooms'
// scenes are prepared before timing (their model BVHs built), as a synth worker has them after its
// first frame of a room. Figures go to docs/PERFORMANCE.md.
//
//   <build>/bench/bench_furnished_render --benchmark_min_time=2
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "bench_frames.h"

#include "pose_aware_depth/core/furniture/furnished_scenes.h"
#include "pose_aware_depth/core/synth/pose_presets.h"

namespace pad = pose_aware_depth;

namespace {

struct Fixture {
  std::shared_ptr<const pad::FurnishedScenes> scenes;
  std::vector<pad::PoseSample> rows;
  std::vector<std::shared_ptr<const pad::FurnishedRoomScene>> rooms;  // by scene id
  pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(320, 240, 300.0);
  Fixture() {
    scenes = pad::FurnishedScenes::open({});
    const std::uint64_t seed = 42;
    rows = pad::generatePosePoolIn(pad::posePreset("uniform"), 240, seed,
                                 [this](int s) { return scenes->room(42, s).proxy; }, 2);
    int max_scene = 0;
    for (const auto& r : rows) max_scene = std::max(max_scene, r.scene_id);
    for (int s = 0; s <= max_scene; ++s) rooms.push_back(scenes->prepare(scenes->room(seed, s)));
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

/// Frames rendered by `threads` workers pulling rows, one thread per frame (as padepth synth does).
void renderFrames(benchmark::State& state, const pad::FurnishedRenderOptions& fo) {
  const Fixture& fx = fixture();
  bench_frames::renderInWorkers(state, static_cast<int>(state.range(0)), [&](std::size_t k) {
    const pad::PoseSample& row = fx.rows[k % fx.rows.size()];
    pad::RenderOptions opt;
    opt.frame_id = static_cast<std::uint64_t>(row.id);
    const pad::RenderedFrame f = fx.scenes->render(*fx.rooms[row.scene_id], fx.k, row.worldFromCamera(), opt, fo);
    benchmark::DoNotOptimize(f.depth.data);
  });
}

void BM_FurnishedRenderOnly(benchmark::State& state) { renderFrames(state, {}); }
/// Without shadow and ambient-occlusion rays: the primary rays and shading alone.
void BM_FurnishedPrimaryOnly(benchmark::State& state) {
  pad::FurnishedRenderOptions fo;
  fo.ambient_occlusion_rays = 0;
  fo.shadows = false;
  renderFrames(state, fo);
}

/// Composing a room and preparing its Embree scene (the models' BVHs already built).
void BM_FurnishedRoomPrepare(benchmark::State& state) {
  const Fixture& fx = fixture();
  int id = 0;
  for (auto _ : state) {
    const auto room = fx.scenes->prepare(fx.scenes->room(42, id++ % static_cast<int>(fx.rooms.size())));
    benchmark::DoNotOptimize(room.get());
  }
}

}  // namespace

BENCHMARK(BM_FurnishedRenderOnly)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FurnishedPrimaryOnly)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FurnishedRoomPrepare)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
