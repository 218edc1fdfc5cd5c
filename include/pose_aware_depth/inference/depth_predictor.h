#pragma once
// The per-frame depth pipeline shared by `padepth eval`, `padepth bag-eval` and the ROS nodelet:
// contract check, centre crop + resize with scaled intrinsics, RGB to [-1, 1], pose channels from the
// core CPP encoder (model_input.h), TorchScript forward in eval mode under NoGradGuard, de-normalise
// to metres, resize back to the input resolution (NaN outside the crop).
//
// No Torch header is included here: the ROS layer and the tools compile without them.
#include <limits>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/outputs/depth_output.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/geometry/model_input.h"
#include "pose_aware_depth/inference/model_contract.h"

namespace pose_aware_depth {

/// A model file that cannot be used: missing, not TorchScript, contract missing or inconsistent,
/// wrong output shape. what() names the file and the reason.
class ModelLoadError : public InputError {
 public:
  using InputError::InputError;
};

/// A model whose code failed on a frame (its forward raised, or returned a tensor of another shape or
/// type than at load time). what() names the model file and gives the model's own error (the last
/// line of a TorchScript traceback). An InputError: the model file is the input at fault.
class ModelRunError : public InputError {
 public:
  using InputError::InputError;
};

/// LibTorch's intra-op thread pool is process-wide: every predictor (and nodelet) in one process
/// shares it. n <= 0 means one thread per core. Returns the count in force afterwards.
int setTorchThreads(int n);

enum class OutputResolution {
  kInput,  ///< the input image's size and intrinsics (NaN outside the centre crop)
  kModel,  ///< the model's input size, with the cropped and scaled intrinsics
};

struct DepthPrediction {
  cv::Mat depth;                ///< CV_32FC1, metres, NaN invalid
  CameraIntrinsics intrinsics;  ///< of `depth`
  cv::Mat model_depth;          ///< CV_32FC1 at the model's size, metres (relative kinds: unaligned, see below)
  /// The network's output at the model's size in the contract's output kind: metres for metric
  /// models, relative depth or inverse depth otherwise (what floor_alignment.h fits).
  cv::Mat model_raw;
  DepthOutputKind output_kind = DepthOutputKind::kMetricDepth;
  /// model_depth / depth come from model_raw with this alignment: identity from predict() (for a
  /// relative model a useless scale; align with DepthPredictor::applyAlignment).
  DepthAlignment alignment;
  /// Pixels of model_raw that gave no depth (non-finite, or non-positive for relative kinds).
  std::size_t invalid_output_pixels = 0;
  ModelGeometry geometry;       ///< where the input image landed in the model input
  OutputResolution resolution = OutputResolution::kInput;
  CameraIntrinsics model_intrinsics;
  cv::Mat pose_map;             ///< the first pose channel the model saw (model size); empty if none
  bool pose_used = false;       ///< false for RGB-only models
  bool pose_outside_room = false;  ///< the CPP encoder found h outside (0, C)
};

class DepthPredictor {
 public:
  /// Loads a TorchScript depth model and checks it: the contract must be present and consistent and
  /// a forward on zeros must return N x 1 x H x W. Throws ModelLoadError naming the path and reason.
  /// Then warms the network up (kWarmupForwards forwards in all), so the first camera frame does not
  /// pay TorchScript's profiling and optimising runs (300 ms and 75 ms for the default model).
  /// ceiling_m: the CPP ceiling C of the pose channels, m, for rooms unlike the training rooms; NaN or
  /// <= 0 keeps the contract's (what the model was trained with). Only the encoder's C changes.
  /// device: cpu | cuda | cuda:N ("cuda" = cuda:LOCAL_RANK when that variable is set); CUDA on a
  /// LibTorch without it is an InputError naming the fix (a CUDA LibTorch via -DTorch_DIR=...).
  /// optimise: on the CPU, run the frozen inference graph (optimisedForInference()); false runs the
  /// model as loaded (for comparisons).
  explicit DepthPredictor(const std::string& model_path,
                          double ceiling_m = std::numeric_limits<double>::quiet_NaN(),
                          const std::string& device = "cpu", bool optimise = true);
  ~DepthPredictor();
  DepthPredictor(const DepthPredictor&) = delete;
  DepthPredictor& operator=(const DepthPredictor&) = delete;

  static constexpr int kWarmupForwards = 3;

  const ModelContract& contract() const;
  /// The CPP ceiling C in use, m: the constructor's override or the contract's.
  double ceiling() const;
  const std::string& path() const;
  /// True when the forward runs the frozen inference graph (CPU: BatchNorm folded, oneDNN
  /// convolutions), false when the model runs as loaded (its graph cannot be frozen, or on CUDA).
  bool optimisedForInference() const;
  bool needsPose() const { return contract().usesPose(); }

  /// rgb: CV_8UC3 in R, G, B order at the intrinsics' size (the blind model ignores it, may be empty).
  /// pose: required when needsPose() (InputError otherwise), ignored by RGB-only models.
  /// Not thread safe (one predictor per thread, or a lock).
  DepthPrediction predict(const cv::Mat& rgb, const CameraIntrinsics& intrinsics, const CameraPose* pose,
                          OutputResolution resolution = OutputResolution::kInput);

  /// Recomputes model_depth and depth of a prediction from its model_raw with another alignment
  /// (floor_alignment.h, or an oracle one), clamped to the contract's depth range for relative kinds.
  void applyAlignment(DepthPrediction* prediction, const DepthAlignment& alignment) const;

  /// Runs the network on prepared inputs (count samples of contract channels x H x W floats, as
  /// ModelInputBuilder writes them) and returns raw outputs count x H x W. For batched eval.
  /// width, height: the input size (0: the contract's; models with a size multiple take others).
  void forwardNormalised(const float* input, int count, float* output, int width = 0, int height = 0);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pose_aware_depth
