#pragma once
// The model contract: what a saved TorchScript model expects and produces, stored inside the .pt as
// the extra file `pose_aware_depth_contract.json` (no sidecar files). Written by
// scripts/make_models.py, completed by `padepth train`, checked by every loader.
//
// Depth models: input N x C x H x W float, RGB in [-1, 1] (channel order r, g, b) followed by the pose
// channels of `pose_encoding`; output N x 1 x H x W normalised depth in [-1, 1] (tanh), metres via
// the contract's depth range and normalisation ("depth": {"min_m", "max_m", "normalisation"}):
// "linear_to_tanh_range" (the default when absent; CONVENTIONS.md's y = (y' / 2 + 0.5) * 9 + 1 for
// [1, 10] m) or "log_to_tanh_range" (the robot models, [0.25, 10] m; depth_normalisation.h).
// Pose models: input N x 3 x H x W RGB in [-1, 1]; output N x 3 = (pitch rad, roll rad, height m).
//
// Other depth networks (MiDaS, DPT, Depth Anything, ...) are described by optional fields
// (scripts/wrap_model.py writes them):
//   output.kind         metric_depth (the default when absent) | relative_depth | relative_inverse_depth
//                       (depth_output.h); relative outputs are used raw (no tanh range), clamped to and
//                       scored on depth.min_m..max_m after alignment; relative models must be RGB-only.
//   input.mean, input.std   3 values each: input = (rgb / 255 - mean) / std per channel, replacing
//                       input.rgb_range ([-1, 1]).
//   input.size_multiple M   the network takes any size whose sides divide by M (14 for ViT patches, 32
//                       for 5-level encoders); input.width x height (both divisible by M) is then the
//                       largest input, each image gets the size keeping its aspect (model_input.h).
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/outputs/depth_output.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/core/geometry/pose_encoding.h"

namespace pose_aware_depth {

enum class ModelKind { kDepth, kPose };

struct ModelContract {
  static constexpr const char* kExtraFileName = "pose_aware_depth_contract.json";
  static constexpr const char* kFormat = "pose_aware_depth.model/1";
  /// Bounds on what a contract may ask for, so that a damaged or hostile file cannot make a loader
  /// (the nodelet, eval, bag-eval) allocate gigabytes per frame for its input: each input side at
  /// most 4096 pixels, at most 8 Mpx in all (2^23, e.g. 4096 x 2048: a 7-channel float input of
  /// 235 MB), at most 64 channels, lengths (ceiling_m, clip_tau_m, depth.max_m) at most 1000 m.
  /// What the network itself allocates is up to its code: a TorchScript file is a program, so load
  /// only models you trust (docs/MODELS.md, "Trust model").
  static constexpr int kMaxInputSide = 4096;
  static constexpr long long kMaxInputPixels = 1LL << 23;
  static constexpr int kMaxInputChannels = 64;
  static constexpr double kMaxLengthM = 1000.0;
  /// input.mean within +-kMaxAbsMean and input.std in [kMinStd, kMaxStd]: a mean or std of another
  /// scale (x instead of x / 255) or a typo would turn every input pixel into a huge or non-finite value.
  /// scripts/wrap_model.py refuses the same bounds before it writes a contract (test_relative_model.cpp
  /// checks that the two agree).
  static constexpr double kMaxAbsMean = 10.0;
  static constexpr double kMinStd = 1e-4;
  static constexpr double kMaxStd = 1e4;

  ModelKind kind = ModelKind::kDepth;
  std::string architecture;       ///< e.g. "unet", "compact", "posenet", or a user's name
  int input_width = 0;            ///< pixels
  int input_height = 0;           ///< pixels
  int input_channels = 0;
  PoseEncoding pose_encoding = PoseEncoding::kNone;  ///< depth models only
  double ceiling_m = 3.0;         ///< CPP ceiling height C, m
  double clip_tau_m = 20.0;       ///< CPP-Clip tau, m
  double depth_min_m = 1.0;       ///< range of the normalised output
  double depth_max_m = 10.0;
  DepthOutputKind output_kind = DepthOutputKind::kMetricDepth;  ///< depth models only
  bool mean_std = false;          ///< input.mean / input.std given (else RGB in [-1, 1])
  double mean[3] = {0.0, 0.0, 0.0};
  double stddev[3] = {1.0, 1.0, 1.0};  ///< input.std
  int size_multiple = 0;          ///< 0: exactly input_width x input_height
  DepthNormalisation depth_normalisation = DepthNormalisation::kLinear;
  /// The whole JSON document as read (architecture details, training record, validation metrics,
  /// project version...). Fields above are parsed from it; unknown keys are kept for round trips.
  nlohmann::json document;

  /// Parses and checks consistency (channels agree with the encoding and layout, sizes and lengths
  /// within the bounds above, C > 0, tau > 0, 0 < depth min < max). Throws InputError "<source>: <problem>".
  static ModelContract fromJson(const std::string& text, const std::string& source);
  /// The document with the parsed fields written back (so edits to fields are saved).
  std::string toJson() const;

  bool isDepth() const { return kind == ModelKind::kDepth; }

  /// Normalised network output (model size, count floats) to metres: linear
  /// y = (y' / 2 + 0.5) * (depth_max_m - depth_min_m) + depth_min_m (CONVENTIONS.md with the
  /// contract's range, in float as before), or log (DepthRange::denormalise). The one copy of this
  /// for the predictor and the tools.
  void denormalise(const float* normalised, std::size_t count, float* metres) const;
  /// Raw network output (count floats) to the map the output kind describes: metres for metric models
  /// (denormalise), unchanged for relative models (alignment comes later, depth_output.h).
  void rawOutput(const float* network, std::size_t count, float* out) const;
  bool isRelative() const { return pose_aware_depth::isRelative(output_kind); }
  /// The range and normalisation as one value (depth_normalisation.h).
  DepthRange depthRange() const { return {depth_min_m, depth_max_m, depth_normalisation}; }
  void setDepthRange(const DepthRange& r) {
    depth_min_m = r.min_m;
    depth_max_m = r.max_m;
    depth_normalisation = r.normalisation;
  }
  /// The preprocessing this depth model needs (size, encoding, C, tau) for ModelInputBuilder.
  ModelInputSpec inputSpec() const;
  bool usesRgb() const { return encodingUsesRgb(pose_encoding); }
  bool usesPose() const { return encodingUsesPose(pose_encoding); }
};

/// The recogniser of output_path.h for model files: "" when `path` is a TorchScript file that carries a
/// contract (extra file kExtraFileName), so `padepth train --out` may replace it; else what is there.
std::string foreignToModelFile(const std::string& path);
/// The output request for a model file (--out of train and train-pose).
OutputRequest modelFileOutput(const std::string& flag, const std::string& path);

}  // namespace pose_aware_depth
