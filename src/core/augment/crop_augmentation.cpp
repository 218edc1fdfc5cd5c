#include "pose_aware_depth/core/augment/crop_augmentation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/random_draws.h"

namespace pose_aware_depth {
namespace {

int cropSide(int side, double fraction) {
  const long long n = std::llround(side * fraction);
  return static_cast<int>(std::max(1LL, std::min<long long>(side, n)));
}

}  // namespace

void validateCdaParams(const CdaParams& p) {
  std::ostringstream s;
  if (!(std::isfinite(p.min_side_fraction) && p.min_side_fraction > 0.0 && p.min_side_fraction <= 1.0)) {
    s << "CDA min_side_fraction " << p.min_side_fraction << " must be in (0, 1] (paper baseline: 0.8)";
  } else if (!(std::isfinite(p.max_side_fraction) && p.max_side_fraction <= 1.0 &&
               p.max_side_fraction >= p.min_side_fraction)) {
    s << "CDA max_side_fraction " << p.max_side_fraction << " must be in [min_side_fraction ("
      << p.min_side_fraction << "), 1] (paper baseline: 1.0)";
  }
  if (!s.str().empty()) throw InputError(s.str());
}

PixelRect sampleCdaCrop(int width, int height, std::mt19937_64& rng, const CdaParams& params) {
  if (width <= 0 || height <= 0) {
    std::ostringstream s;
    s << "CDA image size " << width << "x" << height << " must be positive";
    throw InputError(s.str());
  }
  validateCdaParams(params);
  PixelRect r;
  r.width = cropSide(width, uniformDraw(rng, params.min_side_fraction, params.max_side_fraction));
  r.height = cropSide(height, uniformDraw(rng, params.min_side_fraction, params.max_side_fraction));
  r.x = static_cast<int>(indexDraw(rng, static_cast<std::uint64_t>(width - r.width) + 1));
  r.y = static_cast<int>(indexDraw(rng, static_cast<std::uint64_t>(height - r.height) + 1));
  return r;
}

CdaResult applyCropAugmentation(const RgbdSample& sample, const PixelRect& crop) {
  validateRgbdSample(sample, "CDA input sample");
  const int W = sample.rgb.cols, H = sample.rgb.rows;
  CdaResult out;
  // cropped() validates the rectangle against the image and names it in its message.
  out.consistent_intrinsics = sample.intrinsics.cropped(crop).resized(W, H);
  out.crop = crop;
  const cv::Rect roi(crop.x, crop.y, crop.width, crop.height);
  const cv::Size full(W, H);
  cv::resize(sample.rgb(roi), out.sample.rgb, full, 0.0, 0.0, cv::INTER_LINEAR);
  cv::resize(sample.depth(roi), out.sample.depth, full, 0.0, 0.0, cv::INTER_NEAREST_EXACT);
  if (!sample.valid.empty()) {
    cv::resize(sample.valid(roi), out.sample.valid, full, 0.0, 0.0, cv::INTER_NEAREST_EXACT);
  }
  out.sample.intrinsics = sample.intrinsics;  // deliberately unchanged: the CDA baseline's flaw
  out.sample.pose = sample.pose;
  return out;
}

CdaResult randomCropAugmentation(const RgbdSample& sample, std::mt19937_64& rng,
                                 const CdaParams& params) {
  validateRgbdSample(sample, "CDA input sample");
  const PixelRect crop = sampleCdaCrop(sample.rgb.cols, sample.rgb.rows, rng, params);
  return applyCropAugmentation(sample, crop);
}

}  // namespace pose_aware_depth
