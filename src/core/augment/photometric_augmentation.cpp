#include "pose_aware_depth/core/augment/photometric_augmentation.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/random_draws.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pose_aware_depth {
namespace {

constexpr double kPi = 3.14159265358979323846;
const char* const kOperationNames[] = {"vignetting", "blur",   "motion_blur", "noise",
                                       "white_balance", "colour", "gamma",      "jpeg"};
constexpr int kOperationCount = 8;

double* probabilityOf(PhotometricOptions& o, int i) {
  double* p[kOperationCount] = {&o.p_vignetting,    &o.p_blur,   &o.p_motion_blur, &o.p_noise,
                                &o.p_white_balance, &o.p_colour, &o.p_gamma,       &o.p_jpeg};
  return p[i];
}

void clamp01(cv::Mat& f) { cv::min(cv::max(f, 0.0), 1.0, f); }

/// Normalised line kernel of `length` px at angle `theta`, sampled with bilinear weights (odd size).
cv::Mat motionKernel(double length, double theta) {
  const int half = static_cast<int>(std::ceil(length / 2.0));
  const int size = 2 * half + 1;
  cv::Mat k = cv::Mat::zeros(size, size, CV_32FC1);
  const int samples = static_cast<int>(std::ceil(length * 4.0)) + 1;
  for (int i = 0; i < samples; ++i) {
    const double t = (static_cast<double>(i) / (samples - 1) - 0.5) * length;
    const double x = half + t * std::cos(theta), y = half + t * std::sin(theta);
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        const int xx = x0 + dx, yy = y0 + dy;
        if (xx < 0 || yy < 0 || xx >= size || yy >= size) continue;
        k.at<float>(yy, xx) += static_cast<float>((dx ? fx : 1 - fx) * (dy ? fy : 1 - fy));
      }
    }
  }
  k /= cv::sum(k)[0];
  return k;
}

}  // namespace

const char* const* PhotometricOptions::operationNames(int* count) {
  *count = kOperationCount;
  return kOperationNames;
}

void PhotometricOptions::setOperations(const std::string& list) {
  enabled = true;
  if (list == "all") return;
  bool keep[kOperationCount] = {};
  std::stringstream s(list);
  std::string name;
  while (std::getline(s, name, ',')) {
    int found = -1;
    for (int i = 0; i < kOperationCount; ++i) {
      if (name == kOperationNames[i]) found = i;
    }
    if (found < 0) {
      std::string names;
      for (int i = 0; i < kOperationCount; ++i) names += std::string(i ? ", " : "") + kOperationNames[i];
      throw InputError("photometric augmentation: unknown operation '" + name + "' (expected all or a comma "
                       "list of " + names + ")");
    }
    keep[found] = true;
  }
  for (int i = 0; i < kOperationCount; ++i) {
    if (!keep[i]) *probabilityOf(*this, i) = 0.0;
  }
}

void PhotometricOptions::check() const {
  auto bad = [](const std::string& m) { throw InputError("photometric augmentation: " + m); };
  PhotometricOptions copy = *this;
  for (int i = 0; i < kOperationCount; ++i) {
    const double p = *probabilityOf(copy, i);
    if (!(p >= 0 && p <= 1)) bad(std::string("probability of ") + kOperationNames[i] + " must be in [0, 1]");
  }
  for (double v : {vignetting, blur_sigma_px, motion_px, shot_noise, read_noise, white_balance, brightness,
                   contrast, saturation, hue_deg, gamma}) {
    if (!(std::isfinite(v) && v >= 0)) bad("strengths must be finite and >= 0");
  }
  if (vignetting > 1 || white_balance >= 1 || contrast >= 1 || saturation > 1) {
    bad("vignetting and saturation must be <= 1, white balance and contrast < 1");
  }
  if (!(jpeg_quality_min >= 1 && jpeg_quality_min <= jpeg_quality_max && jpeg_quality_max <= 100)) {
    bad("JPEG qualities must satisfy 1 <= min <= max <= 100");
  }
}

nlohmann::json PhotometricOptions::toJson() const {
  nlohmann::json j;
  j["enabled"] = enabled;
  PhotometricOptions copy = *this;
  nlohmann::json p;
  for (int i = 0; i < kOperationCount; ++i) p[kOperationNames[i]] = *probabilityOf(copy, i);
  j["probability"] = p;
  j["strength"] = {{"vignetting", vignetting},       {"blur_sigma_px", blur_sigma_px},
                   {"motion_px", motion_px},         {"shot_noise", shot_noise},
                   {"read_noise", read_noise},       {"white_balance", white_balance},
                   {"brightness", brightness},       {"contrast", contrast},
                   {"saturation", saturation},       {"hue_deg", hue_deg},
                   {"gamma", gamma},                 {"jpeg_quality", {jpeg_quality_min, jpeg_quality_max}}};
  return j;
}

cv::Mat photometricAugment(const cv::Mat& rgb, const PhotometricOptions& o, std::uint64_t key) {
  if (rgb.empty() || rgb.type() != CV_8UC3) {
    throw InputError("image to augment photometrically " +
                     std::string(rgb.empty() ? "is empty" : "has type " + matTypeName(rgb.type())) +
                     " (expected CV_8UC3, R G B)");
  }
  if (!o.enabled) return rgb;
  std::mt19937_64 rng(key);
  // Every draw below is taken unconditionally (fixed count per call), so one operation's switch never
  // shifts another's values.
  auto on = [&](double p) { return unitDraw(rng) < p; };
  const bool do_vig = on(o.p_vignetting);
  const double vig = uniformDraw(rng, 0.0, o.vignetting);
  const bool do_blur = on(o.p_blur);
  const double blur_sigma = uniformDraw(rng, std::min(0.3, o.blur_sigma_px), o.blur_sigma_px);
  const bool do_motion = on(o.p_motion_blur);
  const double motion_len = uniformDraw(rng, std::min(3.0, o.motion_px), o.motion_px);
  const double motion_theta = uniformDraw(rng, 0.0, kPi);
  const bool do_noise = on(o.p_noise);
  const double shot = uniformDraw(rng, 0.0, o.shot_noise);
  const double read = uniformDraw(rng, 0.0, o.read_noise);
  const std::uint64_t noise_key = rng();
  const bool do_wb = on(o.p_white_balance);
  const double gain_r = uniformDraw(rng, 1.0 - o.white_balance, 1.0 + o.white_balance);
  const double gain_b = uniformDraw(rng, 1.0 - o.white_balance, 1.0 + o.white_balance);
  const bool do_colour = on(o.p_colour);
  const double bright = uniformDraw(rng, -o.brightness, o.brightness);
  const double contrast = uniformDraw(rng, 1.0 - o.contrast, 1.0 + o.contrast);
  const double sat = uniformDraw(rng, 1.0 - o.saturation, 1.0 + o.saturation);
  const double hue = uniformDraw(rng, -o.hue_deg, o.hue_deg);
  const bool do_gamma = on(o.p_gamma);
  const double log_g = uniformDraw(rng, -std::log1p(o.gamma), std::log1p(o.gamma));
  const bool do_jpeg = on(o.p_jpeg);
  const int quality = o.jpeg_quality_min +
                      static_cast<int>(indexDraw(rng, static_cast<std::uint64_t>(o.jpeg_quality_max - o.jpeg_quality_min + 1)));

  cv::Mat f;
  rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
  if (do_vig && vig > 0) {
    const double cx = 0.5 * (f.cols - 1), cy = 0.5 * (f.rows - 1);
    const double r2max = cx * cx + cy * cy;
    for (int v = 0; v < f.rows; ++v) {
      cv::Vec3f* row = f.ptr<cv::Vec3f>(v);
      for (int u = 0; u < f.cols; ++u) {
        const double r2 = ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / std::max(1.0, r2max);
        row[u] *= static_cast<float>(1.0 - vig * r2);
      }
    }
  }
  if (do_blur && blur_sigma > 0) cv::GaussianBlur(f, f, cv::Size(0, 0), blur_sigma, blur_sigma, cv::BORDER_REFLECT);
  if (do_motion && motion_len >= 1) {
    cv::filter2D(f, f, -1, motionKernel(motion_len, motion_theta), cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  }
  if (do_noise && (shot > 0 || read > 0)) {
    std::mt19937_64 nrng(noise_key);
    for (int v = 0; v < f.rows; ++v) {
      float* row = f.ptr<float>(v);
      const int n = f.cols * 3;
      for (int i = 0; i < n; i += 2) {
        // Box-Muller: two standard normals from two uniform draws (1 - u keeps the log finite).
        const double u1 = 1.0 - unitDraw(nrng), u2 = unitDraw(nrng);
        const double r = std::sqrt(-2.0 * std::log(u1));
        const double z[2] = {r * std::cos(2 * kPi * u2), r * std::sin(2 * kPi * u2)};
        for (int k = 0; k < 2 && i + k < n; ++k) {
          const double intensity = std::max(0.0, static_cast<double>(row[i + k]));
          row[i + k] += static_cast<float>(z[k] * std::sqrt(shot * intensity + read * read));
        }
      }
    }
    clamp01(f);
  }
  if (do_wb) {
    f = f.mul(cv::Scalar(gain_r, 1.0, gain_b));
    clamp01(f);
  }
  if (do_colour) {
    const cv::Scalar mean = cv::mean(f);
    const double m = (mean[0] + mean[1] + mean[2]) / 3.0;
    f.convertTo(f, CV_32FC3, contrast, (1.0 - contrast) * m + bright);
    clamp01(f);
    cv::Mat hsv;
    cv::cvtColor(f, hsv, cv::COLOR_RGB2HSV);  // float: H in [0, 360), S, V in [0, 1]
    for (int v = 0; v < hsv.rows; ++v) {
      cv::Vec3f* row = hsv.ptr<cv::Vec3f>(v);
      for (int u = 0; u < hsv.cols; ++u) {
        float h = row[u][0] + static_cast<float>(hue);
        if (h < 0) h += 360.0f;
        if (h >= 360.0f) h -= 360.0f;
        row[u][0] = h;
        row[u][1] = std::min(1.0f, row[u][1] * static_cast<float>(sat));
      }
    }
    cv::cvtColor(hsv, f, cv::COLOR_HSV2RGB);
    clamp01(f);
  }
  if (do_gamma) cv::pow(f, std::exp(log_g), f);
  cv::Mat out;
  f.convertTo(out, CV_8UC3, 255.0);  // rounds and saturates
  if (do_jpeg) {
    std::vector<unsigned char> bytes;
    cv::Mat bgr;
    cv::cvtColor(out, bgr, cv::COLOR_RGB2BGR);
    cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
    cv::cvtColor(cv::imdecode(bytes, cv::IMREAD_COLOR), out, cv::COLOR_BGR2RGB);
  }
  return out;
}

}  // namespace pose_aware_depth
