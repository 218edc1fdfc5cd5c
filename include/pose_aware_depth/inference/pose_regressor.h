#pragma once
// The pose regressor (CPP_pred): RGB -> (pitch rad, roll rad, height m), for cameras without an IMU or
// tf. Same preprocessing as the depth models (model_input.h, encoding none).
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/inference/model_contract.h"

namespace pose_aware_depth {

class PoseRegressor {
 public:
  /// Throws ModelLoadError (depth_predictor.h) naming the path and the reason.
  explicit PoseRegressor(const std::string& model_path);
  ~PoseRegressor();
  const ModelContract& contract() const;
  /// rgb: CV_8UC3 R, G, B at the intrinsics' size. The pitch is clamped to [0, pi], roll wrapped into
  /// (-pi, pi]; the height is as predicted (may be outside the room: the CPP encoder flags it).
  CameraPose predict(const cv::Mat& rgb, const CameraIntrinsics& intrinsics);
  /// Prepared inputs (count x 3 x H x W) -> count x 3 outputs (pitch, roll, height).
  void forward(const float* input, int count, float* output);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pose_aware_depth
