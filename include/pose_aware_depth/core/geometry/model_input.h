#pragma once
// The one per-frame preprocessing of every depth model input: used by the predictor (eval, bag-eval,
// the nodelet) and the trainer alike, so a model sees the same thing in training and in use.
//
// Steps (CONVENTIONS.md, "Frames and units"): centre-crop the image to the model's aspect ratio
// (principal point shifted by the crop offset), resize to the model size with pixel-centre-aligned
// intrinsics scaling, RGB to [-1, 1] as (x / 255) * 2 - 1 (or ImageNet-style (x / 255 - mean) / std per
// channel, rgb_scale / rgb_offset below), then the pose channels of the encoding from
// the core CPP encoder for the cropped and scaled intrinsics. Layout C x H x W, channels as
// channelLayout(encoding).
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/geometry/pose_encoding.h"

namespace pose_aware_depth {

struct ModelInputSpec {
  int width = 0;    ///< model input width, pixels
  int height = 0;   ///< model input height, pixels
  PoseEncoding encoding = PoseEncoding::kNone;
  double ceiling_m = 3.0;   ///< CPP ceiling C, m
  double clip_tau_m = 20.0; ///< CPP-Clip tau, m
  /// Colour channel value = byte * rgb_scale[c] + rgb_offset[c] (r, g, b). Default: [-1, 1].
  /// Mean / std normalisation: scale = 1 / (255 std), offset = -mean / std (rgbNormalisation()).
  float rgb_scale[3] = {2.0f / 255.0f, 2.0f / 255.0f, 2.0f / 255.0f};
  float rgb_offset[3] = {-1.0f, -1.0f, -1.0f};
  /// 0: the model takes exactly width x height. M > 0: the model takes any size whose sides divide by
  /// M; width x height is then the largest input, and each source image gets the size that keeps its
  /// aspect ratio: s = min(width / W_src, height / H_src), sides floor(W_src s / M) M and
  /// floor(H_src s / M) M (at least M), the source centre-cropped to exactly that aspect.
  int size_multiple = 0;
  /// Sets rgb_scale / rgb_offset for (x / 255 - mean) / std.
  void setMeanStd(const double mean[3], const double sd[3]);
};

/// Where a source image lands in the model input.
struct ModelGeometry {
  PixelRect crop;                      ///< the centre crop, in source pixels
  CameraIntrinsics source;             ///< intrinsics of the source image
  CameraIntrinsics model;              ///< intrinsics of the model-size image (cropped, then scaled)
  int width = 0;                       ///< model input size for this source, pixels (= model.width)
  int height = 0;
};

/// Crop rectangle and intrinsics for a source camera; throws InputError for invalid intrinsics.
ModelGeometry modelGeometry(const CameraIntrinsics& source, const ModelInputSpec& spec);

/// Builds model inputs. Holds the CPP encoder for the last model intrinsics seen (rebuilt when the
/// source intrinsics change), so per-frame cost is the resize and the pose map. Not thread safe: use
/// one per thread.
class ModelInputBuilder {
 public:
  explicit ModelInputBuilder(const ModelInputSpec& spec);
  ~ModelInputBuilder();
  const ModelInputSpec& spec() const { return spec_; }
  /// Floats per sample: channels * height * width (of the spec: the largest size with a multiple).
  std::size_t floatCount() const;

  /// rgb: CV_8UC3 in R, G, B channel order, of source.width x source.height (InputError otherwise);
  /// may be empty for the blind encoding. pose: required when the encoding uses one (InputError
  /// naming the fix otherwise), ignored for kNone. Writes floatCount() floats to dst.
  /// Returns true when the CPP encoder found the pose outside the room (see cpp_encoder.h).
  bool build(const cv::Mat& rgb, const CameraIntrinsics& source, const CameraPose* pose, float* dst);

  /// The geometry used by the last build().
  const ModelGeometry& geometry() const { return geometry_; }

 private:
  struct EncoderCache;
  ModelInputSpec spec_;
  ModelGeometry geometry_;
  std::unique_ptr<EncoderCache> cache_;
  cv::Mat resized_;
};

/// Ground-truth depth (CV_32FC1, m, NaN invalid) to the model size: same crop, INTER_NEAREST_EXACT
/// (never blends valid and invalid depth).
cv::Mat depthToModel(const cv::Mat& depth, const ModelGeometry& geometry, int width, int height);

/// Model-size predicted depth (m) back to the source resolution: bilinear (pixel-centre aligned) inside
/// the crop, NaN outside it and wherever the prediction is not finite.
cv::Mat depthToSource(const cv::Mat& model_depth, const ModelGeometry& geometry);

}  // namespace pose_aware_depth
