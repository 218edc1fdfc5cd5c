// The training loop (the one Torch translation unit of the trainer; the data pipeline and data sources
// live in training_pipeline.cpp and training_data.cpp, which compile without Torch).
#include "pose_aware_depth/inference/trainer.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include <ATen/Parallel.h>
#include <torch/csrc/jit/runtime/graph_executor.h>
#include <torch/optim/adam.h>
#include <torch/script.h>
#include <torch/serialize.h>

#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/core/training/resampling_weights.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "distributed_group.h"
#include "pose_aware_depth/inference/distributed.h"
#include "torch_model_io.h"
#include "training_pipeline.h"

extern char** environ;

namespace pose_aware_depth {

namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kStateFile = "pose_aware_depth_trainer_state.json";
constexpr const char* kAdamFile = "pose_aware_depth_adam_state.pt";
constexpr const char* kBestFile = "pose_aware_depth_best_weights.pt";
constexpr const char* kCheckpointFormat = "pose_aware_depth.trainer_checkpoint/1";
constexpr double kRadToDeg = 57.29577951308232;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

/// The trainer runs TorchScript in the plain interpreter (graph executor optimisation off, for this
/// thread only: the flag is thread-local). The profiling executor would spend its first runs profiling
/// and compiling, and run a differently optimised graph from then on, so a resumed run (a fresh module)
/// would take a different code path from an uninterrupted one at the same step. Without fusion on CPU
/// the optimised graph is no faster for these convolutional models.
using PlainInterpreter = torch::jit::GraphOptimizerEnabledGuard;

/// The pipeline's batches live in host memory; they are wrapped with this and moved to the training
/// device (a no-op on the CPU).
const torch::TensorOptions kHostFloat = torch::TensorOptions().dtype(torch::kFloat32);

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

// ---- make_models.py ---------------------------------------------------------------------------------

std::string executableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

std::string findMakeModels(const ModelInit& init) {
  std::vector<std::string> tried;
  auto usable = [&](const std::string& p) {
    if (p.empty()) return false;
    tried.push_back(p);
    std::error_code ec;
    return fs::is_regular_file(p, ec);
  };
  if (!init.make_models_script.empty()) {
    if (usable(init.make_models_script)) return init.make_models_script;
    throw InputError("make_models.py '" + init.make_models_script + "' does not exist");
  }
  if (const char* env = std::getenv("PADEPTH_MAKE_MODELS")) {
    if (usable(env)) return env;
  }
#ifdef PADEPTH_SOURCE_DIR
  if (usable(std::string(PADEPTH_SOURCE_DIR) + "/scripts/make_models.py")) {
    return std::string(PADEPTH_SOURCE_DIR) + "/scripts/make_models.py";
  }
#endif
  // Installed: <prefix>/lib/pose_aware_depth/padepth -> <prefix>/share/pose_aware_depth/scripts/.
  const std::string dir = executableDir();
  if (!dir.empty()) {
    const std::string p = dir + "/../../share/pose_aware_depth/scripts/make_models.py";
    if (usable(p)) return p;
  }
  std::string list;
  for (const std::string& t : tried) list += (list.empty() ? "" : ", ") + t;
  throw InputError("cannot find scripts/make_models.py (looked at: " + list +
                   "); set PADEPTH_MAKE_MODELS to its path or start from a model with --init");
}

/// Runs argv[0] with argv, stdout and stderr to log_path; returns the exit status (or -errno when it
/// could not be started, 128 + signal when killed).
int runProcess(const std::vector<std::string>& args, const std::string& log_path) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -rc;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -errno;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::string readTail(const std::string& path, std::size_t max_chars) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  std::string text = s.str();
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  if (text.size() > max_chars) text = "..." + text.substr(text.size() - max_chars);
  return text;
}

/// Makes the initial module with make_models.py into a temporary folder; returns the model path
/// (the caller removes *tmp_dir).
std::string makeInitialModel(const TrainOptions& o, std::string* tmp_dir, nlohmann::json* init_record) {
  const ModelInit& m = o.model;
  const std::string script = findMakeModels(m);
  std::string templ = (fs::temp_directory_path() / "padepth_train_XXXXXX").string();
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw InputError("cannot create a temporary folder in " + fs::temp_directory_path().string());
  *tmp_dir = buf.data();
  const std::string out = *tmp_dir + "/init.pt";
  const std::string log = *tmp_dir + "/make_models.log";
  std::vector<std::string> args = {m.python, script, "--arch", m.arch, "--width", std::to_string(m.width),
                                   "--height", std::to_string(m.height), "--base",
                                   std::to_string(m.base_width), "--seed", std::to_string(o.seed),
                                   "--out", out};
  if (o.task == TrainTask::kDepth) {
    args.insert(args.end(), {"--encoding", poseEncodingName(trainModeEncoding(o.mode)), "--poolings",
                             std::to_string(m.poolings)});
  }
  const int rc = runProcess(args, log);
  if (rc != 0) {
    std::string cmd;
    for (const std::string& a : args) cmd += (cmd.empty() ? "" : " ") + a;
    const std::string why = rc < 0 ? std::string("could not start ") + m.python + ": " + std::strerror(-rc)
                                   : "exit status " + std::to_string(rc) + ": " + readTail(log, 600);
    throw InputError("creating the initial model failed (`" + cmd + "`, " + why + ")");
  }
  *init_record = {{"source", "make_models.py"}, {"arch", m.arch}, {"base_width", m.base_width},
                  {"width", m.width}, {"height", m.height}, {"seed", o.seed}};
  if (o.task == TrainTask::kDepth) (*init_record)["poolings"] = m.poolings;
  return out;
}

std::string modesForEncoding(PoseEncoding e) {
  std::string list;
  for (const std::string& n : trainModeNames()) {
    if (trainModeEncoding(parseTrainMode(n)) == e) list += (list.empty() ? "" : ", ") + n;
  }
  return list;
}

/// The module must fit the task and mode: kind, pose encoding, and the output shape on a 2-sample batch.
void checkModule(torch::jit::Module& module, const ModelContract& c, const TrainOptions& o,
                 const std::string& path, const torch::Device& device) {
  if (o.task == TrainTask::kDepth) {
    if (!c.isDepth()) {
      throw ModelLoadError("model '" + path + "' is a pose model (contract kind 'pose'); `padepth train` "
                           "trains depth models: use `padepth train-pose` for it");
    }
    if (c.output_kind != DepthOutputKind::kMetricDepth) {
      // The trainer's loss is L1 on normalised metric depth: a relative output (depth up to scale, or
      // disparity up to scale and shift) has no target it could be compared with.
      throw ModelLoadError("model '" + path + "' outputs " + depthOutputKindName(c.output_kind) +
                           " (contract output.kind): `padepth train` trains metric depth (L1 on normalised "
                           "metres), so a relative model cannot be fine-tuned; deploy it with floor alignment "
                           "(align auto / floor), or fine-tune a metric_depth model (the shipped "
                           "models/default_*.pt, or one made with --arch)");
    }
    const PoseEncoding want = trainModeEncoding(o.mode);
    if (c.pose_encoding != want) {
      throw ModelLoadError("model '" + path + "' takes pose encoding '" + poseEncodingName(c.pose_encoding) +
                           "' (" + std::to_string(c.input_channels) + " input channels) but --mode " +
                           trainModeName(o.mode) + " trains encoding '" + poseEncodingName(want) + "' (" +
                           std::to_string(channelsForEncoding(want)) + " channels): use a mode for '" +
                           poseEncodingName(c.pose_encoding) + "' (" + modesForEncoding(c.pose_encoding) +
                           ") or a model made with --encoding " + poseEncodingName(want));
    }
  } else if (c.kind != ModelKind::kPose) {
    throw ModelLoadError("model '" + path + "' is a depth model (contract kind 'depth'); `padepth "
                         "train-pose` trains pose regressors (make one with make_models.py --arch posenet)");
  }
  PlainInterpreter plain(false);
  module.eval();
  torch::NoGradGuard no_grad;
  torch::Tensor y;
  try {
    y = module.forward({torch::zeros({2, c.input_channels, c.input_height, c.input_width},
                                     kHostFloat.device(device))}).toTensor();
  } catch (const std::exception& e) {
    throw ModelLoadError("model '" + path + "': forward on a 2x" + std::to_string(c.input_channels) + "x" +
                         std::to_string(c.input_height) + "x" + std::to_string(c.input_width) +
                         " batch failed (" + firstLine(e.what()) + ")");
  }
  const bool ok = o.task == TrainTask::kDepth
                      ? (y.dim() == 4 && y.size(0) == 2 && y.size(1) == 1 && y.size(2) == c.input_height &&
                         y.size(3) == c.input_width)
                      : (y.dim() == 2 && y.size(0) == 2 && y.size(1) == 3);
  if (!ok) {
    std::ostringstream s;
    s << "model '" << path << "' returns shape " << y.sizes() << " for a batch of 2; "
      << (o.task == TrainTask::kDepth ? "depth models must return N x 1 x H x W"
                                      : "pose models must return N x 3");
    throw ModelLoadError(s.str());
  }
  int trainable = 0;
  for (const torch::Tensor& p : module.parameters()) trainable += p.requires_grad() ? 1 : 0;
  if (trainable == 0) throw ModelLoadError("model '" + path + "' has no trainable parameters");
  module.train();
}

void validateOptions(const TrainOptions& o) {
  auto bad = [](const std::string& m) { throw InputError("training options: " + m); };
  if (o.epochs < 1) bad("epochs must be >= 1");
  if (o.batch < 1) bad("batch must be >= 1");
  if (!(std::isfinite(o.lr) && o.lr > 0)) bad("lr must be a positive number");
  if (!(o.beta1 >= 0 && o.beta1 < 1 && o.beta2 >= 0 && o.beta2 < 1)) bad("Adam betas must be in [0, 1)");
  if (o.workers < 1) bad("workers must be >= 1");
  if (o.queue_batches < 1) bad("queue_batches must be >= 1");
  if (!(o.flip_probability >= 0 && o.flip_probability <= 1)) bad("flip probability must be in [0, 1]");
  if (!(std::isfinite(o.pda_scale) && o.pda_scale >= 0 && o.pda_scale <= kPdaMaxAngleLimitRad)) {
    bad("PDA scale must be in [0, pi/4] rad");
  }
  if (!(o.pda_prob >= 0 && o.pda_prob <= 1)) bad("PDA probability (--pda-prob) must be in [0, 1]");
  if (o.pda_replace && !(o.task == TrainTask::kDepth ? trainModeUsesPda(o.mode) : o.pose_pda)) {
    bad("the replace PDA scheme (--pda-scheme replace) needs PDA: depth modes pda or both, or train-pose --pda");
  }
  if (o.max_steps < 0) bad("max_steps must be >= 0");
  if (o.val_every < 0) bad("val_every must be >= 0");
  if (o.out.empty()) bad("no output model path (--out)");
  o.photometric.check();
  if (o.depth_range) o.depth_range->check("training options: --depth-range");
  if (o.lr_schedule.warmup_steps < 0) bad("warm-up steps must be >= 0");
}

/// "[0.25, 10] m".
std::string rangeText(const DepthRange& r) {
  std::ostringstream s;
  s << "[" << r.min_m << ", " << r.max_m << "] m";
  return s.str();
}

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

struct ValResult {
  double loss = 0.0;
  nlohmann::json metrics;
  double pitch_deg = 0.0, roll_deg = 0.0, height_m = 0.0;
};

}  // namespace

// ---- Trainer ------------------------------------------------------------------------------------------

struct Trainer::Impl {
  TrainOptions opt;
  TrainingData data;
  ModelContract contract;
  torch::jit::Module module;
  std::vector<torch::Tensor> params;
  std::unique_ptr<torch::optim::Adam> adam;
  std::vector<torch::Tensor> best_state;
  nlohmann::json init_record;
  std::string ckpt_path;
  ModelInputSpec spec;
  training::AugmentConfig aug;
  std::unique_ptr<WeightedIndexSampler> rs;
  int threads = 1;
  LrSchedule schedule;              ///< opt.lr_schedule with its cosine horizon resolved
  torch::Device device{torch::kCPU};  ///< replaced by --device in the constructor
  /// Data parallel (null: one process). rank / world describe the run either way.
  DistributedSession::Impl* dist = nullptr;
  int rank = 0;
  int world = 1;

  // Bookkeeping, all in the checkpoint. Random streams need none: every one is keyed by (seed, epoch,
  // frame, draw), so the position (epoch, batch_in_epoch) is the whole RNG state.
  int epoch = 0;                    ///< current (0-based)
  std::int64_t batch_in_epoch = 0;  ///< batches of `epoch` already trained
  std::int64_t step = 0;
  std::int64_t skipped = 0;
  double best_val = std::numeric_limits<double>::infinity();
  std::int64_t best_step = -1;
  int best_epoch = -1;              ///< 1-based epoch of the best validation
  nlohmann::json best_metrics;
  std::int64_t last_val_step = -1;
  double wall_before_s = 0.0;       ///< wall time of earlier runs (before a resume)

  /// Frames per optimiser step over all ranks.
  std::int64_t globalBatch() const { return static_cast<std::int64_t>(opt.batch) * world; }
  std::int64_t batchesPerEpoch() const {
    return (static_cast<std::int64_t>(data.train->size()) + globalBatch() - 1) / globalBatch();
  }
  nlohmann::json fingerprint() const;
  nlohmann::json record(bool complete, double wall_s) const;
  std::vector<training::BatchJobs> epochPlan(int e) const;
  std::vector<training::BatchJobs> valPlan() const;
  ValResult validate();
  double trainStep(training::Batch& b, bool* skipped_step);
  void saveBest(bool complete, double wall_s);
  void writeCheckpoint(double wall_s);
  void loadCheckpoint();
  void forward(const float* input, int count, float* output);
  /// module.train(), then (freeze_bn) every BatchNorm layer back to eval mode; returns how many.
  int trainMode();
  // Data parallel (trainer_distributed.cpp).
  void joinGroup();
  nlohmann::json distributedRecord() const;
  void syncGradients(torch::Tensor* loss_share);
  void syncBuffers();
  bool anyRank(bool flag, const char* what);
  void reduceSums(double* values, int n, const char* what);
  bool writer() const { return rank == 0; }
};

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
        if (s.opt.val_every > 0 && s.step % s.opt.val_every == 0) validateNow();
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
