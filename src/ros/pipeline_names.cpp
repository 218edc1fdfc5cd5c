// The names and parsers of FramePipeline's enums (frame_pipeline.h). A translation unit of its own,
// free of the predictor, so that the YAML reader (yaml_config.cpp) links without the Torch layer (its
// fuzz target does).
#include <string>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"
#include "pose_aware_depth/ros/frame_pipeline.h"

namespace pose_aware_depth {

// ---- names and parsing ---------------------------------------------------------------------------

const char* poseSourceName(PoseSourceKind k) {
  switch (k) {
    case PoseSourceKind::kImu: return "imu";
    case PoseSourceKind::kTf: return "tf";
    case PoseSourceKind::kFixed: return "fixed";
    case PoseSourceKind::kPredicted: return "predicted";
  }
  return "?";
}

const char* heightSourceName(HeightSourceKind k) {
  switch (k) {
    case HeightSourceKind::kTf: return "tf";
    case HeightSourceKind::kFixed: return "fixed";
    case HeightSourceKind::kPredicted: return "predicted";
  }
  return "?";
}

const char* stalePolicyName(StalePolicy p) {
  switch (p) {
    case StalePolicy::kSkip: return "skip";
    case StalePolicy::kLast: return "last";
    case StalePolicy::kFixed: return "fixed";
  }
  return "?";
}

PoseSourceKind parsePoseSource(const std::string& v, const std::string& param) {
  if (v == "imu") return PoseSourceKind::kImu;
  if (v == "tf") return PoseSourceKind::kTf;
  if (v == "fixed") return PoseSourceKind::kFixed;
  if (v == "predicted") return PoseSourceKind::kPredicted;
  throw InputError(param + " '" + printable(v) + "' is not one of imu, tf, fixed, predicted");
}

HeightSourceKind parseHeightSource(const std::string& v, PoseSourceKind pose_source, const std::string& param) {
  if (v.empty() || v == "auto") {
    switch (pose_source) {
      case PoseSourceKind::kFixed: return HeightSourceKind::kFixed;
      case PoseSourceKind::kPredicted: return HeightSourceKind::kPredicted;
      default: return HeightSourceKind::kTf;
    }
  }
  if (v == "tf") return HeightSourceKind::kTf;
  if (v == "fixed") return HeightSourceKind::kFixed;
  if (v == "predicted") return HeightSourceKind::kPredicted;
  throw InputError(param + " '" + printable(v) + "' is not one of tf, fixed, predicted (or empty for automatic)");
}

StalePolicy parseStalePolicy(const std::string& v, const std::string& param) {
  if (v == "skip") return StalePolicy::kSkip;
  if (v == "last") return StalePolicy::kLast;
  if (v == "fixed") return StalePolicy::kFixed;
  throw InputError(param + " '" + printable(v) + "' is not one of skip, last, fixed");
}

OutputResolution parseOutputResolution(const std::string& v, const std::string& param) {
  if (v == "input") return OutputResolution::kInput;
  if (v == "model") return OutputResolution::kModel;
  throw InputError(param + " '" + printable(v) + "' is not one of input, model");
}

}  // namespace pose_aware_depth
