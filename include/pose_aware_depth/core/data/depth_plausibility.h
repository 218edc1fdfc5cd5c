#pragma once
// Depth that cannot be right is not written or trained on. A conversion (bag-to-dataset, import) or a
// training run looks at the depth of its frames: when no pixel of any frame is valid, or the typical
// depth (the median of the frames' median valid depth) lies outside what a camera sees indoors and
// out (0.05 to 100 m), the source was mislabelled (an all-NaN stream, millimetres sent as metres,
// metres stored as millimetres), and every frame written from it would be wrong. problem() says so
// with the likely cause; the callers refuse (exit 1) instead of writing a dataset that trains to NaN.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace pose_aware_depth {

class DepthPlausibility {
 public:
  static constexpr double kMinMedianM = 0.05;   ///< closer than any depth camera measures
  static constexpr double kMaxMedianM = 100.0;  ///< farther than a scene a depth sensor sees

  /// One frame's depth: CV_32FC1 metres, NaN (or <= 0, or inf) invalid.
  void add(const cv::Mat& depth_m);
  std::int64_t frames() const { return frames_; }
  std::int64_t validPixels() const { return valid_; }
  std::int64_t framesWithoutValidPixel() const { return empty_frames_; }
  /// Median over the frames (with a valid pixel) of their median valid depth, m; NaN without any.
  double typicalDepthM() const;
  /// "" when plausible (or no frame was added); else "<source>: <what is wrong> (<likely cause>)".
  std::string problem(const std::string& source) const;

 private:
  std::int64_t frames_ = 0, valid_ = 0, empty_frames_ = 0;
  std::vector<double> medians_;
};

}  // namespace pose_aware_depth
