#pragma once
// Data-parallel training on PyTorch's distributed engine c10d (issue 17): the rendezvous variables
// that torchrun and Slurm set, the shard of a global batch that each rank trains on, and a session
// (TCPStore + ProcessGroupGloo on CPU; ProcessGroupNCCL only in builds against a CUDA LibTorch).
//
// The protocol is PyTorch's own: rank 0 hosts a TCPStore at MASTER_ADDR:MASTER_PORT, every rank
// connects to it, the ranks agree on their setup through the store (a fingerprint of flags and data,
// or the error that stopped a rank), then build the process group that carries the collectives
// (parameter broadcast, gradient all-reduce, validation sums, the stop flag).
//
// No Torch header is included here (the tools compile without Torch's headers).
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pose_aware_depth {

/// Where a rank is and how to reach rank 0; world_size 1 = a single process (no c10d at all).
struct DistributedEnv {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;           ///< rank on this machine (selects cuda:LOCAL_RANK for --device cuda)
  std::string master_addr;      ///< host of rank 0's TCPStore
  int master_port = 0;          ///< its TCP port
  std::string source = "none";  ///< "torchrun" (RANK/WORLD_SIZE/...), "slurm" (SLURM_* fallbacks), "none"
  bool enabled() const { return world_size > 1; }
};

/// Reads RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT; SLURM_PROCID, SLURM_NTASKS and
/// SLURM_LOCALID stand in for the first three when those are unset (Slurm sets no address: the job
/// script exports MASTER_ADDR and MASTER_PORT). `get` returns nullptr for an unset variable (default:
/// std::getenv). No variables, or a world size of 1: a single process. Throws InputError naming the
/// variable and the fix for non-numbers, RANK >= WORLD_SIZE, a world size > 1 without MASTER_ADDR or
/// MASTER_PORT, a port outside 1..65535, or RANK set without WORLD_SIZE (and the reverse).
DistributedEnv distributedEnvFromEnvironment(
    const std::function<const char*(const char*)>& get = std::function<const char*(const char*)>());

/// Positions [begin, end) of a global batch of `count` positions that `rank` trains on: rank r takes
/// [r * per_rank, (r + 1) * per_rank) clipped to count, so the shards are disjoint and cover the batch;
/// in a short last batch the later ranks may get none (they still join the collectives).
struct ShardRange {
  std::size_t begin = 0, end = 0;
  std::size_t size() const { return end - begin; }
};
ShardRange shardOfBatch(std::size_t count, std::size_t per_rank, int rank, int world_size);

/// Options of a session.
struct DistributedOptions {
  double timeout_s = 300.0;  ///< c10d timeout: rendezvous and every collective (a dead or hung rank)
};

/// One rank's membership in a c10d group. Construction connects to rank 0's TCPStore (rank 0 creates
/// it and greets in it); throws InputError when the port is in use on rank 0, when rank 0 cannot be
/// reached within the timeout, or when the server at the port does not greet as padepth's rank 0
/// within min(timeout, 30 s) (another program on the port; the message names it). The process group itself is created by startGroup(), after the ranks have agreed on
/// their setup (so a rank that failed early does not leave the others waiting in Gloo's rendezvous).
class DistributedSession {
 public:
  DistributedSession(const DistributedEnv& env, const DistributedOptions& options);
  ~DistributedSession();
  DistributedSession(const DistributedSession&) = delete;
  DistributedSession& operator=(const DistributedSession&) = delete;

  const DistributedEnv& env() const;
  int rank() const { return env().rank; }
  int worldSize() const { return env().world_size; }
  double timeoutSeconds() const;
  /// "gloo" (CPU tensors), or "nccl" once a CUDA device was chosen in a CUDA build.
  std::string backend() const;

  /// Every rank publishes `value` under `key`; returns all ranks' values (index = rank). Blocks until
  /// all have published (InputError after the timeout, naming the ranks that did not).
  std::vector<std::string> allGather(const std::string& key, const std::string& value);

  /// The setup handshake: every rank publishes "ok" + its fingerprint, or the error that stopped it
  /// (reportSetupFailure). Throws InputError on every rank when any rank failed (naming it and its
  /// message) or when fingerprints differ (naming both ranks and both values).
  void agreeOnSetup(const std::string& fingerprint_json);
  /// Called on a rank whose setup threw, before it exits, so the others stop at once.
  void reportSetupFailure(const std::string& message) noexcept;

  /// Publishes why this rank stops (during training), so the others name it in their error.
  void reportFailure(const std::string& message) noexcept;

  /// Creates the process group (Gloo; `cuda` true selects NCCL in a CUDA build). Idempotent.
  void startGroup(bool cuda);

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace pose_aware_depth
