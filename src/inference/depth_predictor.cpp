#include "pose_aware_depth/inference/depth_predictor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <thread>
#include <vector>

#include <ATen/Parallel.h>
#include <torch/script.h>

#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/inference/distributed.h"
#include "torch_model_io.h"

namespace pose_aware_depth {

int setTorchThreads(int n) {
  if (n <= 0) n = std::max(1u, std::thread::hardware_concurrency());
  at::set_num_threads(n);
  return at::get_num_threads();
}

struct DepthPredictor::Impl {
  std::string path;
  ModelContract contract;
  torch::jit::Module module;
  torch::Device device{torch::kCPU};  ///< set from the constructor's device name
  std::unique_ptr<ModelInputBuilder> builder;
  std::vector<float> input;
  bool optimised = false;  ///< the module is the frozen, oneDNN inference graph
};

namespace {

/// The inference graph on the CPU: weights frozen as constants, BatchNorm folded into the
/// convolutions and the convolution chains on oneDNN (torch::jit::freeze + optimize_for_inference).
/// The default model's forward takes ~7-25 % less on one thread (docs/PERFORMANCE.md). Kept only
/// if it returns what the loaded graph returns on a fixed input; a graph that cannot be frozen (a
/// forward that changes the module's attributes) or that differs runs as loaded.
bool optimiseForInference(torch::jit::Module* module, const torch::Device& device, const ModelContract& c) {
  if (!device.is_cpu()) return false;
  try {
    torch::jit::Module frozen = torch::jit::freeze(*module);
    torch::jit::Module fast = torch::jit::optimize_for_inference(frozen);
    // A fixed pattern in [-1, 1] rather than torch::rand: the global generator is the trainer's.
    const torch::Tensor x = torch::arange(static_cast<int64_t>(c.input_channels) * c.input_height * c.input_width,
                                          torch::kFloat32)
                                .mul(0.7301)
                                .sin()
                                .reshape({1, c.input_channels, c.input_height, c.input_width});
    const torch::Tensor want = module->forward({x}).toTensor();
    const torch::Tensor got = fast.forward({x}).toTensor();
    if (!got.sizes().equals(want.sizes())) return false;
    const double tolerance = 1e-4 * (1.0 + want.abs().max().item<double>());
    if ((got - want).abs().max().item<double>() > tolerance) return false;
    *module = fast;
    return true;
  } catch (const std::exception&) {
    // Not every TorchScript graph can be frozen; the loaded one is correct, only slower.
    return false;
  }
}

}  // namespace

DepthPredictor::DepthPredictor(const std::string& model_path, double ceiling_m, const std::string& device,
                               bool optimise)
    : impl_(new Impl) {
  impl_->path = model_path;
  // "cuda" under a launcher means this rank's GPU, cuda:LOCAL_RANK.
  impl_->device = parseTorchDevice(device, device == "cuda" ? distributedEnvFromEnvironment().local_rank : 0);
  impl_->module = loadModelWithContract(model_path, &impl_->contract, impl_->device);
  const ModelContract& c = impl_->contract;
  if (!c.isDepth()) {
    throw ModelLoadError("model '" + model_path + "' is a pose model (its contract says kind 'pose'); "
                         "give a depth model here and the pose model as the pose model");
  }
  impl_->module.eval();
  // One forward on zeros proves the output shape now, not on the first camera frame.
  torch::NoGradGuard no_grad;
  torch::Tensor y;
  try {
    y = impl_->module.forward({torch::zeros({1, c.input_channels, c.input_height, c.input_width}, torch::TensorOptions().device(impl_->device))}).toTensor();
  } catch (const std::exception& e) {
    throw ModelLoadError("model '" + model_path + "': forward on a 1x" + std::to_string(c.input_channels) +
                         "x" + std::to_string(c.input_height) + "x" + std::to_string(c.input_width) +
                         " input of zeros failed (" + torchErrorSummary(e) +
                         "); the contract's input size or channels are wrong, or the model's code raised");
  }
  if (y.dim() != 4 || y.size(0) != 1 || y.size(1) != 1 || y.size(2) != c.input_height ||
      y.size(3) != c.input_width) {
    std::ostringstream s;
    s << "model '" << model_path << "' returns shape " << y.sizes() << " for a 1x" << c.input_channels << "x"
      << c.input_height << "x" << c.input_width << " input; depth models must return 1x1x"
      << c.input_height << "x" << c.input_width;
    throw ModelLoadError(s.str());
  }
  impl_->optimised = optimise && optimiseForInference(&impl_->module, impl_->device, c);
  // TorchScript's profiling executor runs the graph unoptimised, then profiles, then optimises:
  // the first forwards are 5-15x slower than the steady state. Pay them here, not on a live frame.
  try {
    for (int i = 1; i < kWarmupForwards; ++i) {
      impl_->module.forward({torch::zeros({1, c.input_channels, c.input_height, c.input_width}, torch::TensorOptions().device(impl_->device))});
    }
  } catch (const std::exception& e) {
    throw ModelLoadError("model '" + model_path + "': a warm-up forward on zeros failed after the first one "
                         "worked (" + torchErrorSummary(e) + "); the model's code is not deterministic");
  }
  ModelInputSpec spec = c.inputSpec();
  if (std::isfinite(ceiling_m) && ceiling_m > 0.0) spec.ceiling_m = ceiling_m;
  impl_->builder.reset(new ModelInputBuilder(spec));
  impl_->input.resize(impl_->builder->floatCount());
}

DepthPredictor::~DepthPredictor() = default;

const ModelContract& DepthPredictor::contract() const { return impl_->contract; }
const std::string& DepthPredictor::path() const { return impl_->path; }
bool DepthPredictor::optimisedForInference() const { return impl_->optimised; }
double DepthPredictor::ceiling() const { return impl_->builder->spec().ceiling_m; }

void DepthPredictor::forwardNormalised(const float* input, int count, float* output, int width, int height) {
  const ModelContract& c = impl_->contract;
  if (width <= 0 || height <= 0) {
    width = c.input_width;
    height = c.input_height;
  }
  torch::NoGradGuard no_grad;
  // from_blob does not copy; the caller's buffer outlives the forward.
  torch::Tensor x = torch::from_blob(const_cast<float*>(input),
                                     {count, c.input_channels, height, width}, torch::kFloat32)
                          .to(impl_->device);
  torch::Tensor y;
  try {
    y = impl_->module.forward({x}).toTensor().cpu();
  } catch (const std::exception& e) {
    throw ModelRunError("model '" + impl_->path + "': forward failed (" + torchErrorSummary(e) +
                        "); the model's code raised on this input");
  }
  // Checked on every call: a shape that differs from load time would make the copy below overrun.
  y = checkedOutput(y, {count, 1, height, width}, impl_->path);
  std::memcpy(output, y.data_ptr<float>(), sizeof(float) * static_cast<size_t>(count) * height * width);
}

void DepthPredictor::applyAlignment(DepthPrediction* p, const DepthAlignment& a) const {
  const ModelContract& c = impl_->contract;
  p->alignment = a;
  p->model_depth = applyDepthAlignment(p->model_raw, c.output_kind, a, c.depth_min_m, c.depth_max_m,
                                       &p->invalid_output_pixels);
  if (p->resolution == OutputResolution::kModel) {
    p->depth = p->model_depth;
  } else {
    p->depth = depthToSource(p->model_depth, p->geometry);
  }
}

DepthPrediction DepthPredictor::predict(const cv::Mat& rgb, const CameraIntrinsics& intrinsics,
                                        const CameraPose* pose, OutputResolution resolution) {
  const ModelContract& c = impl_->contract;
  DepthPrediction out;
  out.pose_used = c.usesPose();
  out.pose_outside_room =
      impl_->builder->build(rgb, intrinsics, c.usesPose() ? pose : nullptr, impl_->input.data());
  const ModelGeometry& geo = impl_->builder->geometry();
  out.geometry = geo;
  out.resolution = resolution;
  out.output_kind = c.output_kind;
  out.model_intrinsics = geo.model;
  out.model_raw.create(geo.height, geo.width, CV_32FC1);
  forwardNormalised(impl_->input.data(), 1, out.model_raw.ptr<float>(), geo.width, geo.height);
  float* d = out.model_raw.ptr<float>();
  c.rawOutput(d, static_cast<std::size_t>(geo.width) * geo.height, d);
  if (c.usesPose()) {
    const size_t plane = static_cast<size_t>(geo.width) * geo.height;
    const size_t offset = c.usesRgb() ? 3 * plane : 0;
    out.pose_map = cv::Mat(geo.height, geo.width, CV_32FC1, impl_->input.data() + offset).clone();
  }
  out.intrinsics = resolution == OutputResolution::kModel ? geo.model : intrinsics;
  applyAlignment(&out, identityAlignment());
  return out;
}

}  // namespace pose_aware_depth
