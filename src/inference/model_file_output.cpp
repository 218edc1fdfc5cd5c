// Which existing files `padepth train --out` may replace: model files with a contract (model_contract.h).
#include <caffe2/serialize/inline_container.h>

#include <exception>

#include "pose_aware_depth/inference/model_contract.h"

namespace pose_aware_depth {

std::string foreignToModelFile(const std::string& path) {
  try {
    caffe2::serialize::PyTorchStreamReader reader(path);
    if (reader.hasRecord(std::string("extra/") + ModelContract::kExtraFileName)) return "";
    return "a TorchScript file without a pose_aware_depth contract";
  } catch (const std::exception&) {
    return describePath(path) + ", not a TorchScript model";
  }
}

OutputRequest modelFileOutput(const std::string& flag, const std::string& path) {
  return recognisedFileOutput(flag, path, "a model file with its contract", foreignToModelFile);
}

}  // namespace pose_aware_depth
