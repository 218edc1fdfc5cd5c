#pragma once
// Flags and reporting shared by `padepth train` and `padepth train-pose` (header-only, no Torch).
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli.h"
#include "local_launcher.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/inference/model_contract.h"
#include "pose_aware_depth/inference/distributed.h"
#include "pose_aware_depth/inference/trainer.h"

namespace pose_aware_depth {
namespace train_cli {

/// The signal that asked the training to stop (SIGINT or SIGTERM), 0 while none has.
inline std::atomic<int>& interruptSignal() {
  static std::atomic<int> signo{0};
  return signo;
}

// SIGTERM as well as Ctrl-C: `timeout`, `docker stop`, systemd and job schedulers stop with SIGTERM,
// and a long training stopped that way should keep its work like one stopped at the keyboard.
inline void onStopSignal(int signo) {
  interruptSignal().store(signo);
  // A second signal kills at once (the default action).
  std::signal(signo, SIG_DFL);
}

/// Who this process is, for onRankTerminate ("rank 1 (rendezvous at 127.0.0.1:29500)").
inline std::string& rankTerminateContext() {
  static std::string context;
  return context;
}

/// std::terminate handler of a rank: names the rank and the exception that no code caught (on any
/// thread), then exits 1 instead of aborting with a core dump.
[[noreturn]] inline void onRankTerminate() {
  std::string cause = "no exception (std::terminate was called)";
  if (const std::exception_ptr e = std::current_exception()) {
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& x) {
      cause = x.what();
    } catch (...) {
      cause = "an exception of unknown type";
    }
  }
  std::fprintf(stderr, "padepth: %s stopped by an error that nothing handled: %s (a rendezvous peer that is not a "
               "padepth rank, or one that went away, resets the connection: check MASTER_ADDR / MASTER_PORT)\n",
               rankTerminateContext().c_str(), cause.c_str());
  std::fflush(stderr);
  std::_Exit(1);
}

inline void addCommonFlags(cli::ArgParser& p) {
  p.option("data", "DIR", "dataset folder (frames.csv, meta.json, rgb/, depth/; see docs/DATASET.md)", "", true)
      .option("train-list", "FILE", "training frame list, one frame id per line (also looked up inside DIR)",
              "", true)
      .option("val-list", "FILE", "validation frame list (selects the saved model; never the test set)", "",
              true)
      .option("init", "MODEL.pt", "start from this model (its contract must fit); else --arch makes one")
      .option("base", "N", "width of the first level (with --arch)", "16")
      .option("width", "PX", "model input width (with --arch)", "160")
      .option("height", "PX", "model input height (with --arch)", "120")
      .option("epochs", "N", "passes over the training list", "10")
      .option("batch", "N", "frames per optimiser step (with PDA each frame enters twice: original + warped)",
              "8")
      .option("lr", "X", "Adam learning rate (betas 0.5, 0.999, as the paper)", "1e-3")
      .option("threads", "N", "LibTorch intra-op threads (0: one per core)", "0")
      .option("workers", "N", "data pipeline threads (load, augment, encode, batch)", "2")
      .option("queue", "N", "batches the pipeline may prepare ahead of the optimiser", "4")
      .option("seed", "S", "seed of the initial weights (with --arch), shuffles and augmentations", "0")
      .option("out", "MODEL.pt", "where the best model (by validation loss) goes; checkpoint: MODEL.pt.ckpt", "",
              true)
      .flag("resume", "continue from MODEL.pt.ckpt (same flags and data; --epochs / --max-steps may grow)")
      .option("pda-scale", "RAD", "PDA rotation half range s: angles uniform in [-s, s] rad", "0.1")
      .option("pda-scheme", "joint|replace",
              "PDA's batch scheme: joint (the paper's): each frame as original + warped view (2 inputs per "
              "frame); replace: each frame once, warped with probability --pda-prob (the vanilla cost per step)",
              "joint")
      .option("pda-prob", "P", "replace scheme: probability that a frame is replaced by its warped view", "0.5")
      .option("flip-prob", "P", "probability of the random horizontal flip", "0.5")
      .flag("freeze-bn", "keep BatchNorm layers in eval mode (the parent's running statistics, never updated; "
                         "their affine weights still train): for fine-tuning with --init on small batches "
                         "(docs/ROBOT_DATA.md, fine-tune)")
      .option("max-steps", "N", "stop after N optimiser steps in all (0: no limit)", "0")
      .option("val-every", "N", "validate every N steps (0: after every epoch)", "0")
      .option("python", "EXE", "interpreter for scripts/make_models.py (with --arch)", "/usr/bin/python3")
      .option("lr-schedule", "constant|cosine|step",
              "learning-rate schedule (recorded in the contract): constant as the paper; cosine decay to "
              "lr x --lr-min-factor over --lr-steps; step: x --lr-gamma every --lr-step-every steps",
              "constant")
      .option("warmup-steps", "N", "linear warm-up from lr / N to lr over the first N steps (any schedule)", "0")
      .option("lr-steps", "N", "cosine horizon in steps (0: the planned steps, --max-steps or epochs)", "0")
      .option("lr-min-factor", "X", "cosine: final learning rate as a fraction of --lr", "0.01")
      .option("lr-step-every", "N", "step schedule: decay period in steps", "0")
      .option("lr-gamma", "X", "step schedule: decay factor per period, in (0, 1]", "0.1")
      .option("photometric", "off|all|LIST",
              "colour-only training augmentation (depth and pose stay exact): all, or a comma list of "
              "vignetting, blur, motion_blur, noise, white_balance, colour (brightness, contrast, saturation, "
              "hue), gamma, jpeg",
              "off")
      .option("device", "cpu|cuda|cuda:N",
              "where to train (cuda = cuda:LOCAL_RANK under a launcher; needs a CUDA LibTorch, see docs/DISTRIBUTED.md)", "cpu")
      .option("nproc", "N",
              "data parallel on this machine: start N ranks (global batch = N x --batch; see docs/DISTRIBUTED.md)", "1")
      .option("master-port", "PORT", "with --nproc: rendezvous port on 127.0.0.1 (0: a free one)", "0")
      .option("dist-timeout", "S",
              "data parallel: seconds to wait for the other ranks (rendezvous, each collective) before "
              "exiting with an error naming the rank",
              "300")
      .flag("test-no-grad-average",
            "tests only: skip the gradient all-reduce, each rank steps on its own shard (the ranks drift apart)")
      .flag("quiet", "no progress bar");
}

inline std::uint64_t seedOf(const cli::ArgParser& p) {
  const long long s = p.integer64("seed");
  if (s < 0) throw cli::UsageError("--seed must be >= 0");
  return static_cast<std::uint64_t>(s);
}

inline int positive(const cli::ArgParser& p, const std::string& name, int min_value) {
  const int v = p.integer(name);
  if (v < min_value) throw cli::UsageError("--" + name + " must be >= " + std::to_string(min_value));
  return v;
}

/// Fills everything but the task, mode and architecture.
inline TrainOptions commonOptions(const cli::ArgParser& p) {
  TrainOptions o;
  o.epochs = positive(p, "epochs", 1);
  o.batch = positive(p, "batch", 1);
  o.lr = p.num("lr");
  if (!(o.lr > 0)) throw cli::UsageError("--lr must be > 0");
  o.threads = positive(p, "threads", 0);
  o.workers = positive(p, "workers", 1);
  o.queue_batches = positive(p, "queue", 1);
  o.seed = seedOf(p);
  o.out = p.str("out");
  o.resume = p.on("resume");
  o.pda_scale = p.num("pda-scale");
  if (o.pda_scale < 0 || o.pda_scale > 0.7853981633974483) throw cli::UsageError("--pda-scale must be in [0, pi/4]");
  const std::string scheme = p.str("pda-scheme");
  if (scheme != "joint" && scheme != "replace") throw cli::UsageError("--pda-scheme must be joint or replace");
  o.pda_replace = scheme == "replace";
  o.pda_prob = p.num("pda-prob");
  if (!(o.pda_prob >= 0 && o.pda_prob <= 1)) throw cli::UsageError("--pda-prob must be in [0, 1]");
  if (p.isSet("pda-prob") && !o.pda_replace) throw cli::UsageError("--pda-prob is for --pda-scheme replace");
  o.freeze_bn = p.on("freeze-bn");
  o.flip_probability = p.num("flip-prob");
  if (o.flip_probability < 0 || o.flip_probability > 1) throw cli::UsageError("--flip-prob must be in [0, 1]");
  o.max_steps = p.integer64("max-steps");
  if (o.max_steps < 0) throw cli::UsageError("--max-steps must be >= 0");
  o.val_every = p.integer64("val-every");
  if (o.val_every < 0) throw cli::UsageError("--val-every must be >= 0");
  o.progress = !p.on("quiet");
  o.model.init_path = p.str("init");
  o.model.base_width = positive(p, "base", 1);
  o.model.width = positive(p, "width", 1);
  o.model.height = positive(p, "height", 1);
  o.model.python = p.str("python");
  try {
    o.lr_schedule.kind = parseLrScheduleKind(p.str("lr-schedule"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--lr-schedule: ") + e.what());
  }
  o.lr_schedule.warmup_steps = p.integer64("warmup-steps");
  o.lr_schedule.total_steps = p.integer64("lr-steps");
  o.lr_schedule.min_factor = p.num("lr-min-factor");
  o.lr_schedule.step_every = p.integer64("lr-step-every");
  o.lr_schedule.gamma = p.num("lr-gamma");
  if (o.lr_schedule.warmup_steps < 0) throw cli::UsageError("--warmup-steps must be >= 0");
  if (o.lr_schedule.total_steps < 0) throw cli::UsageError("--lr-steps must be >= 0");
  if (!(o.lr_schedule.min_factor >= 0 && o.lr_schedule.min_factor <= 1)) {
    throw cli::UsageError("--lr-min-factor must be in [0, 1]");
  }
  if (!(o.lr_schedule.gamma > 0 && o.lr_schedule.gamma <= 1)) throw cli::UsageError("--lr-gamma must be in (0, 1]");
  if (o.lr_schedule.kind == LrScheduleKind::kStep && o.lr_schedule.step_every < 1) {
    throw cli::UsageError("--lr-schedule step needs --lr-step-every N (N >= 1)");
  }
  if (o.lr_schedule.kind != LrScheduleKind::kStep && p.isSet("lr-step-every")) {
    throw cli::UsageError("--lr-step-every needs --lr-schedule step");
  }
  const std::string photometric = p.str("photometric");
  if (photometric != "off") {
    try {
      o.photometric.setOperations(photometric);
    } catch (const InputError& e) {
      throw cli::UsageError(std::string("--photometric: ") + e.what());
    }
  }
  o.device = p.str("device");
  o.average_gradients = !p.on("test-no-grad-average");
  return o;
}

/// Trains with Ctrl-C or SIGTERM as an interruption (checkpoint, exit 128 + signal: 130 / 143, as a
/// shell reports a process killed by it) and prints the summary on stdout.
inline int runTraining(const char* verb, TrainOptions o, const cli::ArgParser& p,
                       const std::vector<std::string>& args) {
  const int nproc = positive(p, "nproc", 1);
  const double dist_timeout_s = p.num("dist-timeout");
  if (!(dist_timeout_s > 0)) throw cli::UsageError("--dist-timeout must be > 0 s");
  const int master_port = p.integer("master-port");
  if (master_port < 0 || master_port > 65535) throw cli::UsageError("--master-port must be in 0..65535");
  // The outputs before anything runs: the model (and its checkpoint beside it) replaces only a model
  // file with a contract, never an input of the run.
  {
    OutputRequest out_request = modelFileOutput("--out", o.out);
    out_request.inputs = {{"--data", p.str("data")}, {"--train-list", p.str("train-list")},
                          {"--val-list", p.str("val-list")}};
    if (!o.model.init_path.empty()) out_request.inputs.emplace_back("--init", o.model.init_path);
    o.out = checkOutputPath(out_request);
    out_request.flag = "--out (its checkpoint)";
    out_request.path = o.out + ".ckpt";
    checkOutputPath(out_request);
  }
  if (nproc > 1) return launchLocalRanks(verb, args, nproc, master_port, o.threads, dist_timeout_s + 30.0);

  // Data parallel when a launcher (torchrun, srun, --nproc) set the rendezvous variables.
  stopWithLauncher();
  const DistributedEnv env = distributedEnvFromEnvironment();
  std::shared_ptr<DistributedSession> session;
  if (env.enabled()) {
    // No exception may end a rank unexplained, also one thrown on a LibTorch thread (a rendezvous
    // peer that resets its connection): the rank exits 1 naming itself and the cause.
    rankTerminateContext() = "rank " + std::to_string(env.rank) + " (rendezvous at " + env.master_addr + ":" +
                             std::to_string(env.master_port) + ")";
    std::set_terminate(onRankTerminate);
    DistributedOptions d;
    d.timeout_s = dist_timeout_s;
    session = std::make_shared<DistributedSession>(env, d);
  }
  o.distributed = session;
  const bool writer = !session || session->rank() == 0;
  auto rankError = [&](const std::exception& e) -> InputError {
    const std::string m = e.what();
    return InputError(session && m.rfind("rank ", 0) != 0 ? "rank " + std::to_string(session->rank()) + ": " + m : m);
  };
  std::unique_ptr<Trainer> trainer_ptr;
  try {
    TrainingData data = openTrainingData(p.str("data"), p.str("train-list"), p.str("val-list"));
    if (writer && data.record.value("scenes_in_both", 0) > 0) {
      std::cerr << "padepth " << verb << ": warning: " << data.record["scenes_in_both"].get<int>()
                << " scene(s) appear in both the training and the validation list; split by scene so that "
                   "validation measures generalisation\n";
    }
    trainer_ptr.reset(new Trainer(o, std::move(data)));
  } catch (const std::exception& e) {
    if (!session) throw;
    // Every rank learns why this one cannot train, and all exit before anything is written.
    session->reportSetupFailure(e.what());
    throw rankError(e);
  }
  Trainer& trainer = *trainer_ptr;
  interruptSignal().store(0);
  const auto previous_int = std::signal(SIGINT, onStopSignal);
  const auto previous_term = std::signal(SIGTERM, onStopSignal);
  const auto restore = [&] {
    std::signal(SIGINT, previous_int);
    std::signal(SIGTERM, previous_term);
  };
  TrainReport r;
  try {
    r = trainer.run([](const TrainProgress&) { return interruptSignal().load() != 0; });
  } catch (const std::exception& e) {
    restore();
    if (!session) throw;
    session->reportFailure(e.what());
    throw rankError(e);
  }
  restore();
  if (!writer) {
    // Rank 0 prints the summary; the others only their exit status.
    if (!r.interrupted) return 0;
    const int signo = interruptSignal().load();
    return 128 + (signo != 0 ? signo : SIGINT);
  }
  const double per_step = r.steps_this_run > 0 ? r.compute_s / r.steps_this_run : 0.0;
  const double train_s = r.compute_s + r.optimiser_wait_s;
  std::printf("%s: %s after %lld steps (%d epochs done) in %.1f s\n", verb,
              r.interrupted ? "interrupted" : "finished", static_cast<long long>(r.steps), r.epochs_done,
              r.wall_s);
  std::printf("  best validation loss %.6g at step %lld -> %s\n", r.best_val_loss,
              static_cast<long long>(r.best_step), r.out_path.c_str());
  if (std::isfinite(r.init_val_loss)) {
    std::printf("  parent model (--init): validation loss %.6g before fine-tuning\n", r.init_val_loss);
  }
  std::printf("  per step: %.3f s compute, %.3f s waiting for data (%.1f %% of training time); "
              "validation %.1f s; workers busy %.1f s\n",
              per_step, r.steps_this_run > 0 ? r.optimiser_wait_s / r.steps_this_run : 0.0,
              train_s > 0 ? 100.0 * r.optimiser_wait_s / train_s : 0.0, r.validation_s, r.worker_busy_s);
  std::printf("  %.2f inputs/s (%lld model inputs this run; PDA counts each frame twice)\n",
              train_s > 0 ? r.inputs_seen / train_s : 0.0, static_cast<long long>(r.inputs_seen));
  if (r.world_size > 1) {
    // inputs_seen is rank 0's: the ranks step together on equal shards.
    std::printf("  data parallel: %d ranks, global batch %d; %.4f s per step in collectives on rank 0 "
                "(%.1f %% of training time); about %.2f inputs/s over all ranks\n",
                r.world_size, o.batch * r.world_size,
                r.steps_this_run > 0 ? r.communication_s / r.steps_this_run : 0.0,
                train_s > 0 ? 100.0 * r.communication_s / train_s : 0.0,
                train_s > 0 ? r.inputs_seen * r.world_size / train_s : 0.0);
  }
  std::printf("  checkpoint %s\n", r.checkpoint_path.c_str());
  if (!r.interrupted) return 0;
  const int signo = interruptSignal().load();
  return 128 + (signo != 0 ? signo : SIGINT);
}

}  // namespace train_cli
}  // namespace pose_aware_depth
