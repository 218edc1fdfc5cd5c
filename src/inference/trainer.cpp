// The trainer's construction, its forward pass and the run loop with its progress line (the other
// concerns of the trainer are in trainer_*.cpp, see trainer_internal.h; the data pipeline and data
// sources live in training_pipeline.cpp and training_data.cpp, which compile without Torch).
#include "pose_aware_depth/inference/trainer.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <sstream>

#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/training/resampling_weights.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "distributed_group.h"
#include "pose_aware_depth/inference/distributed.h"
#include "torch_model_io.h"
#include "trainer_internal.h"
#include "training_pipeline.h"

namespace pose_aware_depth {

using namespace trainer_internal;

namespace {

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

namespace trainer_internal {

std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

/// "[0.25, 10] m".
std::string rangeText(const DepthRange& r) {
  std::ostringstream s;
  s << "[" << r.min_m << ", " << r.max_m << "] m";
  return s.str();
}

}  // namespace trainer_internal

namespace {

std::string formatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof(buf), "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof(buf), "%ld:%02ld", t / 60, t % 60);
  return buf;
}

/// One line on stderr, redrawn in place on a terminal; elsewhere (logs) a line every 10 s.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), tty_(isatty(2) == 1) {}
  void update(const std::string& text, bool force = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.2 : 10.0)) return;
    last_ = now;
    if (tty_) {
      std::string line = "\r" + text;
      if (text.size() < width_) line += std::string(width_ - text.size(), ' ');
      width_ = text.size();
      std::cerr << line << std::flush;
      dirty_ = true;
    } else {
      std::cerr << text << "\n" << std::flush;
    }
  }
  void message(const std::string& text) {
    if (!enabled_) return;
    if (dirty_) std::cerr << "\n";
    dirty_ = false;
    width_ = 0;
    std::cerr << text << "\n" << std::flush;
  }
  void finish() {
    if (enabled_ && dirty_) std::cerr << "\n" << std::flush;
    dirty_ = false;
  }

 private:
  bool enabled_;
  bool tty_;
  bool dirty_ = false;
  std::size_t width_ = 0;
  Clock::time_point last_{};
};

}  // namespace

// ---- Trainer ------------------------------------------------------------------------------------------

Trainer::Trainer(const TrainOptions& options, TrainingData data) : impl_(new Impl) {
  Impl& s = *impl_;
  s.opt = options;
  s.data = std::move(data);
  validateOptions(s.opt);
  if (!s.data.train || s.data.train->size() == 0) throw InputError("no training frames");
  if (!s.data.val || s.data.val->size() == 0) {
    throw InputError("no validation frames: the model is selected by validation loss (never the test set)");
  }
  {
    std::error_code ec;
    const fs::path parent = fs::absolute(s.opt.out, ec).parent_path();
    if (!fs::is_directory(parent, ec)) {
      throw InputError("cannot write model '" + s.opt.out + "': folder '" + parent.string() + "' does not exist");
    }
  }
  s.ckpt_path = s.opt.out + ".ckpt";
  s.threads = setTorchThreads(s.opt.threads);
  if (s.opt.distributed && s.opt.distributed->worldSize() > 1) {
    s.dist = &s.opt.distributed->impl();
    s.rank = s.opt.distributed->rank();
    s.world = s.opt.distributed->worldSize();
  }
  s.device = parseTorchDevice(s.opt.device, s.opt.distributed ? s.opt.distributed->env().local_rank : 0);
  s.aug.flip_probability = s.opt.flip_probability;
  s.aug.pda_scale = s.opt.pda_scale;
  s.aug.pda_replace = s.opt.pda_replace;
  s.aug.pda_prob = s.opt.pda_prob;
  if (s.opt.task == TrainTask::kDepth) {
    s.aug.cda = trainModeUsesCda(s.opt.mode);
    s.aug.pda = trainModeUsesPda(s.opt.mode);
    if (trainModeUsesResampling(s.opt.mode)) {
      std::vector<CameraPose> poses;
      for (std::size_t i = 0; i < s.data.train->size(); ++i) poses.push_back(s.data.train->truePose(i));
      s.rs.reset(new WeightedIndexSampler(resamplingWeights(poses)));
    }
  } else {
    s.aug.pda = s.opt.pose_pda;
  }
  s.aug.photometric = s.opt.photometric;
  {
    std::int64_t planned = s.batchesPerEpoch() * s.opt.epochs;
    if (s.opt.max_steps > 0) planned = std::min(planned, s.opt.max_steps);
    s.schedule = s.opt.lr_schedule.resolved(planned);
    s.schedule.check();
  }

  if (s.opt.resume) {
    s.loadCheckpoint();
    s.trainMode();
    s.joinGroup();
    return;
  }
  std::string path = s.opt.model.init_path;
  std::string tmp_dir;
  if (path.empty()) {
    path = makeInitialModel(s.opt, &tmp_dir, &s.init_record);
  } else {
    // Fine-tuning: the parent is named by its file name and weights digest (the same FNV-1a as the
    // training record's best_weights_digest), never by a machine path.
    s.init_record = {{"source", "file"}, {"file", fs::path(path).filename().string()}};
  }
  try {
    s.module = loadModelWithContract(path, &s.contract, s.device);
    if (!tmp_dir.empty()) s.init_record["parameters"] = s.contract.document.value("parameters", 0);
    s.init_record["architecture"] = s.contract.architecture;
    if (s.contract.document.contains("training") && !s.contract.document["training"].is_null()) {
      s.init_record["previous_training"] = s.contract.document["training"];
    }
    checkModule(s.module, s.contract, s.opt, tmp_dir.empty() ? path : s.opt.model.arch + " from make_models.py",
                s.device);
    if (tmp_dir.empty()) {
      s.init_record["weights_digest"] = hex64(digest(stateTensors(s.module)));
      s.init_record["contract"] = {{"width", s.contract.input_width},
                                   {"height", s.contract.input_height},
                                   {"pose_encoding", poseEncodingName(s.contract.pose_encoding)},
                                   {"ceiling_m", s.contract.ceiling_m},
                                   {"depth_min_m", s.contract.depth_min_m},
                                   {"depth_max_m", s.contract.depth_max_m},
                                   {"depth_normalisation", depthNormalisationContractName(s.contract.depth_normalisation)}};
    }
  } catch (...) {
    if (!tmp_dir.empty()) fs::remove_all(tmp_dir);
    throw;
  }
  if (!tmp_dir.empty()) fs::remove_all(tmp_dir);
  if (s.opt.task == TrainTask::kDepth) {
    if (s.opt.depth_range) s.contract.setDepthRange(*s.opt.depth_range);
    s.aug.depth_range = s.contract.depthRange();
  }
  s.spec.width = s.contract.input_width;
  s.spec.height = s.contract.input_height;
  s.spec.encoding = s.opt.task == TrainTask::kDepth ? s.contract.pose_encoding : PoseEncoding::kNone;
  s.spec.ceiling_m = s.contract.ceiling_m;
  s.spec.clip_tau_m = s.contract.clip_tau_m;
  for (const torch::Tensor& p : s.module.parameters()) {
    if (p.requires_grad()) s.params.push_back(p);
  }
  s.adam.reset(new torch::optim::Adam(
      s.params, torch::optim::AdamOptions(s.opt.lr).betas(std::make_tuple(s.opt.beta1, s.opt.beta2))));
  s.trainMode();
  s.joinGroup();
}

Trainer::~Trainer() = default;

const ModelContract& Trainer::contract() const { return impl_->contract; }

void Trainer::Impl::forward(const float* input, int count, float* output) {
  const int C = contract.input_channels, H = contract.input_height, W = contract.input_width;
  PlainInterpreter plain(false);
  module.eval();
  torch::NoGradGuard no_grad;
  torch::Tensor x = torch::from_blob(const_cast<float*>(input), {count, C, H, W}, kHostFloat).to(device);
  torch::Tensor y = module.forward({x}).toTensor().cpu().contiguous();
  trainMode();
  std::memcpy(output, y.data_ptr<float>(), sizeof(float) * static_cast<std::size_t>(y.numel()));
}

void Trainer::forward(const float* input, int count, float* output, bool best) {
  Impl& s = *impl_;
  if (!best || s.best_state.empty()) {
    if (best) throw InputError("the trainer has no best weights yet (run() first)");
    s.forward(input, count, output);
    return;
  }
  const std::vector<torch::Tensor> last = snapshot(s.module);
  restore(s.module, s.best_state, "best weights");
  try {
    s.forward(input, count, output);
  } catch (...) {
    restore(s.module, last, "last weights");
    throw;
  }
  restore(s.module, last, "last weights");
}

TrainReport Trainer::run(const StopCallback& stop) {
  Impl& s = *impl_;
  const auto t_start = Clock::now();
  TrainReport rep;
  rep.out_path = s.opt.out;
  rep.checkpoint_path = s.ckpt_path;
  const std::int64_t bpe = s.batchesPerEpoch();
  std::int64_t total = bpe * s.opt.epochs;
  if (s.opt.max_steps > 0) total = std::min(total, s.opt.max_steps);
  ProgressBar bar(s.opt.progress && s.writer());
  const double comm_before_s = s.dist ? s.dist->comm_s : 0.0;
  const char* verb = s.opt.task == TrainTask::kDepth ? "train" : "train-pose";
  if (s.opt.progress) {
    std::ostringstream m;
    m << "padepth " << verb << ": " << s.data.train->size() << " training frames, " << s.data.val->size()
      << " validation frames, " << bpe << " batches per epoch, " << total << " steps in all"
      << (s.step > 0 ? ", resuming at step " + std::to_string(s.step) : std::string()) << "; model "
      << s.contract.architecture << " " << s.contract.input_channels << "x" << s.contract.input_height << "x"
      << s.contract.input_width << ", " << s.threads << " torch threads, " << s.opt.workers << " workers";
    if (s.dist) {
      m << "; " << s.world << " ranks (" << s.dist->backend << "), global batch " << s.globalBatch() << " = "
        << s.opt.batch << " per rank x " << s.world;
    }
    bar.message(m.str());
  }
  double train_time_s = 0.0;  // stepping time of this run, for samples/s and ETA
  double loss_ema = std::numeric_limits<double>::quiet_NaN();
  double last_val = std::numeric_limits<double>::quiet_NaN();

  auto wallTotal = [&] { return s.wall_before_s + secondsSince(t_start); };
  auto validateNow = [&] {
    const auto t0 = Clock::now();
    const ValResult v = s.validate();
    rep.validation_s += secondsSince(t0);
    s.last_val_step = s.step;
    last_val = v.loss;
    rep.val_history.emplace_back(s.step, v.loss);
    if (v.loss < s.best_val) {
      s.best_val = v.loss;
      s.best_step = s.step;
      s.best_epoch = s.epoch + 1;  // 1-based: the epoch in which it was validated
      s.best_metrics = v.metrics;
      s.best_state = snapshot(s.module);
      s.saveBest(false, wallTotal());
    }
    std::ostringstream m;
    m << "validation at step " << s.step << ": loss " << v.loss;
    if (s.opt.task == TrainTask::kPose) {
      m << " (pitch " << v.pitch_deg << " deg, roll " << v.roll_deg << " deg, height " << v.height_m << " m)";
    }
    m << (s.best_step == s.step ? "  [best, saved " + s.opt.out + "]" : "  (best " + std::to_string(s.best_val) +
                                                                             " at step " + std::to_string(s.best_step) + ")");
    bar.message(m.str());
  };

  // Fine-tuning: the parent's validation loss on this data, before the first step, so the record
  // (and the user) can see what fine-tuning gained. Not a candidate for the saved model.
  if (s.step == 0 && s.init_record.value("source", "") == "file" && !s.init_record.contains("val_loss")) {
    const auto t0 = Clock::now();
    const ValResult v0 = s.validate();
    rep.validation_s += secondsSince(t0);
    s.init_record["val_loss"] = v0.loss;
    rep.init_val_loss = v0.loss;
    bar.message("parent model " + s.init_record.value("file", std::string()) + ": validation loss " +
                std::to_string(v0.loss) + " before fine-tuning");
  }

  bool stopped_by_max = false;
  while (s.epoch < s.opt.epochs && !stopped_by_max && !rep.interrupted) {
    std::vector<training::BatchJobs> plan = s.epochPlan(s.epoch);
    plan.erase(plan.begin(), plan.begin() + std::min<std::int64_t>(s.batch_in_epoch, plan.size()));
    // This rank's shard of every global batch (all of it in one process); empty shards are not
    // planned, the step still runs (and joins the all-reduce) with an empty batch.
    std::vector<training::BatchJobs> mine;
    std::vector<char> has_shard;
    for (const training::BatchJobs& g : plan) {
      const ShardRange r = shardOfBatch(g.size(), static_cast<std::size_t>(s.opt.batch), s.rank, s.world);
      has_shard.push_back(r.size() > 0);
      if (r.size() > 0) mine.emplace_back(g.begin() + r.begin, g.begin() + r.end);
    }
    {
      training::BatchPipeline pipe(*s.data.train, std::move(mine), s.aug, s.opt.task, s.spec, s.opt.workers,
                                   s.opt.queue_batches);
      training::Batch b;
      double waited = 0.0;
      for (std::size_t k = 0;; ++k) {
        if (s.opt.max_steps > 0 && s.step >= s.opt.max_steps && s.batch_in_epoch < bpe) {
          stopped_by_max = true;
          break;
        }
        if (k >= has_shard.size()) break;
        if (!has_shard[k]) {
          b = training::Batch();
          waited = 0.0;
        } else if (!pipe.next(&b, &waited)) {
          break;
        }
        rep.optimiser_wait_s += waited;
        const auto t0 = Clock::now();
        bool skipped_step = false;
        const double loss = s.trainStep(b, &skipped_step);
        const double dt = secondsSince(t0);
        rep.compute_s += dt;
        train_time_s += dt + waited;
        ++s.step;
        ++s.batch_in_epoch;
        ++rep.steps_this_run;
        rep.inputs_seen += b.count;
        if (skipped_step) {
          ++s.skipped;
          ++rep.skipped_steps;
        } else {
          rep.step_losses.push_back(loss);
          loss_ema = std::isnan(loss_ema) ? loss : 0.9 * loss_ema + 0.1 * loss;
        }
        if (s.opt.progress) {
          const double per_step = train_time_s / rep.steps_this_run;
          const double eta = per_step * (total - s.step);
          // Over all ranks (they step together).
          const double sps = rep.inputs_seen * static_cast<double>(s.world) / std::max(1e-9, train_time_s);
          const int bar_w = 20;
          const int filled = static_cast<int>(bar_w * s.batch_in_epoch / std::max<std::int64_t>(1, bpe));
          std::ostringstream m;
          m.precision(4);
          m << "epoch " << s.epoch + 1 << "/" << s.opt.epochs << " [" << std::string(filled, '#')
            << std::string(bar_w - filled, '.') << "] " << s.batch_in_epoch << "/" << bpe << "  step "
            << s.step << "/" << total << "  loss " << loss_ema;
          if (!std::isnan(last_val)) m << "  val " << last_val;
          m.precision(3);
          m << "  " << sps << " samples/s  wait " << static_cast<int>(100.0 * rep.optimiser_wait_s /
                                                                         std::max(1e-9, train_time_s))
            << "%  ETA " << formatDuration(eta);
          bar.update(m.str(), s.step == total);
        }
        if (s.opt.val_every > 0 && s.step % s.opt.val_every == 0) {
          validateNow();
          // A run killed outright (SIGKILL, the machine going away) then loses at most val_every steps.
          s.writeCheckpoint(wallTotal());
        }
        bool stop_now = false;
        if (stop) {
          TrainProgress p;
          p.epoch = s.epoch;
          p.batch_in_epoch = s.batch_in_epoch;
          p.batches_per_epoch = bpe;
          p.step = s.step;
          p.total_steps = total;
          p.loss = loss;
          stop_now = stop(p);
        }
        // A stop on any rank (Ctrl-C, SIGTERM) stops all of them after the same step.
        if (s.dist) stop_now = s.anyRank(stop_now, "the stop flag");
        if (stop_now) {
          rep.interrupted = true;
          break;
        }
      }
      rep.worker_busy_s += pipe.busySeconds();
    }  // the workers are joined here, so validation below has the CPUs to itself
    if (rep.interrupted || stopped_by_max) break;
    if (s.opt.val_every == 0) validateNow();
    ++s.epoch;
    s.batch_in_epoch = 0;
    s.writeCheckpoint(wallTotal());
  }

  if (rep.interrupted) {
    s.writeCheckpoint(wallTotal());
    bar.message("interrupted at step " + std::to_string(s.step) + "; checkpoint " + s.ckpt_path +
                " (continue with --resume)");
  } else {
    if (s.last_val_step != s.step) validateNow();
    // The saved model gets the final record; the checkpoint keeps the last weights.
    const std::vector<torch::Tensor> last = snapshot(s.module);
    restore(s.module, s.best_state, "best weights");
    s.saveBest(true, wallTotal());
    restore(s.module, last, "last weights");
    s.writeCheckpoint(wallTotal());
  }
  bar.finish();
  rep.epochs_done = s.epoch;
  rep.steps = s.step;
  rep.best_val_loss = s.best_val;
  rep.best_step = s.best_step;
  if (s.opt.task == TrainTask::kPose && s.best_metrics.is_object()) {
    rep.best_val_pitch_deg = s.best_metrics.value("pitch_deg", 0.0);
    rep.best_val_roll_deg = s.best_metrics.value("roll_deg", 0.0);
    rep.best_val_height_m = s.best_metrics.value("height_m", 0.0);
  }
  rep.best_weights_digest = s.best_state.empty() ? 0 : digest(s.best_state);
  rep.last_weights_digest = digest(stateTensors(s.module));
  if (s.dist) {
    // The others wait for rank 0's files, so a launcher sees every rank finish after the writing.
    s.anyRank(false, "the final barrier");
    rep.communication_s = s.dist->comm_s - comm_before_s;
  }
  rep.world_size = s.world;
  rep.rank = s.rank;
  rep.wall_s = secondsSince(t_start);
  rep.record = s.record(!rep.interrupted, wallTotal());
  return rep;
}

TrainReport trainFromFolder(const TrainOptions& options, const std::string& data_dir,
                            const std::string& train_list, const std::string& val_list,
                            const StopCallback& stop) {
  Trainer t(options, openTrainingData(data_dir, train_list, val_list));
  return t.run(stop);
}

}  // namespace pose_aware_depth
