#include "torch_model_io.h"

#include <fstream>
#include <sstream>
#include <vector>
#include <sys/stat.h>

#include "pose_aware_depth/core/base/printable.h"
#include "pose_aware_depth/inference/depth_predictor.h"

namespace pose_aware_depth {

std::string torchErrorSummary(const std::exception& e) {
  const std::string what = e.what();
  std::vector<std::string> lines;
  std::size_t b = 0;
  while (b <= what.size()) {
    std::size_t n = what.find('\n', b);
    if (n == std::string::npos) n = what.size();
    std::string line = what.substr(b, n - b);
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos) lines.push_back(line.substr(first));
    b = n + 1;
  }
  if (lines.empty()) return "no message";
  const bool traceback = what.find("Traceback of TorchScript") != std::string::npos;
  return printable(traceback ? lines.back() : lines.front(), 300);
}

torch::Tensor checkedOutput(const torch::Tensor& y, const std::vector<int64_t>& shape, const std::string& path) {
  if (y.scalar_type() != torch::kFloat32 || y.sizes() != c10::IntArrayRef(shape)) {
    std::ostringstream s;
    s << "model '" << path << "': forward returned a " << c10::toString(y.scalar_type()) << " tensor of shape "
      << y.sizes() << ", expected float32 of shape " << c10::IntArrayRef(shape)
      << " (the model's output changed since it was loaded: its code is data-dependent or broken)";
    throw ModelRunError(s.str());
  }
  return y.contiguous();
}

torch::jit::Module loadModelWithContract(const std::string& path, ModelContract* contract,
                                         const torch::Device& device) {
  struct stat st;
  if (path.empty()) throw ModelLoadError("model path is empty: give the path of a .pt model");
  if (stat(path.c_str(), &st) != 0) {
    throw ModelLoadError("model '" + path + "' does not exist (check the path; models/README.md says how "
                         "to make one)");
  }
  if (S_ISDIR(st.st_mode)) throw ModelLoadError("model '" + path + "' is a folder, not a .pt file");
  {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw ModelLoadError("model '" + path + "' cannot be read (permissions?)");
  }
  torch::jit::ExtraFilesMap extra{{ModelContract::kExtraFileName, ""}};
  torch::jit::Module module;
  try {
    module = torch::jit::load(path, device, extra);
  } catch (const std::exception& e) {
    std::string why = e.what();
    const size_t nl = why.find('\n');
    if (nl != std::string::npos) why = why.substr(0, nl);
    throw ModelLoadError("model '" + path + "' is not a TorchScript archive LibTorch can load (" + why +
                         "); export it with torch.jit.script/trace and save()");
  }
  const std::string& text = extra[ModelContract::kExtraFileName];
  if (text.empty()) {
    throw ModelLoadError("model '" + path + "' has no pose_aware_depth contract (extra file " +
                         std::string(ModelContract::kExtraFileName) +
                         "); build models with scripts/make_models.py or add the contract when saving");
  }
  try {
    *contract = ModelContract::fromJson(text, "model '" + path + "'");
  } catch (const InputError& e) {
    throw ModelLoadError(e.what());
  }
  return module;
}

void saveModelWithContract(torch::jit::Module& module, const ModelContract& contract,
                           const std::string& path) {
  torch::jit::ExtraFilesMap extra{{ModelContract::kExtraFileName, contract.toJson()}};
  try {
    module.save(path, extra);
  } catch (const std::exception& e) {
    throw InputError("cannot write model '" + path + "': " + std::string(e.what()).substr(0, 200));
  }
}

}  // namespace pose_aware_depth
