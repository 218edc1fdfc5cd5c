#pragma once
// Photometric augmentation for sim-to-real training (`padepth train --photometric`): colour-only
// changes of an RGB image that make rendered frames look like a real camera's. Geometry is never
// touched: depth, intrinsics and pose stay exact, so the trainer applies it after the geometric
// augmentations (flip, CDA, PDA) to each model input on its own.
//
// Operations, in the order of a camera (optics, sensor, then the image signal processor), each applied
// with its own probability and a strength drawn uniformly from its range:
//   vignetting    : I *= 1 - s * (r / r_corner)^2, s in [0, vignetting]        (lens fall-off)
//   blur          : Gaussian, sigma in [0.3, blur_sigma_px] px                  (defocus)
//   motion blur   : a line kernel of length in [3, motion_px] px, any angle     (camera motion)
//   sensor noise  : I += N(0, a I + b^2), a in [0, shot_noise], b in [0, read_noise] (shot + read)
//   white balance : per-channel gain in [1 - white_balance, 1 + white_balance] (green fixed at 1)
//   brightness    : I += d, d in [-brightness, brightness]; contrast: (I - mean) * c + mean,
//                   c in [1 - contrast, 1 + contrast]
//   saturation    : HSV S *= f, f in [1 - saturation, 1 + saturation]; hue: H += h, h in
//                   [-hue_deg, hue_deg] deg
//   gamma         : I^g, ln g uniform in [-ln(1 + gamma), ln(1 + gamma)]
//   JPEG          : re-compression at quality in [jpeg_quality_min, jpeg_quality_max]
// Intensities I are in [0, 1] (8-bit / 255), clamped to [0, 1] after every step.
//
// Determinism: everything is drawn from one std::mt19937_64 seeded with `key` through random_draws.h
// (portable formulas; the Gaussian noise uses Box-Muller on unitDraw), and every draw is consumed
// whether or not its operation runs, so a key always gives the same image on every platform where
// OpenCV's filters and JPEG codec give the same bytes.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

namespace pose_aware_depth {

struct PhotometricOptions {
  bool enabled = false;          ///< off: images are left as they are
  // Probabilities of each operation (0 switches it off).
  double p_vignetting = 0.3;
  double p_blur = 0.2;
  double p_motion_blur = 0.15;
  double p_noise = 0.5;
  double p_white_balance = 0.5;
  double p_colour = 0.8;         ///< brightness, contrast, saturation and hue together
  double p_gamma = 0.5;
  double p_jpeg = 0.3;
  // Strengths (the upper ends of the ranges above).
  double vignetting = 0.4;
  double blur_sigma_px = 1.2;
  double motion_px = 9.0;
  double shot_noise = 0.004;     ///< a: variance per unit intensity
  double read_noise = 0.02;      ///< b: standard deviation, intensity units
  double white_balance = 0.15;
  double brightness = 0.15;
  double contrast = 0.3;
  double saturation = 0.4;
  double hue_deg = 10.0;
  double gamma = 0.4;
  int jpeg_quality_min = 30;
  int jpeg_quality_max = 90;

  /// The operation names of setOperations / the JSON: vignetting, blur, motion_blur, noise,
  /// white_balance, colour, gamma, jpeg.
  static const char* const* operationNames(int* count);
  /// Keeps the probabilities of the listed operations ("all", or a comma list of the names above) and
  /// sets the others to 0; enables the augmentation. Throws InputError naming an unknown operation.
  void setOperations(const std::string& list);
  /// Throws InputError "photometric augmentation: ..." for probabilities outside [0, 1], negative
  /// strengths, or JPEG qualities outside 1 <= min <= max <= 100.
  void check() const;
  nlohmann::json toJson() const;
};

/// The augmented copy of `rgb` (CV_8UC3, channel order R, G, B; same size and type), deterministic for
/// (options, key). Returns `rgb` itself (shared data) when options.enabled is false. Throws InputError
/// naming the image for an empty or non-CV_8UC3 input.
cv::Mat photometricAugment(const cv::Mat& rgb, const PhotometricOptions& options, std::uint64_t key);

}  // namespace pose_aware_depth
