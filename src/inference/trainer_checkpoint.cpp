// The trainer's state on disk: the module's tensors (snapshot, restore, digest), the resume fingerprint
// and the training record, the saved best model and the resumable checkpoint.
#include <cmath>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <limits>
#include <sstream>

#include <torch/serialize.h>

#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"
#include "torch_model_io.h"
#include "trainer_internal.h"

namespace pose_aware_depth {

using namespace trainer_internal;

namespace {

constexpr const char* kStateFile = "pose_aware_depth_trainer_state.json";
constexpr const char* kAdamFile = "pose_aware_depth_adam_state.pt";
constexpr const char* kBestFile = "pose_aware_depth_best_weights.pt";
constexpr const char* kCheckpointFormat = "pose_aware_depth.trainer_checkpoint/1";

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

namespace trainer_internal {

// ---- module state -----------------------------------------------------------------------------------

/// Parameters then buffers (BatchNorm running statistics), in the module's fixed order.
std::vector<torch::Tensor> stateTensors(const torch::jit::Module& m) {
  std::vector<torch::Tensor> v;
  for (const torch::Tensor& p : m.parameters()) v.push_back(p);
  for (const torch::Tensor& b : m.buffers()) v.push_back(b);
  return v;
}

std::vector<torch::Tensor> snapshot(const torch::jit::Module& m) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> v;
  for (const torch::Tensor& t : stateTensors(m)) v.push_back(t.detach().clone());
  return v;
}

void restore(torch::jit::Module& m, const std::vector<torch::Tensor>& state, const std::string& what) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> dst = stateTensors(m);
  if (dst.size() != state.size()) {
    throw InputError(what + ": holds " + std::to_string(state.size()) + " tensors, the module has " +
                     std::to_string(dst.size()));
  }
  for (std::size_t i = 0; i < dst.size(); ++i) {
    if (!dst[i].sizes().equals(state[i].sizes()) || dst[i].scalar_type() != state[i].scalar_type()) {
      throw InputError(what + ": tensor " + std::to_string(i) + " does not match the module");
    }
    dst[i].copy_(state[i]);
  }
}

/// FNV-1a 64 over the raw bytes of every tensor: equal digests = bit-identical weights.
std::uint64_t digest(const std::vector<torch::Tensor>& state) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const torch::Tensor& t0 : state) {
    const torch::Tensor t = t0.cpu().contiguous();
    const unsigned char* p = static_cast<const unsigned char*>(t.data_ptr());
    const std::size_t n = t.numel() * t.element_size();
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ULL;
    }
  }
  return h;
}

}  // namespace trainer_internal

nlohmann::json Trainer::Impl::fingerprint() const {
  // What must not change between an interrupted run and its resumption for the result to be the one an
  // uninterrupted run gives (epochs and max_steps may grow; the worker count never matters).
  const nlohmann::json& d = data.record;
  nlohmann::json f = {
      {"task", opt.task == TrainTask::kDepth ? "depth" : "pose"},
      {"mode", opt.task == TrainTask::kDepth ? trainModeName(opt.mode) : "pose"},
      {"batch", opt.batch},
      {"lr", opt.lr},
      {"betas", {opt.beta1, opt.beta2}},
      {"seed", opt.seed},
      {"flip_probability", opt.flip_probability},
      {"pda", aug.pda},
      {"pda_scale_rad", opt.pda_scale},
      {"val_every", opt.val_every},
      {"train_count", data.train->size()},
      {"val_count", data.val->size()},
      {"model", {{"architecture", contract.architecture},
                 {"width", contract.input_width},
                 {"height", contract.input_height},
                 {"channels", contract.input_channels}}},
  };
  if (d.is_object() && d.contains("id")) f["dataset_id"] = d["id"];
  // Keys only for settings away from their defaults, so checkpoints of earlier runs still resume.
  if (!schedule.isConstant()) f["lr_schedule"] = schedule.toJson();
  if (aug.photometric.enabled) f["photometric"] = aug.photometric.toJson();
  if (opt.freeze_bn) f["freeze_bn"] = true;
  if (aug.pda && aug.pda_replace) f["pda_scheme"] = {{"replace", aug.pda_prob}};
  if (opt.task == TrainTask::kDepth && aug.depth_range != DepthRange::paper()) {
    f["depth_range"] = {{"min_m", aug.depth_range.min_m}, {"max_m", aug.depth_range.max_m},
                        {"normalisation", depthNormalisationName(aug.depth_range.normalisation)}};
  }
  return f;
}

nlohmann::json Trainer::Impl::record(bool complete, double wall_s) const {
  nlohmann::json r;
  r["task"] = opt.task == TrainTask::kDepth ? "depth" : "pose";
  if (opt.task == TrainTask::kDepth) r["mode"] = trainModeName(opt.mode);
  r["complete"] = complete;
  r["options"] = {
      {"epochs", opt.epochs},
      {"batch", opt.batch},
      {"optimizer", "adam"},
      {"lr", opt.lr},
      {"betas", {opt.beta1, opt.beta2}},
      {"lr_schedule", schedule.isConstant() ? nlohmann::json("constant") : schedule.toJson()},
      {"loss", opt.task == TrainTask::kDepth
                   ? "L1 on " + std::string(depthNormalisationName(aug.depth_range.normalisation)) +
                         "-normalised depth over pixels with finite ground truth in " + rangeText(aug.depth_range)
                   : "L1 on (pitch rad, roll rad, height m), mean over outputs and batch"},
      {"photometric", aug.photometric.toJson()},
      {"flip_probability", opt.flip_probability},
      {"freeze_bn", opt.freeze_bn},
      {"cda", aug.cda},
      {"resampling", static_cast<bool>(rs)},
      {"pda", aug.pda},
      {"pda_scale_rad", opt.pda_scale},
      {"pda_scheme", !aug.pda          ? "none"
                     : aug.pda_replace ? "replace: each frame once, as its PDA-warped view with probability pda_prob"
                                       : "joint: each frame as original and PDA-warped view in the same batch"},
      {"pda_prob", aug.pda && aug.pda_replace ? nlohmann::json(aug.pda_prob) : nlohmann::json(nullptr)},
      {"max_steps", opt.max_steps},
      {"val_every", opt.val_every},
      {"workers", opt.workers},
      {"queue_batches", opt.queue_batches},
  };
  r["init"] = init_record;
  r["epochs"] = epoch;
  r["steps"] = step;
  r["skipped_steps"] = skipped;
  r["seed"] = opt.seed;
  r["threads"] = threads;
  r["dataset"] = data.record;
  r["distributed"] = distributedRecord();
  r["device"] = device.str();
  nlohmann::json v = best_metrics.is_object() ? best_metrics : nlohmann::json::object();
  v["step"] = best_step;
  v["epoch"] = best_epoch;
  r["validation"] = v;
  r["wall_time_s"] = wall_s;
  r["finished_utc"] = utcNow();
  r["project_version"] = PADEPTH_VERSION;
  return r;
}

void Trainer::Impl::saveBest(bool complete, double wall_s) {
  if (!writer()) return;  // rank 0 writes; the others hold the same weights
  ModelContract c = contract;
  c.document["training"] = record(complete, wall_s);
  const std::string tmp = opt.out + ".tmp";
  module.eval();  // saved in eval mode: loaders use it as is
  saveModelWithContract(module, c, tmp);
  trainMode();
  std::error_code ec;
  fs::rename(tmp, opt.out, ec);
  if (ec) throw InputError("cannot write model '" + opt.out + "': " + ec.message());
}

void Trainer::Impl::writeCheckpoint(double wall_s) {
  if (!writer()) return;
  nlohmann::json st = {
      {"format", kCheckpointFormat},
      {"epoch", epoch},
      {"batch_in_epoch", batch_in_epoch},
      {"step", step},
      {"skipped_steps", skipped},
      {"best_val", std::isfinite(best_val) ? nlohmann::json(best_val) : nlohmann::json(nullptr)},
      {"best_step", best_step},
      {"best_epoch", best_epoch},
      {"best_metrics", best_metrics},
      {"last_val_step", last_val_step},
      {"wall_time_s", wall_s},
      {"threads", threads},
      {"world_size", world},
      {"init", init_record},
      {"fingerprint", fingerprint()},
      {"rng", "streams keyed by splitmix64(seed, purpose, epoch, frame, draw); no other RNG state"},
      {"last_weights_digest", hex64(digest(stateTensors(module)))},
  };
  std::ostringstream adam_bytes, best_bytes;
  torch::save(*adam, adam_bytes);
  torch::save(best_state, best_bytes);
  ModelContract c = contract;
  c.document["training"] = record(false, wall_s);
  torch::jit::ExtraFilesMap extra{{ModelContract::kExtraFileName, c.toJson()},
                                  {kStateFile, st.dump(1)},
                                  {kAdamFile, adam_bytes.str()},
                                  {kBestFile, best_bytes.str()}};
  const std::string tmp = ckpt_path + ".tmp";
  try {
    module.save(tmp, extra);
  } catch (const std::exception& e) {
    throw InputError("cannot write checkpoint '" + tmp + "': " + firstLine(e.what()));
  }
  std::error_code ec;
  fs::rename(tmp, ckpt_path, ec);
  if (ec) throw InputError("cannot write checkpoint '" + ckpt_path + "': " + ec.message());
}

void Trainer::Impl::loadCheckpoint() {
  std::error_code ec;
  if (!fs::is_regular_file(ckpt_path, ec)) {
    throw InputError("--resume: there is no checkpoint '" + ckpt_path +
                     "' (it is written after every epoch; run without --resume to start afresh)");
  }
  torch::jit::ExtraFilesMap extra{
      {ModelContract::kExtraFileName, ""}, {kStateFile, ""}, {kAdamFile, ""}, {kBestFile, ""}};
  try {
    module = torch::jit::load(ckpt_path, device, extra);
  } catch (const std::exception& e) {
    throw InputError("checkpoint '" + ckpt_path + "' cannot be loaded (" + firstLine(e.what()) + ")");
  }
  if (extra[kStateFile].empty() || extra[kAdamFile].empty()) {
    throw InputError("'" + ckpt_path + "' is not a pose_aware_depth trainer checkpoint (no trainer state)");
  }
  contract = ModelContract::fromJson(extra[ModelContract::kExtraFileName], "checkpoint '" + ckpt_path + "'");
  nlohmann::json st;
  try {
    st = nlohmann::json::parse(extra[kStateFile]);
  } catch (const std::exception& e) {
    throw InputError("checkpoint '" + ckpt_path + "': trainer state is not JSON (" + firstLine(e.what()) + ")");
  }
  if (st.value("format", "") != kCheckpointFormat) {
    throw InputError("checkpoint '" + ckpt_path + "' has format '" + st.value("format", "") + "', not '" +
                     kCheckpointFormat + "'");
  }
  const int ckpt_world = st.value("world_size", 1);
  if (ckpt_world != world) {
    throw InputError("--resume: checkpoint '" + ckpt_path + "' was written by a run on " +
                     std::to_string(ckpt_world) + " rank(s) (world size " + std::to_string(ckpt_world) +
                     "), this run has world size " + std::to_string(world) +
                     ": resume with the same world size (WORLD_SIZE / --nproc " + std::to_string(ckpt_world) +
                     "), or start afresh without --resume");
  }
  // The pipeline and spec come from the contract, so the fingerprint can be compared only now.
  spec.width = contract.input_width;
  spec.height = contract.input_height;
  spec.encoding = opt.task == TrainTask::kDepth ? contract.pose_encoding : PoseEncoding::kNone;
  spec.ceiling_m = contract.ceiling_m;
  spec.clip_tau_m = contract.clip_tau_m;
  if (opt.task == TrainTask::kDepth) {
    if (opt.depth_range && *opt.depth_range != contract.depthRange()) {
      throw InputError("--resume: checkpoint '" + ckpt_path + "' trains depth " + contract.depthRange().describe() +
                       ", not " + opt.depth_range->describe() + "; resume with the same --depth-range and "
                       "--depth-normalisation (or none)");
    }
    aug.depth_range = contract.depthRange();
  }
  const nlohmann::json want = fingerprint();
  const nlohmann::json have = st["fingerprint"];
  std::string diffs;
  for (auto it = want.begin(); it != want.end(); ++it) {
    if (!have.contains(it.key()) || have[it.key()] != it.value()) {
      diffs += std::string(diffs.empty() ? "" : "; ") + it.key() + ": checkpoint " +
               (have.contains(it.key()) ? have[it.key()].dump() : "(none)") + ", now " + it.value().dump();
    }
  }
  if (!diffs.empty()) {
    throw InputError("--resume: checkpoint '" + ckpt_path + "' was made with other settings (" + diffs +
                     "); resume with the same flags and data, or start afresh without --resume");
  }
  epoch = st.at("epoch").get<int>();
  batch_in_epoch = st.at("batch_in_epoch").get<std::int64_t>();
  step = st.at("step").get<std::int64_t>();
  skipped = st.value("skipped_steps", std::int64_t{0});
  best_val = st["best_val"].is_null() ? std::numeric_limits<double>::infinity() : st["best_val"].get<double>();
  best_step = st.at("best_step").get<std::int64_t>();
  best_epoch = st.at("best_epoch").get<int>();
  best_metrics = st["best_metrics"];
  last_val_step = st.at("last_val_step").get<std::int64_t>();
  wall_before_s = st.value("wall_time_s", 0.0);
  init_record = st["init"];
  const int ckpt_threads = st.value("threads", 0);
  if (ckpt_threads != threads) {
    std::cerr << "padepth train: warning: the checkpoint was trained with " << ckpt_threads
              << " threads, now " << threads << "; the result may differ in the last bits from an "
              << "uninterrupted run\n";
  }
  checkModule(module, contract, opt, ckpt_path, device);
  params.clear();
  for (const torch::Tensor& p : module.parameters()) {
    if (p.requires_grad()) params.push_back(p);
  }
  adam.reset(new torch::optim::Adam(
      params, torch::optim::AdamOptions(opt.lr).betas(std::make_tuple(opt.beta1, opt.beta2))));
  try {
    std::istringstream a(extra[kAdamFile]);
    torch::load(*adam, a);
    if (!extra[kBestFile].empty()) {
      std::istringstream b(extra[kBestFile]);
      torch::load(best_state, b);
    }
  } catch (const std::exception& e) {
    throw InputError("checkpoint '" + ckpt_path + "': optimiser state cannot be read (" + firstLine(e.what()) + ")");
  }
  if (best_step >= 0 && best_state.empty()) {
    throw InputError("checkpoint '" + ckpt_path + "' has a best validation step but no best weights");
  }
}

}  // namespace pose_aware_depth
