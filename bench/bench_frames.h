#pragma once
// What the rendering benchmarks share: frames rendered by `threads` workers pulling them one at a
// time, one thread per frame, as `padepth synth` renders a dataset; 24 frames per iteration, counted
// as frames_per_s.
#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

namespace bench_frames {

/// Calls frame(k) for k = 0, 1, 2, ... (the running frame number, across iterations) on `threads`
/// workers, 24 frames per benchmark iteration.
inline void renderInWorkers(benchmark::State& state, int threads, const std::function<void(std::size_t)>& frame) {
  const std::size_t batch = 24;
  std::size_t offset = 0;
  std::int64_t frames = 0;
  for (auto _ : state) {
    std::atomic<std::size_t> next{0};
    auto work = [&]() {
      for (std::size_t i; (i = next.fetch_add(1)) < batch;) frame(offset + i);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();
    offset += batch;
    frames += static_cast<std::int64_t>(batch);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}

}  // namespace bench_frames
