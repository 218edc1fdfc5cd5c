// The nodelet's threading shape under ThreadSanitizer (scripts/run_tests.sh --sanitize=thread), with
// a stand-in predictor instead of LibTorch (not instrumented, so TSan would report its internals):
// several callback threads put frames into a LatestSlot, one worker takes and "predicts" them and
// publishes counters that a diagnostics thread reads, and shutdown (close, then join) ends the worker
// from any state. TSan fails the run on any data race or lock-order inversion; the assertions check
// that every frame is accounted for.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pose_aware_depth/ros/latest_slot.h"

namespace pose_aware_depth {
namespace {

struct Frame {
  std::uint64_t seq = 0;
  std::shared_ptr<std::vector<float>> pixels;  // shared with the producer, as a ROS message is
};

// Stand-in for DepthPredictor: deterministic work on the frame's pixels, with its own state.
class StandInPredictor {
 public:
  float predict(const Frame& f) {
    float sum = 0.0f;
    for (float v : *f.pixels) sum += v * 0.5f;
    ++calls_;
    return sum;
  }
  std::uint64_t calls() const { return calls_; }

 private:
  std::uint64_t calls_ = 0;  // touched by the worker thread only
};

// The worker: takes with a timeout (so shutdown is always noticed), runs the predictor outside any
// lock, then publishes its counters under the statistics mutex.
class Worker {
 public:
  explicit Worker(LatestSlot<Frame>* slot) : slot_(slot), thread_([this] { loop(); }) {}
  ~Worker() { stop(); }
  void stop() {
    stop_.store(true);
    slot_->close();
    if (thread_.joinable()) thread_.join();
  }
  std::uint64_t processed() const {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    return processed_;
  }
  std::uint64_t lastSeq() const {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    return last_seq_;
  }

 private:
  void loop() {
    Frame f;
    while (!stop_.load()) {
      if (!slot_->take(&f, std::chrono::milliseconds(5))) continue;
      const float y = predictor_.predict(f);
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++processed_;
      last_seq_ = f.seq;
      last_output_ = y;
    }
  }
  LatestSlot<Frame>* slot_;
  StandInPredictor predictor_;
  mutable std::mutex stats_mutex_;
  std::uint64_t processed_ = 0;
  std::uint64_t last_seq_ = 0;
  float last_output_ = 0.0f;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts after the members above exist
};

TEST(WorkerHandoff, CallbacksWorkerAndDiagnosticsShareOnlyThroughTheSlotAndLocks) {
  LatestSlot<Frame> slot;
  Worker worker(&slot);
  std::atomic<std::uint64_t> seq{0};
  std::atomic<bool> diagnostics_on{true};
  std::uint64_t diagnostics_reads = 0;
  std::thread diagnostics([&] {
    while (diagnostics_on.load()) {
      const std::uint64_t processed = worker.processed();  // before the counters: taken only grows
      const auto c = slot.counters();
      EXPECT_LE(c.taken + c.dropped, c.put);
      EXPECT_LE(processed, c.taken);
      ++diagnostics_reads;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  constexpr int kProducers = 3;
  constexpr int kFramesEach = 300;
  std::vector<std::thread> producers;
  for (int p = 0; p < kProducers; ++p) {
    producers.emplace_back([&] {
      auto pixels = std::make_shared<std::vector<float>>(64, 1.0f);
      for (int i = 0; i < kFramesEach; ++i) slot.put(Frame{++seq, pixels});
    });
  }
  for (std::thread& t : producers) t.join();
  // Let the worker drain the last frame, then shut down with the diagnostics thread still reading.
  for (int i = 0; i < 2000 && slot.size() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  worker.stop();
  diagnostics_on.store(false);
  diagnostics.join();
  const auto c = slot.counters();
  EXPECT_EQ(c.put, static_cast<std::uint64_t>(kProducers * kFramesEach));
  // Every frame is either taken by the worker or replaced (dropped) before it could be; at most one
  // is left in the slot.
  EXPECT_EQ(c.taken + c.dropped + static_cast<std::uint64_t>(slot.size()), c.put);
  EXPECT_EQ(worker.processed(), c.taken);
  EXPECT_GE(worker.processed(), 1u);
  EXPECT_LE(c.max_held, 1u);
  EXPECT_GT(diagnostics_reads, 0u);
}

TEST(WorkerHandoff, ShutdownWhileIdleOrBusyEndsTheWorker) {
  for (int round = 0; round < 20; ++round) {
    LatestSlot<Frame> slot;
    Worker worker(&slot);
    if (round % 2) slot.put(Frame{1, std::make_shared<std::vector<float>>(1024, 2.0f)});
    worker.stop();  // joins: would hang (and time out) if the worker missed the shutdown
    EXPECT_TRUE(slot.closed());
    EXPECT_FALSE(slot.put(Frame{2, nullptr}));  // ignored after close
  }
}

}  // namespace
}  // namespace pose_aware_depth
