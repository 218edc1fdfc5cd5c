// The trainer's start: the initial model made by scripts/make_models.py in a child process, the check
// that a module fits the task and mode, and the check of the training options.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/augment/perspective_augmentation.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "trainer_internal.h"

extern char** environ;

namespace pose_aware_depth {

using namespace trainer_internal;

namespace {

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

}  // namespace

namespace trainer_internal {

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

}  // namespace trainer_internal

namespace {

std::string modesForEncoding(PoseEncoding e) {
  std::string list;
  for (const std::string& n : trainModeNames()) {
    if (trainModeEncoding(parseTrainMode(n)) == e) list += (list.empty() ? "" : ", ") + n;
  }
  return list;
}

}  // namespace

namespace trainer_internal {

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

}  // namespace trainer_internal

}  // namespace pose_aware_depth
