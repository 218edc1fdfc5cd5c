#pragma once
// Private to the inference layer: the Torch side of DistributedSession (distributed.h), the
// collectives the trainer uses. Every wait is bounded by the session's timeout; a failure (a rank
// that died, hangs, or threw) becomes an InputError naming the rank where known and the fix.
#include <string>
#include <vector>

#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>
#include <torch/csrc/distributed/c10d/Store.hpp>
#include <torch/torch.h>

#include "pose_aware_depth/inference/distributed.h"

namespace pose_aware_depth {

struct DistributedSession::Impl {
  DistributedEnv env;
  DistributedOptions options;
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroup> group;
  std::string backend = "gloo";
  bool setup_done = false;  ///< agreeOnSetup ran (later failures go to reportFailure)
  /// Seconds spent in collectives (communication time per step = comm_s / steps).
  double comm_s = 0.0;

  /// Replaces every tensor with rank 0's values (one coalesced buffer per dtype).
  void broadcastFromRank0(const std::vector<torch::Tensor>& tensors, const std::string& what);
  /// In-place sum over ranks.
  void allreduceSum(torch::Tensor& t, const std::string& what);
  /// Throws the InputError for a failed collective (names the rank(s) that reported a failure).
  [[noreturn]] void collectiveFailed(const std::string& what, const std::string& error);
};


}  // namespace pose_aware_depth
