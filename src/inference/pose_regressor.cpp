#include "pose_aware_depth/inference/pose_regressor.h"

#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include <torch/script.h>

#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "torch_model_io.h"

namespace pose_aware_depth {

struct PoseRegressor::Impl {
  std::string path;
  ModelContract contract;
  torch::jit::Module module;
  std::unique_ptr<ModelInputBuilder> builder;
  std::vector<float> input;
};

PoseRegressor::PoseRegressor(const std::string& model_path) : impl_(new Impl) {
  impl_->path = model_path;
  impl_->module = loadModelWithContract(model_path, &impl_->contract, torch::Device(torch::DeviceType::CPU));
  const ModelContract& c = impl_->contract;
  if (c.kind != ModelKind::kPose) {
    throw ModelLoadError("model '" + model_path + "' is a depth model, not a pose regressor (contract kind "
                         "'depth'); train one with `padepth train-pose`");
  }
  impl_->module.eval();
  torch::NoGradGuard no_grad;
  torch::Tensor y;
  try {
    y = impl_->module.forward({torch::zeros({1, 3, c.input_height, c.input_width})}).toTensor();
  } catch (const std::exception& e) {
    throw ModelLoadError("model '" + model_path + "': forward on zeros failed (" + torchErrorSummary(e) + ")");
  }
  if (y.dim() != 2 || y.size(0) != 1 || y.size(1) != 3) {
    std::ostringstream s;
    s << "pose model '" << model_path << "' returns shape " << y.sizes() << "; it must return 1x3";
    throw ModelLoadError(s.str());
  }
  ModelInputSpec spec;
  spec.width = c.input_width;
  spec.height = c.input_height;
  spec.encoding = PoseEncoding::kNone;
  impl_->builder.reset(new ModelInputBuilder(spec));
  impl_->input.resize(impl_->builder->floatCount());
}

PoseRegressor::~PoseRegressor() = default;

const ModelContract& PoseRegressor::contract() const { return impl_->contract; }

void PoseRegressor::forward(const float* input, int count, float* output) {
  const ModelContract& c = impl_->contract;
  torch::NoGradGuard no_grad;
  torch::Tensor x = torch::from_blob(const_cast<float*>(input), {count, 3, c.input_height, c.input_width},
                                     torch::kFloat32);
  torch::Tensor y;
  try {
    y = impl_->module.forward({x}).toTensor();
  } catch (const std::exception& e) {
    throw ModelRunError("pose model '" + impl_->path + "': forward failed (" + torchErrorSummary(e) +
                        "); the model's code raised on this input");
  }
  y = checkedOutput(y, {count, 3}, impl_->path);
  std::memcpy(output, y.data_ptr<float>(), sizeof(float) * 3 * static_cast<size_t>(count));
}

CameraPose PoseRegressor::predict(const cv::Mat& rgb, const CameraIntrinsics& intrinsics) {
  impl_->builder->build(rgb, intrinsics, nullptr, impl_->input.data());
  float y[3];
  forward(impl_->input.data(), 1, y);
  CameraPose p;
  p.pitch = std::min(M_PI, std::max(0.0, static_cast<double>(y[0])));
  p.roll = std::remainder(static_cast<double>(y[1]), 2.0 * M_PI);
  if (p.roll <= -M_PI) p.roll += 2.0 * M_PI;
  p.height = y[2];
  return p;
}

}  // namespace pose_aware_depth
