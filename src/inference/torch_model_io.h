#pragma once
// Private to the inference layer: loading and saving TorchScript modules together with their
// contract (the extra file ModelContract::kExtraFileName inside the .pt).
#include <string>

#include <torch/script.h>

#include "pose_aware_depth/inference/model_contract.h"

namespace pose_aware_depth {

/// The torch device for --device (cpu | cuda | cuda:N; "cuda" means cuda:local_rank). Throws
/// InputError for a malformed name, or for CUDA on a LibTorch without CUDA (naming the fix).
/// Defined in distributed.cpp.
torch::Device parseTorchDevice(const std::string& name, int local_rank);

/// Loads a module onto `device` (parseTorchDevice, distributed_group.h) with its contract; throws
/// ModelLoadError naming the path and the reason.
torch::jit::Module loadModelWithContract(const std::string& path, ModelContract* contract,
                                         const torch::Device& device);

/// Saves a module with its contract. Throws InputError naming the path when it cannot be written.
void saveModelWithContract(torch::jit::Module& module, const ModelContract& contract,
                           const std::string& path);

}  // namespace pose_aware_depth
