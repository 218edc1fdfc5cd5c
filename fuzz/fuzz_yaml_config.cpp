// libFuzzer target: the nodelet parameter file as `padepth bag-eval --config` reads it
// (yaml_config.h readSimpleYaml, applyPipelineParameters).
#include "fuzz_support.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/yaml_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = padepth_fuzz::writeInput(data, size, ".yaml");
  try {
    const auto values = pose_aware_depth::readSimpleYaml(path);
    pose_aware_depth::FramePipelineConfig config;
    std::vector<std::string> ignored;
    pose_aware_depth::applyPipelineParameters(values, path, &config, &ignored);
  } catch (const pose_aware_depth::InputError&) {
  }
  return 0;
}
