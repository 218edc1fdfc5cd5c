// The training step and validation: the epoch's batch plan (shuffled or resampled, sharded over the
// ranks), one optimiser step on a batch, and the validation pass the model is selected by.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"
#include "trainer_internal.h"
#include "training_pipeline.h"

namespace pose_aware_depth {

using namespace trainer_internal;

namespace {

constexpr double kRadToDeg = 57.29577951308232;

}  // namespace

int Trainer::Impl::trainMode() {
  module.train();
  if (!opt.freeze_bn) return 0;
  int frozen = 0;
  for (const torch::jit::NameModule& m : module.named_modules()) {
    const auto type = m.value.type()->name();
    if (type && type->name().find("BatchNorm") != std::string::npos) {
      torch::jit::Module layer = m.value;  // a handle to the same object
      layer.train(false);
      ++frozen;
    }
  }
  return frozen;
}

std::vector<training::BatchJobs> Trainer::Impl::epochPlan(int e) const {
  using namespace training;
  const std::size_t n = data.train->size();
  std::vector<SampleJob> jobs(n);
  if (rs) {
    // RS: n draws with replacement; the same frame can appear twice, so the draw number is part of
    // each augmentation key.
    std::mt19937_64 rng(streamKey(opt.seed, kResampleStream, static_cast<std::uint64_t>(e)));
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t idx = rs->draw(rng);
      jobs[j] = {idx, streamKey(opt.seed, kSampleStream, static_cast<std::uint64_t>(e), idx, j + 1), true};
    }
  } else {
    std::mt19937_64 rng(streamKey(opt.seed, kOrderStream, static_cast<std::uint64_t>(e)));
    const std::vector<std::size_t> order = shuffledOrder(n, rng);
    for (std::size_t j = 0; j < n; ++j) {
      jobs[j] = {order[j], streamKey(opt.seed, kSampleStream, static_cast<std::uint64_t>(e), order[j], 0),
                 true};
    }
  }
  // Global batches (batch x world size frames); each rank trains on its shard (shardOfBatch).
  const std::size_t gb = static_cast<std::size_t>(globalBatch());
  std::vector<BatchJobs> batches;
  for (std::size_t i = 0; i < n; i += gb) {
    batches.emplace_back(jobs.begin() + i, jobs.begin() + std::min(n, i + gb));
  }
  return batches;
}

std::vector<training::BatchJobs> Trainer::Impl::valPlan() const {
  std::vector<training::BatchJobs> batches;
  const std::size_t n = data.val->size();
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; i += static_cast<std::size_t>(opt.batch), ++k) {
    if (static_cast<int>(k % static_cast<std::size_t>(world)) != rank) continue;  // sharded, then reduced
    training::BatchJobs b;
    for (std::size_t j = i; j < std::min(n, i + static_cast<std::size_t>(opt.batch)); ++j) b.push_back({j, 0, false});
    batches.push_back(b);
  }
  return batches;
}

ValResult Trainer::Impl::validate() {
  const int C = contract.input_channels, H = contract.input_height, W = contract.input_width;
  PlainInterpreter plain(false);
  module.eval();
  torch::NoGradGuard no_grad;
  training::BatchPipeline pipe(*data.val, valPlan(), aug, opt.task, spec, opt.workers, opt.queue_batches);
  training::Batch b;
  double waited = 0.0;
  double sum = 0.0;
  std::int64_t pixels = 0;
  double sums[3] = {0.0, 0.0, 0.0};
  std::int64_t n = 0;
  while (pipe.next(&b, &waited)) {
    torch::Tensor x = torch::from_blob(b.input.data(), {b.count, C, H, W}, kHostFloat).to(device);
    torch::Tensor y = module.forward({x}).toTensor();
    if (opt.task == TrainTask::kDepth) {
      torch::Tensor t = torch::from_blob(b.target.data(), {b.count, 1, H, W}, kHostFloat).to(device);
      torch::Tensor m = torch::from_blob(b.mask.data(), {b.count, 1, H, W}, kHostFloat).to(device);
      sum += ((y - t).abs() * m).sum(torch::kDouble).item<double>();
      pixels += b.valid_pixels;
    } else {
      torch::Tensor t = torch::from_blob(b.target.data(), {b.count, 3}, kHostFloat).to(device);
      torch::Tensor e = (y - t).abs().sum(0, false, torch::kDouble).cpu().contiguous();
      for (int k = 0; k < 3; ++k) sums[k] += e[k].item<double>();
      n += b.count;
    }
  }
  trainMode();
  if (dist) {
    double v[6] = {sum, static_cast<double>(pixels), sums[0], sums[1], sums[2], static_cast<double>(n)};
    reduceSums(v, 6, "validation");
    sum = v[0];
    pixels = static_cast<std::int64_t>(v[1]);
    for (int k = 0; k < 3; ++k) sums[k] = v[2 + k];
    n = static_cast<std::int64_t>(v[5]);
  }
  ValResult r;
  if (opt.task == TrainTask::kDepth) {
    if (pixels == 0) {
      throw InputError("validation frames have no pixel with ground truth in " + rangeText(aug.depth_range) +
                       ": nothing to select the model by (check the validation list)");
    }
    r.loss = sum / static_cast<double>(pixels);
    r.metrics = {{"l1_normalised_depth", r.loss}, {"pixels", pixels}, {"frames", data.val->size()}};
    const DepthRange& dr = aug.depth_range;
    if (dr.normalisation == DepthNormalisation::kLinear) {
      // L1 in normalised units times (max - min) / 2 is the mean absolute error in metres.
      r.metrics["mae_m"] = r.loss * 0.5 * (dr.max_m - dr.min_m);
    } else {
      // Log normalisation: the same scaling gives the mean |ln d - ln g|.
      r.metrics["mean_abs_log_error"] = r.loss * 0.5 * (std::log(dr.max_m) - std::log(dr.min_m));
    }
  } else {
    r.pitch_deg = sums[0] / n * kRadToDeg;
    r.roll_deg = sums[1] / n * kRadToDeg;
    r.height_m = sums[2] / n;
    r.loss = (sums[0] + sums[1] + sums[2]) / (3.0 * n);
    r.metrics = {{"l1", r.loss}, {"pitch_deg", r.pitch_deg}, {"roll_deg", r.roll_deg},
                 {"height_m", r.height_m}, {"frames", n}};
  }
  return r;
}

double Trainer::Impl::trainStep(training::Batch& b, bool* skipped_step) {
  const int C = contract.input_channels, H = contract.input_height, W = contract.input_width;
  *skipped_step = false;
  // Data parallel: every rank normalises its loss by the global batch's count (valid pixels, or
  // outputs), so the ranks' gradients average to the gradient of the global batch's loss, exactly what
  // one process computes on the whole global batch.
  double global_valid = static_cast<double>(b.valid_pixels), global_count = b.count;
  if (dist) {
    double v[2] = {global_valid, global_count};
    reduceSums(v, 2, "counting the step's samples");
    global_valid = v[0];
    global_count = v[1];
  }
  if (opt.task == TrainTask::kDepth && global_valid == 0) {
    // Nothing to learn from (every target outside [1, 10] m): no gradient, and no Adam step either,
    // which would still move the weights through the moments.
    *skipped_step = true;
    return std::numeric_limits<double>::quiet_NaN();
  }
  PlainInterpreter plain(false);
  if (dist) syncBuffers();
  adam->zero_grad();
  torch::Tensor loss;
  if (b.count > 0) {  // a rank's shard of a short last batch may be empty; it still joins the all-reduce
    torch::Tensor x = torch::from_blob(b.input.data(), {b.count, C, H, W}, kHostFloat).to(device);
    torch::Tensor y = module.forward({x}).toTensor();
    if (opt.task == TrainTask::kDepth) {
      torch::Tensor t = torch::from_blob(b.target.data(), {b.count, 1, H, W}, kHostFloat).to(device);
      torch::Tensor m = torch::from_blob(b.mask.data(), {b.count, 1, H, W}, kHostFloat).to(device);
      if (!y.sizes().equals(t.sizes())) {
        std::ostringstream s;
        s << "model returned " << y.sizes() << " for a " << x.sizes() << " batch; expected " << t.sizes();
        throw InputError(s.str());
      }
      loss = ((y - t).abs() * m).sum() / global_valid;
    } else {
      torch::Tensor t = torch::from_blob(b.target.data(), {b.count, 3}, kHostFloat).to(device);
      if (!y.sizes().equals(t.sizes())) {
        std::ostringstream s;
        s << "pose model returned " << y.sizes() << " for a " << x.sizes() << " batch; expected " << t.sizes();
        throw InputError(s.str());
      }
      loss = dist ? (y - t).abs().sum() / (3.0 * global_count) : (y - t).abs().mean();
    }
    // Scaled by the world size, so that averaging the ranks' gradients gives the global one.
    (dist ? loss * static_cast<double>(world) : loss).backward();
  }
  if (dist) syncGradients(&loss);
  if (!schedule.isConstant()) {
    // Step k = `step` (0-based; incremented by the caller afterwards).
    const double lr = opt.lr * schedule.factor(step);
    for (torch::optim::OptimizerParamGroup& g : adam->param_groups()) {
      static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    }
  }
  adam->step();
  const double v = loss.item<double>();
  if (!std::isfinite(v)) {
    throw InputError("training diverged at step " + std::to_string(step + 1) +
                     " (the loss is not finite); try a smaller --lr");
  }
  return v;
}

}  // namespace pose_aware_depth
