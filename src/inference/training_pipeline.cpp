#include "training_pipeline.h"

#include <chrono>

#include "pose_aware_depth/core/augment/crop_augmentation.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/augment/flip_augmentation.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/core/base/random_draws.h"

namespace pose_aware_depth {
namespace training {

std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t streamKey(std::uint64_t seed, std::uint64_t purpose, std::uint64_t a, std::uint64_t b,
                        std::uint64_t c) {
  // Chained mixing: each field changes every bit of the key, so neighbouring (epoch, index) pairs get
  // unrelated engines.
  std::uint64_t h = mix64(seed);
  h = mix64(h ^ purpose);
  h = mix64(h ^ a);
  h = mix64(h ^ b);
  return mix64(h ^ c);
}

std::vector<std::size_t> shuffledOrder(std::size_t n, std::mt19937_64& rng) {
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  for (std::size_t i = n; i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(indexDraw(rng, i));
    std::swap(order[i - 1], order[j]);
  }
  return order;
}

int inputsPerJob(const SampleJob& job, const AugmentConfig& aug) {
  return job.augment && aug.pda && !aug.pda_replace ? 2 : 1;
}

namespace {

void encodeView(const RgbdSample& view, TrainTask task, const DepthRange& range, ModelInputBuilder& builder,
                int k, Batch* out) {
  const ModelInputSpec& spec = builder.spec();
  const std::size_t in_floats = builder.floatCount();
  const CameraPose* pose = encodingUsesPose(spec.encoding) ? &view.pose : nullptr;
  if (builder.build(view.rgb, view.intrinsics, pose, out->input.data() + k * in_floats)) {
    ++out->pose_outside_room;
  }
  if (task == TrainTask::kPose) {
    float* t = out->target.data() + 3 * k;
    t[0] = static_cast<float>(view.pose.pitch);
    t[1] = static_cast<float>(view.pose.roll);
    t[2] = static_cast<float>(view.pose.height);
    return;
  }
  // Same crop and size as the input, nearest (never blends valid and invalid depth).
  const cv::Mat depth = depthToModel(view.depth, builder.geometry(), spec.width, spec.height);
  const std::size_t plane = static_cast<std::size_t>(spec.width) * spec.height;
  float* t = out->target.data() + k * plane;
  float* m = out->mask.data() + k * plane;
  for (int v = 0; v < spec.height; ++v) {
    const float* d = depth.ptr<float>(v);
    for (int u = 0; u < spec.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * spec.width + u;
      if (range.isValidTarget(d[u])) {
        t[i] = static_cast<float>(range.normalise(d[u]));
        m[i] = 1.0f;
        ++out->valid_pixels;
      } else {
        t[i] = 0.0f;
        m[i] = 0.0f;
      }
    }
  }
}

}  // namespace

void buildBatch(const SampleSource& source, const BatchJobs& jobs, const AugmentConfig& aug,
                TrainTask task, ModelInputBuilder& builder, Batch* out) {
  int count = 0;
  for (const SampleJob& j : jobs) count += inputsPerJob(j, aug);
  const ModelInputSpec& spec = builder.spec();
  const std::size_t plane = static_cast<std::size_t>(spec.width) * spec.height;
  out->count = count;
  out->valid_pixels = 0;
  out->pose_outside_room = 0;
  out->input.assign(count * builder.floatCount(), 0.0f);
  if (task == TrainTask::kPose) {
    out->target.assign(3 * static_cast<std::size_t>(count), 0.0f);
    out->mask.clear();
  } else {
    out->target.assign(count * plane, 0.0f);
    out->mask.assign(count * plane, 0.0f);
  }
  int k = 0;
  for (const SampleJob& job : jobs) {
    RgbdSample s = source.load(job.index);
    if (!job.augment) {
      encodeView(s, task, aug.depth_range, builder, k++, out);
      continue;
    }
    // Draw order per sample (fixed, so a key always gives the same views): flip (1 engine output),
    // then CDA's crop, or PDA's three angles (the replace scheme draws its coin first, and the angles
    // only when it warps). Augmentation happens at the source resolution; the builder then crops and
    // scales exactly as the predictor will.
    std::mt19937_64 rng(job.rng_key);
    s = randomFlip(s, rng, aug.flip_probability);
    if (aug.cda) s = randomCropAugmentation(s, rng).sample;
    // Photometric augmentation last, on each view's own copy (sensor noise and JPEG blocks belong to
    // the final image, not to the image PDA warps).
    auto photometric = [&](RgbdSample view, std::uint64_t view_index) {
      if (aug.photometric.enabled) {
        view.rgb = photometricAugment(view.rgb, aug.photometric,
                                      streamKey(job.rng_key, kPhotometricStream, view_index));
      }
      return view;
    };
    if (aug.pda && aug.pda_replace) {
      // The warped view's pose is the rotated one (PdaResult::sample.pose), as in the joint scheme.
      if (unitDraw(rng) < aug.pda_prob) s = randomPerspectiveAugmentation(s, rng, aug.pda_scale).sample;
      encodeView(photometric(s, 0), task, aug.depth_range, builder, k++, out);
      continue;
    }
    PdaResult warped;
    if (aug.pda) warped = randomPerspectiveAugmentation(s, rng, aug.pda_scale);
    encodeView(photometric(s, 0), task, aug.depth_range, builder, k++, out);
    if (aug.pda) {
      // Joint scheme: the warped view beside its original. Its pose (and so its CPP map) is the
      // rotated one, g' = R^T g (PdaResult::sample.pose).
      encodeView(photometric(warped.sample, 1), task, aug.depth_range, builder, k++, out);
    }
  }
}

BatchPipeline::BatchPipeline(const SampleSource& source, std::vector<BatchJobs> batches,
                             const AugmentConfig& aug, TrainTask task, const ModelInputSpec& spec,
                             int workers, int capacity)
    : source_(source), batches_(std::move(batches)), aug_(aug), task_(task), spec_(spec),
      capacity_(capacity < 1 ? 1 : capacity) {
  if (workers < 1) workers = 1;
  for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { workerLoop(); });
}

BatchPipeline::~BatchPipeline() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  space_cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void BatchPipeline::workerLoop() {
  ModelInputBuilder builder(spec_);  // one per thread: it caches the CPP encoder and is not thread safe
  for (;;) {
    std::size_t k = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      space_cv_.wait(lock, [&] {
        return stop_ || next_to_build_ >= batches_.size() ||
               next_to_build_ < handed_out_ + static_cast<std::size_t>(capacity_);
      });
      if (stop_ || next_to_build_ >= batches_.size()) return;
      k = next_to_build_++;
    }
    Batch batch;
    std::exception_ptr error;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      buildBatch(source_, batches_[k], aug_, task_, builder, &batch);
    } catch (...) {
      error = std::current_exception();
    }
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busy_s_ += dt;
      if (error) failed_[k] = error;
      else ready_[k] = std::move(batch);
    }
    ready_cv_.notify_all();
  }
}

bool BatchPipeline::next(Batch* out, double* waited_s) {
  std::unique_lock<std::mutex> lock(mutex_);
  *waited_s = 0.0;
  if (handed_out_ >= batches_.size()) return false;
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t k = handed_out_;
  ready_cv_.wait(lock, [&] { return ready_.count(k) > 0 || failed_.count(k) > 0; });
  *waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto f = failed_.find(k);
  if (f != failed_.end()) {
    std::exception_ptr e = f->second;
    stop_ = true;
    lock.unlock();
    space_cv_.notify_all();
    std::rethrow_exception(e);
  }
  auto it = ready_.find(k);
  *out = std::move(it->second);
  ready_.erase(it);
  ++handed_out_;
  lock.unlock();
  space_cv_.notify_all();
  return true;
}

double BatchPipeline::busySeconds() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return busy_s_;
}

}  // namespace training
}  // namespace pose_aware_depth
