// c10d for data-parallel training (distributed.h): rendezvous variables, TCPStore, the setup
// handshake, ProcessGroupGloo (NCCL in CUDA builds only), and the collectives of distributed_group.h.
#include "distributed_group.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include <nlohmann/json.hpp>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/cuda.h>
#ifdef PADEPTH_WITH_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include "pose_aware_depth/core/base/error.h"
#include "torch_model_io.h"

namespace pose_aware_depth {

namespace {
using Clock = std::chrono::steady_clock;

std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

bool parseInt(const char* text, long long* out) {
  if (!text || !*text) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text, &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *out = v;
  return true;
}

std::chrono::milliseconds toMs(double s) {
  return std::chrono::milliseconds(static_cast<long long>(s * 1000.0));
}

std::string keyOf(const std::string& key, int rank) { return "padepth/" + key + "/" + std::to_string(rank); }

std::vector<std::uint8_t> bytes(const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); }

/// Rank 0's greeting in its own store: the other ranks check that they reached a padepth rendezvous.
constexpr const char* kPeerKey = "padepth/peer";
constexpr const char* kPeerGreeting = "pose_aware_depth rendezvous 1";
/// How long a rank that reached the port waits for the greeting (rank 0 sets it right after it opened
/// the store; a stranger's server never does).
constexpr double kPeerCheckSeconds = 30.0;

}  // namespace

// ---- environment --------------------------------------------------------------------------------------

DistributedEnv distributedEnvFromEnvironment(const std::function<const char*(const char*)>& get_in) {
  const std::function<const char*(const char*)> get =
      get_in ? get_in : std::function<const char*(const char*)>([](const char* n) { return std::getenv(n); });
  DistributedEnv env;
  const char* rank_name = "RANK";
  const char* size_name = "WORLD_SIZE";
  const char* local_name = "LOCAL_RANK";
  const bool has_rank = get("RANK") != nullptr, has_size = get("WORLD_SIZE") != nullptr;
  if (has_rank != has_size) {
    throw InputError(std::string(has_rank ? "RANK is set but WORLD_SIZE is not"
                                          : "WORLD_SIZE is set but RANK is not") +
                     ": set RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR and MASTER_PORT together (as torchrun "
                     "does), or none of them for a single process");
  }
  if (!has_rank) {
    if (get("SLURM_PROCID") == nullptr || get("SLURM_NTASKS") == nullptr) return env;
    rank_name = "SLURM_PROCID";
    size_name = "SLURM_NTASKS";
    local_name = "SLURM_LOCALID";
    env.source = "slurm";
  } else {
    env.source = "torchrun";
  }
  auto integer = [&](const char* name, long long lo, long long hi, long long dflt) {
    const char* v = get(name);
    if (v == nullptr) return dflt;
    long long x = 0;
    if (!parseInt(v, &x) || x < lo || x > hi) {
      throw InputError(std::string(name) + "='" + v + "' is not an integer in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]: fix the launcher's environment");
    }
    return x;
  };
  env.world_size = static_cast<int>(integer(size_name, 1, 1 << 20, 1));
  env.rank = static_cast<int>(integer(rank_name, 0, 1 << 20, 0));
  env.local_rank = static_cast<int>(integer(local_name, 0, 1 << 20, 0));
  if (env.rank >= env.world_size) {
    throw InputError(std::string(rank_name) + "=" + std::to_string(env.rank) + " is not below " + size_name + "=" +
                     std::to_string(env.world_size) + ": ranks are 0 .. WORLD_SIZE - 1 (fix the launcher's "
                     "environment)");
  }
  if (env.world_size == 1) return env;
  const char* addr = get("MASTER_ADDR");
  if (addr == nullptr || !*addr) {
    throw InputError(std::string(size_name) + "=" + std::to_string(env.world_size) +
                     " but MASTER_ADDR is not set: export MASTER_ADDR (the host of rank 0) and MASTER_PORT "
                     "(a free TCP port there) on every rank" +
                     (env.source == "slurm" ? " (Slurm sets neither; see the srun example in docs/DISTRIBUTED.md)" : ""));
  }
  if (get("MASTER_PORT") == nullptr) {
    throw InputError(std::string(size_name) + "=" + std::to_string(env.world_size) +
                     " but MASTER_PORT is not set: export MASTER_PORT (a free TCP port on MASTER_ADDR) on "
                     "every rank");
  }
  env.master_addr = addr;
  env.master_port = static_cast<int>(integer("MASTER_PORT", 1, 65535, 0));
  return env;
}

ShardRange shardOfBatch(std::size_t count, std::size_t per_rank, int rank, int world_size) {
  (void)world_size;
  ShardRange r;
  r.begin = std::min(count, per_rank * static_cast<std::size_t>(rank));
  r.end = std::min(count, r.begin + per_rank);
  return r;
}

// ---- session --------------------------------------------------------------------------------------------

DistributedSession::DistributedSession(const DistributedEnv& env, const DistributedOptions& options)
    : impl_(new Impl) {
  Impl& s = *impl_;
  s.env = env;
  s.options = options;
  if (!(options.timeout_s > 0)) throw InputError("distributed timeout must be > 0 s");
  c10d::TCPStoreOptions o;
  o.port = static_cast<std::uint16_t>(env.master_port);
  o.isServer = env.rank == 0;
  o.numWorkers = static_cast<std::size_t>(env.world_size);
  o.waitWorkers = false;  // the setup handshake waits instead (and carries errors)
  o.timeout = toMs(options.timeout_s);
  const std::string where = env.master_addr + ":" + std::to_string(env.master_port);
  try {
    s.store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, o);
  } catch (const std::exception& e) {
    if (env.rank == 0) {
      throw InputError("rank 0: cannot open the rendezvous store on port " + std::to_string(env.master_port) +
                       " (" + firstLine(e.what()) + "): the port is in use or not allowed; choose a free "
                       "MASTER_PORT for every rank (padepth train --nproc picks one itself)");
    }
    throw InputError("rank " + std::to_string(env.rank) + ": cannot reach rank 0's rendezvous store at " + where +
                     " within " + std::to_string(options.timeout_s) + " s (" + firstLine(e.what()) +
                     "): check MASTER_ADDR / MASTER_PORT and that rank 0 started (see its log)");
  }
  // Whoever listens at MASTER_ADDR:MASTER_PORT must be padepth's rank 0: it greets first thing, and
  // the others wait a bounded time for the greeting (a stranger's server never sends it).
  try {
    if (env.rank == 0) {
      s.store->set(kPeerKey, bytes(kPeerGreeting));
      return;
    }
    const double wait_s = std::min(options.timeout_s, kPeerCheckSeconds);
    std::string got;
    try {
      s.store->wait({kPeerKey}, toMs(wait_s));
      const std::vector<std::uint8_t> v = s.store->get(kPeerKey);
      got.assign(v.begin(), v.end());
    } catch (const std::exception& e) {
      throw InputError("rank " + std::to_string(env.rank) + ": the server at " + where + " did not answer as " +
                       "padepth's rank 0 within " + std::to_string(wait_s) + " s (" + firstLine(e.what()) +
                       "): another program may be listening on port " + std::to_string(env.master_port) +
                       "; choose a free MASTER_PORT for every rank (padepth train --nproc: --master-port 0 picks one)");
    }
    if (got != kPeerGreeting) {
      throw InputError("rank " + std::to_string(env.rank) + ": the rendezvous at " + where + " is not padepth's (it "
                       "holds '" + firstLine(got).substr(0, 60) + "'): another program uses port " +
                       std::to_string(env.master_port) + "; choose a free MASTER_PORT for every rank");
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError("rank " + std::to_string(env.rank) + ": the rendezvous at " + where + " failed (" +
                     firstLine(e.what()) + "): is another program listening on port " +
                     std::to_string(env.master_port) + "? choose a free MASTER_PORT for every rank");
  }
}

DistributedSession::~DistributedSession() = default;

const DistributedEnv& DistributedSession::env() const { return impl_->env; }
double DistributedSession::timeoutSeconds() const { return impl_->options.timeout_s; }
std::string DistributedSession::backend() const { return impl_->backend; }

std::vector<std::string> DistributedSession::allGather(const std::string& key, const std::string& value) {
  Impl& s = *impl_;
  const int n = s.env.world_size;
  std::vector<std::string> out(n);
  const auto t0 = Clock::now();
  try {
    s.store->set(keyOf(key, s.env.rank), bytes(value));
    for (int r = 0; r < n; ++r) {
      const std::string k = keyOf(key, r);
      try {
        s.store->wait({k}, toMs(s.options.timeout_s));
      } catch (const std::exception& e) {
        throw InputError("rank " + std::to_string(s.env.rank) + ": rank " + std::to_string(r) +
                         " did not reach the rendezvous ('" + key + "') within " +
                         std::to_string(s.options.timeout_s) + " s (" + firstLine(e.what()) +
                         "): it died, hangs or was never started; see its log (--dist-timeout sets the wait)");
      }
      const std::vector<std::uint8_t> v = s.store->get(k);
      out[r] = std::string(v.begin(), v.end());
    }
    // Rank 0 hosts the store: it stays until every rank has read, so none loses the values.
    const std::string read_key = "padepth/" + key + "/read";
    s.store->add(read_key, 1);
    if (s.env.rank == 0) {
      while (s.store->add(read_key, 0) < n) {
        if (std::chrono::duration<double>(Clock::now() - t0).count() > s.options.timeout_s) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError("rank " + std::to_string(s.env.rank) + ": lost the rendezvous store at " + s.env.master_addr +
                     ":" + std::to_string(s.env.master_port) + " during '" + key + "' (" + firstLine(e.what()) +
                     "): rank 0 stopped; see its log");
  }
  return out;
}

void DistributedSession::agreeOnSetup(const std::string& fingerprint_json) {
  const std::vector<std::string> all = allGather("setup", "ok\n" + fingerprint_json);
  impl_->setup_done = true;
  std::string failures;
  for (std::size_t r = 0; r < all.size(); ++r) {
    if (all[r].rfind("error\n", 0) == 0) {
      failures += (failures.empty() ? "" : "; ") + std::string("rank ") + std::to_string(r) + ": " + all[r].substr(6);
    }
  }
  if (!failures.empty()) {
    throw InputError("rank " + std::to_string(rank()) + ": not training, another rank could not start (" + failures +
                     ")");
  }
  const nlohmann::json mine = nlohmann::json::parse(all[0].substr(3));
  for (std::size_t r = 1; r < all.size(); ++r) {
    const nlohmann::json theirs = nlohmann::json::parse(all[r].substr(3));
    std::string diffs;
    for (auto it = mine.begin(); it != mine.end(); ++it) {
      const nlohmann::json other = theirs.contains(it.key()) ? theirs[it.key()] : nlohmann::json(nullptr);
      if (other != it.value()) {
        diffs += (diffs.empty() ? "" : "; ") + it.key() + ": rank 0 has " + it.value().dump() + ", rank " +
                 std::to_string(r) + " has " + other.dump();
      }
    }
    if (!diffs.empty()) {
      throw InputError("ranks were started with different flags or data (" + diffs +
                       "): start every rank with the same command line and the same dataset");
    }
  }
}

void DistributedSession::reportSetupFailure(const std::string& message) noexcept {
  if (impl_->setup_done) {
    reportFailure(message);
    return;
  }
  try {
    allGather("setup", "error\n" + message);
  } catch (...) {
    // The rank exits with its own error either way.
  }
}

void DistributedSession::reportFailure(const std::string& message) noexcept {
  try {
    impl_->store->set("padepth/failed/" + std::to_string(rank()), bytes(message));
  } catch (...) {
    // Rank 0 (the store) may be gone already.
  }
}

void DistributedSession::startGroup(bool cuda) {
  Impl& s = *impl_;
  if (s.group) return;
  auto prefix = c10::make_intrusive<c10d::PrefixStore>("padepth_pg", s.store);
  try {
    if (cuda) {
#ifdef PADEPTH_WITH_NCCL
      auto o = c10d::ProcessGroupNCCL::Options::create();
      o->timeout = toMs(s.options.timeout_s);
      s.group = c10::make_intrusive<c10d::ProcessGroupNCCL>(prefix, s.env.rank, s.env.world_size, o);
      s.backend = "nccl";
      return;
#else
      throw InputError("NCCL is not compiled in (this LibTorch has no CUDA)");
#endif
    }
    auto o = c10d::ProcessGroupGloo::Options::create(toMs(s.options.timeout_s));
    // The same choice as PyTorch: GLOO_SOCKET_IFNAME names the interface; on loopback rendezvous
    // the loopback address; otherwise this host's name.
    if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME")) {
      o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    } else if (s.env.master_addr == "127.0.0.1" || s.env.master_addr == "localhost") {
      o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    } else {
      o->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    }
    o->threads = 1;
    s.group = c10::make_intrusive<c10d::ProcessGroupGloo>(prefix, s.env.rank, s.env.world_size, o);
    s.backend = "gloo";
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError("rank " + std::to_string(s.env.rank) + ": creating the " + (cuda ? "NCCL" : "Gloo") +
                     " process group failed (" + firstLine(e.what()) +
                     "): a rank died during the rendezvous, or the hosts cannot reach each other (set "
                     "GLOO_SOCKET_IFNAME to the interface they share)");
  }
}

// ---- collectives ------------------------------------------------------------------------------------

void DistributedSession::Impl::collectiveFailed(const std::string& what, const std::string& error) {
  std::string who;
  try {
    for (int r = 0; r < env.world_size; ++r) {
      if (r == env.rank) continue;
      const std::string k = "padepth/failed/" + std::to_string(r);
      if (store->check({k})) {
        const std::vector<std::uint8_t> v = store->get(k);
        who += (who.empty() ? "" : "; ") + std::string("rank ") + std::to_string(r) + " failed: " +
               std::string(v.begin(), v.end());
      }
    }
  } catch (...) {
    who = "rank 0 is gone (its rendezvous store does not answer)";
  }
  if (who.empty()) {
    who = env.world_size == 2 ? "rank " + std::to_string(1 - env.rank) + " died or hangs"
                              : "a rank died or hangs (none reported an error)";
  }
  throw InputError("rank " + std::to_string(env.rank) + ": " + what + " failed: " + who + " (" + firstLine(error) +
                   "); all ranks stop: see the failed rank's log, then rerun (--resume continues from the last "
                   "checkpoint); --dist-timeout " + std::to_string(options.timeout_s) + " s bounds the wait for a "
                   "hung rank");
}

void DistributedSession::Impl::broadcastFromRank0(const std::vector<torch::Tensor>& tensors, const std::string& what) {
  if (tensors.empty()) return;
  const auto t0 = Clock::now();
  torch::NoGradGuard no_grad;
  // One coalesced buffer per dtype (parameters are float, BatchNorm's batch counter is int64).
  std::vector<torch::ScalarType> types;
  for (const torch::Tensor& t : tensors) {
    if (std::find(types.begin(), types.end(), t.scalar_type()) == types.end()) types.push_back(t.scalar_type());
  }
  for (const torch::ScalarType type : types) {
    std::vector<torch::Tensor> parts;
    std::vector<torch::Tensor> dst;
    for (const torch::Tensor& t : tensors) {
      if (t.scalar_type() != type) continue;
      parts.push_back(t.detach().reshape({-1}));
      dst.push_back(t);
    }
    std::vector<torch::Tensor> flat = {torch::cat(parts)};
    try {
      c10d::BroadcastOptions o;
      o.rootRank = 0;
      group->broadcast(flat, o)->wait();
    } catch (const std::exception& e) {
      collectiveFailed(what, e.what());
    }
    std::int64_t off = 0;
    for (torch::Tensor& t : dst) {
      const std::int64_t n = t.numel();
      t.detach().copy_(flat[0].slice(0, off, off + n).view(t.sizes()));
      off += n;
    }
  }
  comm_s += std::chrono::duration<double>(Clock::now() - t0).count();
}

void DistributedSession::Impl::allreduceSum(torch::Tensor& t, const std::string& what) {
  const auto t0 = Clock::now();
  std::vector<torch::Tensor> v = {t};
  try {
    group->allreduce(v)->wait();
  } catch (const std::exception& e) {
    collectiveFailed(what, e.what());
  }
  comm_s += std::chrono::duration<double>(Clock::now() - t0).count();
}

// ---- device -----------------------------------------------------------------------------------------

torch::Device parseTorchDevice(const std::string& name, int local_rank) {
  if (name == "cpu") return torch::Device(torch::kCPU);
  int index = -1;
  if (name == "cuda") {
    index = local_rank;
  } else if (name.rfind("cuda:", 0) == 0) {
    long long v = 0;
    if (!parseInt(name.c_str() + 5, &v) || v < 0 || v > 1024) {
      throw InputError("--device '" + name + "': give cpu, cuda or cuda:N (N = GPU index)");
    }
    index = static_cast<int>(v);
  } else {
    throw InputError("--device '" + name + "': give cpu, cuda or cuda:N (N = GPU index)");
  }
  if (!torch::cuda::is_available()) {
    throw InputError("--device " + name + ": this build's LibTorch has no CUDA (or no GPU is visible); build "
                     "against a CUDA LibTorch with cmake -DTorch_DIR=<libtorch>/share/cmake/Torch (docs/DISTRIBUTED.md, "
                     "\"GPUs and clusters\"), or use --device cpu");
  }
  const int count = static_cast<int>(torch::cuda::device_count());
  if (index >= count) {
    throw InputError("--device " + name + ": GPU " + std::to_string(index) + " does not exist (" +
                     std::to_string(count) + " visible)");
  }
  return torch::Device(torch::kCUDA, static_cast<torch::DeviceIndex>(index));
}

}  // namespace pose_aware_depth
