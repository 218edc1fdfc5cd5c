#pragma once
// The model contract: what a saved TorchScript model expects and produces, stored inside the .pt as
// the extra file `pose_aware_depth_contract.json` (no sidecar files). Written by
// scripts/make_models.py, completed by `padepth train`, checked by every loader.
//
// Depth models: input N x C x H x W float, RGB in [-1, 1] (channel order r, g, b) followed by the pose
// channels of `pose_encoding`; output N x 1 x H x W normalised depth in [-1, 1] (tanh), metres via
// CONVENTIONS.md's y = (y' / 2 + 0.5) * 9 + 1 over [depth_min_m, depth_max_m].
// Pose models: input N x 3 x H x W RGB in [-1, 1]; output N x 3 = (pitch rad, roll rad, height m).
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pose_aware_depth/core/model_input.h"
#include "pose_aware_depth/core/pose_encoding.h"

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
  /// only models you trust (README, "Trust model").
  static constexpr int kMaxInputSide = 4096;
  static constexpr long long kMaxInputPixels = 1LL << 23;
  static constexpr int kMaxInputChannels = 64;
  static constexpr double kMaxLengthM = 1000.0;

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
  /// The whole JSON document as read (architecture details, training record, validation metrics,
  /// project version...). Fields above are parsed from it; unknown keys are kept for round trips.
  nlohmann::json document;

  /// Parses and checks consistency (channels agree with the encoding and layout, sizes and lengths
  /// within the bounds above, C > 0, tau > 0, 0 < depth min < max). Throws InputError "<source>: <problem>".
  static ModelContract fromJson(const std::string& text, const std::string& source);
  /// The document with the parsed fields written back (so edits to fields are saved).
  std::string toJson() const;

  bool isDepth() const { return kind == ModelKind::kDepth; }

  /// Normalised network output (model size, count floats) to metres:
  /// y = (y' / 2 + 0.5) * (depth_max_m - depth_min_m) + depth_min_m (CONVENTIONS.md with the
  /// contract's range). The one copy of this formula for the predictor and the tools.
  void denormalise(const float* normalised, std::size_t count, float* metres) const;
  /// The preprocessing this depth model needs (size, encoding, C, tau) for ModelInputBuilder.
  ModelInputSpec inputSpec() const;
  bool usesRgb() const { return encodingUsesRgb(pose_encoding); }
  bool usesPose() const { return encodingUsesPose(pose_encoding); }
};

}  // namespace pose_aware_depth
