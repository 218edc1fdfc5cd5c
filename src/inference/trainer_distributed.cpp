// The trainer's data-parallel hooks: joining the group, the gradient all-reduce, the buffer broadcast
// and the small reductions (counts, validation sums, the stop flag).
#include <cstring>
#include <string>
#include <vector>

#include "distributed_group.h"
#include "trainer_internal.h"

namespace pose_aware_depth {

using namespace trainer_internal;

// ---- data parallel (c10d; the session and collectives are in distributed.cpp) ------------------------

void Trainer::Impl::joinGroup() {
  if (!dist) return;
  // What every rank must share for the ranks to train one model: flags, data and the initial model.
  nlohmann::json f = fingerprint();
  f["world_size"] = world;
  f["epochs"] = opt.epochs;
  f["max_steps"] = opt.max_steps;
  f["resume"] = opt.resume;
  f["device_type"] = device.is_cuda() ? "cuda" : "cpu";
  f["average_gradients"] = opt.average_gradients;
  for (const char* k : {"id", "meta_digest", "frames", "train_list", "val_list"}) {
    if (data.record.is_object() && data.record.contains(k)) f[std::string("dataset_") + k] = data.record[k];
  }
  opt.distributed->agreeOnSetup(f.dump());
  opt.distributed->startGroup(device.is_cuda());
  // The same start everywhere (also after --resume): rank 0's parameters and buffers.
  dist->broadcastFromRank0(stateTensors(module), "broadcasting rank 0's weights");
}

nlohmann::json Trainer::Impl::distributedRecord() const {
  return {{"world_size", world},
          {"backend", dist ? dist->backend : std::string("none")},
          {"per_rank_batch", opt.batch},
          {"global_batch", globalBatch()}};
}

void Trainer::Impl::syncGradients(torch::Tensor* loss) {
  torch::NoGradGuard no_grad;
  const double share = loss->defined() ? loss->item<double>() : 0.0;
  if (!opt.average_gradients) {  // tests only: every rank steps on its own gradient
    if (!loss->defined()) *loss = torch::zeros({}, torch::TensorOptions().dtype(torch::kDouble));
    return;
  }
  // One coalesced buffer: every gradient, then this rank's share of the loss (summed, not averaged).
  std::vector<torch::Tensor> parts;
  for (const torch::Tensor& p : params) {
    parts.push_back(p.grad().defined() ? p.grad().reshape({-1}) : torch::zeros({p.numel()}, p.options()));
  }
  parts.push_back(torch::full({1}, share, params.front().options()));
  torch::Tensor flat = torch::cat(parts);
  dist->allreduceSum(flat, "the gradient all-reduce");
  const double global_loss = flat[flat.size(0) - 1].item<double>();
  std::int64_t off = 0;
  for (torch::Tensor& p : params) {
    const std::int64_t n = p.numel();
    torch::Tensor g = flat.slice(0, off, off + n).view(p.sizes()) / static_cast<double>(world);
    if (p.grad().defined()) {
      p.mutable_grad().copy_(g);
    } else {
      p.mutable_grad() = g.clone();
    }
    off += n;
  }
  *loss = torch::full({}, global_loss, torch::TensorOptions().dtype(torch::kDouble));
}

void Trainer::Impl::syncBuffers() {
  // As PyTorch's DDP (broadcast_buffers=True): BatchNorm normalises each rank's batch with its own
  // statistics, and the running statistics are rank 0's, broadcast before every forward.
  std::vector<torch::Tensor> buffers;
  for (const torch::Tensor& b : module.buffers()) buffers.push_back(b);
  if (!buffers.empty()) dist->broadcastFromRank0(buffers, "the buffer broadcast");
}

bool Trainer::Impl::anyRank(bool flag, const char* what) {
  double v = flag ? 1.0 : 0.0;
  reduceSums(&v, 1, what);
  return v > 0.0;
}

void Trainer::Impl::reduceSums(double* values, int n, const char* what) {
  torch::Tensor t = torch::from_blob(values, {n}, torch::TensorOptions().dtype(torch::kDouble)).to(device).clone();
  dist->allreduceSum(t, what);
  t = t.cpu().contiguous();
  std::memcpy(values, t.data_ptr<double>(), sizeof(double) * static_cast<std::size_t>(n));
}

}  // namespace pose_aware_depth
