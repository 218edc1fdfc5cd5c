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

/// The useful line of a LibTorch / TorchScript error: for a TorchScript traceback ("The following
/// operation failed in the TorchScript interpreter. Traceback ... RuntimeError: boom") its last line,
/// which holds the exception the model's code raised; else the first line. Escaped (printable()).
std::string torchErrorSummary(const std::exception& e);

/// Checks a forward's output against the shape the caller expects (count values of float32) and
/// returns it contiguous; ModelRunError naming `path` otherwise. A model's output is data-dependent
/// code, so this is checked on every call, not only at load time.
torch::Tensor checkedOutput(const torch::Tensor& y, const std::vector<int64_t>& shape, const std::string& path);

}  // namespace pose_aware_depth
