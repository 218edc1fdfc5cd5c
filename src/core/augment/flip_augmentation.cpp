#include "pose_aware_depth/core/augment/flip_augmentation.h"

#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/random_draws.h"

namespace pose_aware_depth {

double flipRoll(double roll) {
  double r = -roll;
  if (r <= -M_PI) r += 2.0 * M_PI;  // (-pi, pi]: -pi is spelled +pi
  return r;
}

CameraPose flippedPose(const CameraPose& pose) {
  CameraPose p = pose;
  p.roll = flipRoll(pose.roll);
  return p;
}

RgbdSample flipHorizontally(const RgbdSample& sample) {
  validateRgbdSample(sample, "flip input sample");
  RgbdSample out;
  cv::flip(sample.rgb, out.rgb, 1);
  cv::flip(sample.depth, out.depth, 1);
  if (!sample.valid.empty()) cv::flip(sample.valid, out.valid, 1);
  out.intrinsics = sample.intrinsics.flippedHorizontally();
  out.pose = flippedPose(sample.pose);
  return out;
}

RgbdSample randomFlip(const RgbdSample& sample, std::mt19937_64& rng, double probability,
                      bool* flipped) {
  if (!(probability >= 0.0 && probability <= 1.0)) {
    std::ostringstream s;
    s << "flip probability " << probability << " must be in [0, 1]";
    throw InputError(s.str());
  }
  validateRgbdSample(sample, "flip input sample");
  const bool flip = unitDraw(rng) < probability;
  if (flipped != nullptr) *flipped = flip;
  return flip ? flipHorizontally(sample) : sample;
}

}  // namespace pose_aware_depth
