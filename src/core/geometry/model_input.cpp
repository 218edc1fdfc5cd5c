#include "pose_aware_depth/core/geometry/model_input.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/geometry/cpp_encoder.h"
#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace {
bool sameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy && a.width == b.width &&
         a.height == b.height;
}

// Area (box) shrink by an integer factor f in both axes, 8-bit, 3 channels: each output pixel is the
// rounded mean of its f x f source block, which is what INTER_AREA computes for such a factor (ties
// may round the other way, so values differ from OpenCV's by at most one level). OpenCV's generic
// area path takes 4x longer at the nodelet's common 640x480 -> 160x120; this loop auto-vectorises.
// kF > 0: the factor as a compile-time constant, so the divisions become multiplications (the common
// factors 2, 3, 4, 6, 8); kF == 0: any factor f, with runtime divisions.
template <int kF>
void boxShrinkImpl(const cv::Mat& src, int f_runtime, cv::Mat& dst) {
  const int f = kF > 0 ? kF : f_runtime;
  const int w = src.cols / f, h = src.rows / f;
  dst.create(h, w, CV_8UC3);
  const int n = src.cols * 3;
  std::vector<std::uint16_t> acc(static_cast<std::size_t>(n));  // f * f * 255 fits for f <= 16
  const std::uint32_t area = static_cast<std::uint32_t>(f * f), half = area / 2;
  for (int v = 0; v < h; ++v) {
    const unsigned char* p = src.ptr<unsigned char>(v * f);
    for (int i = 0; i < n; ++i) acc[i] = p[i];
    for (int r = 1; r < f; ++r) {
      p = src.ptr<unsigned char>(v * f + r);
      for (int i = 0; i < n; ++i) acc[i] = static_cast<std::uint16_t>(acc[i] + p[i]);
    }
    unsigned char* o = dst.ptr<unsigned char>(v);
    for (int u = 0; u < w; ++u) {
      const std::uint16_t* a = &acc[static_cast<std::size_t>(u) * f * 3];
      std::uint32_t s0 = 0, s1 = 0, s2 = 0;
      for (int k = 0; k < f; ++k) {
        s0 += a[3 * k];
        s1 += a[3 * k + 1];
        s2 += a[3 * k + 2];
      }
      o[3 * u] = static_cast<unsigned char>((s0 + half) / area);
      o[3 * u + 1] = static_cast<unsigned char>((s1 + half) / area);
      o[3 * u + 2] = static_cast<unsigned char>((s2 + half) / area);
    }
  }
}

void boxShrink(const cv::Mat& src, int f, cv::Mat& dst) {
  switch (f) {
    case 2: return boxShrinkImpl<2>(src, f, dst);
    case 3: return boxShrinkImpl<3>(src, f, dst);
    case 4: return boxShrinkImpl<4>(src, f, dst);
    case 6: return boxShrinkImpl<6>(src, f, dst);
    case 8: return boxShrinkImpl<8>(src, f, dst);
    default: return boxShrinkImpl<0>(src, f, dst);
  }
}

/// The integer factor f with src = f * dst in both axes, or 0.
int integerShrinkFactor(const cv::Size& src, const cv::Size& dst) {
  if (dst.width <= 0 || dst.height <= 0 || src.width % dst.width != 0 || src.height % dst.height != 0) return 0;
  const int f = src.width / dst.width;
  return (f >= 2 && f <= 16 && src.height / dst.height == f) ? f : 0;
}

void checkSpec(const ModelInputSpec& spec) {
  if (spec.width <= 0 || spec.height <= 0) {
    std::ostringstream s;
    s << "model input size " << spec.width << "x" << spec.height << " must be positive";
    throw InputError(s.str());
  }
  if (spec.size_multiple < 0 || (spec.size_multiple > 0 && (spec.width % spec.size_multiple != 0 ||
                                                            spec.height % spec.size_multiple != 0))) {
    std::ostringstream s;
    s << "model input size " << spec.width << "x" << spec.height << " does not divide by the size multiple "
      << spec.size_multiple;
    throw InputError(s.str());
  }
}
}  // namespace

ModelGeometry modelGeometry(const CameraIntrinsics& source, const ModelInputSpec& spec) {
  checkSpec(spec);
  source.validate("source camera intrinsics");
  ModelGeometry g;
  g.source = source;
  g.width = spec.width;
  g.height = spec.height;
  if (spec.size_multiple > 0) {
    const int m = spec.size_multiple;
    const double s = std::min(static_cast<double>(spec.width) / source.width,
                              static_cast<double>(spec.height) / source.height);
    g.width = std::max(m, static_cast<int>(std::floor(source.width * s / m + 1e-9)) * m);
    g.height = std::max(m, static_cast<int>(std::floor(source.height * s / m + 1e-9)) * m);
  }
  g.crop = centreCropToAspect(source.width, source.height, g.width, g.height);
  g.model = source.cropped(g.crop).resized(g.width, g.height);
  return g;
}

void ModelInputSpec::setMeanStd(const double mean[3], const double sd[3]) {
  for (int c = 0; c < 3; ++c) {
    if (!(std::isfinite(mean[c]) && std::isfinite(sd[c]) && sd[c] > 0)) {
      throw InputError("model input: mean must be finite and std positive for each of r, g, b");
    }
    rgb_scale[c] = static_cast<float>(1.0 / (255.0 * sd[c]));
    rgb_offset[c] = static_cast<float>(-mean[c] / sd[c]);
  }
}

struct ModelInputBuilder::EncoderCache {
  CameraIntrinsics model;
  std::unique_ptr<CppEncoder> encoder;
};

ModelInputBuilder::ModelInputBuilder(const ModelInputSpec& spec)
    : spec_(spec), cache_(new EncoderCache) {
  checkSpec(spec);
}

ModelInputBuilder::~ModelInputBuilder() = default;

std::size_t ModelInputBuilder::floatCount() const {
  return static_cast<std::size_t>(channelsForEncoding(spec_.encoding)) * spec_.width * spec_.height;
}

bool ModelInputBuilder::build(const cv::Mat& rgb, const CameraIntrinsics& source,
                              const CameraPose* pose, float* dst) {
  geometry_ = modelGeometry(source, spec_);
  const std::size_t plane = static_cast<std::size_t>(geometry_.width) * geometry_.height;
  const int mw = geometry_.width, mh = geometry_.height;
  float* out = dst;
  if (encodingUsesRgb(spec_.encoding)) {
    if (rgb.empty() || rgb.type() != CV_8UC3 || rgb.cols != source.width || rgb.rows != source.height) {
      std::ostringstream s;
      s << "model input: the colour image must be 8-bit 3-channel RGB of " << source.width << "x"
        << source.height << " (its camera intrinsics' size); got "
        << (rgb.empty() ? std::string("an empty image")
                        : std::to_string(rgb.cols) + "x" + std::to_string(rgb.rows) + " with " +
                              std::to_string(rgb.channels()) + " channel(s) of depth " +
                              std::to_string(rgb.depth()));
      throw InputError(s.str());
    }
    const cv::Mat cropped = rgb(cv::Rect(geometry_.crop.x, geometry_.crop.y, geometry_.crop.width,
                                         geometry_.crop.height));
    const bool shrinking = mw < cropped.cols || mh < cropped.rows;
    const int factor = integerShrinkFactor(cropped.size(), cv::Size(mw, mh));
    // `scaled` may view the caller's image; resized_ never does, so a later resize into resized_
    // cannot write into a caller's buffer.
    cv::Mat scaled = cropped;
    if (cropped.cols != mw || cropped.rows != mh) {
      if (factor > 0) {
        boxShrink(cropped, factor, resized_);
      } else {
        // INTER_AREA anti-aliases when shrinking; both are pixel-centre aligned (CONVENTIONS.md).
        cv::resize(cropped, resized_, cv::Size(mw, mh), 0, 0,
                   shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
      }
      scaled = resized_;
    }
    const float sr = spec_.rgb_scale[0], sg = spec_.rgb_scale[1], sb = spec_.rgb_scale[2];
    const float orr = spec_.rgb_offset[0], og = spec_.rgb_offset[1], ob = spec_.rgb_offset[2];
    float* r = out;
    float* g = out + plane;
    float* b = out + 2 * plane;
    for (int v = 0; v < mh; ++v) {
      const unsigned char* p = scaled.ptr<unsigned char>(v);
      const std::size_t row = static_cast<std::size_t>(v) * mw;
      for (int u = 0; u < mw; ++u) {
        r[row + u] = p[3 * u] * sr + orr;
        g[row + u] = p[3 * u + 1] * sg + og;
        b[row + u] = p[3 * u + 2] * sb + ob;
      }
    }
    out += 3 * plane;
  }
  if (!encodingUsesPose(spec_.encoding)) return false;
  if (pose == nullptr) {
    throw InputError(std::string("model input: a model with pose encoding '") +
                     poseEncodingName(spec_.encoding) +
                     "' needs a camera pose (pitch, roll, height): provide one (IMU, tf, fixed or "
                     "predicted) or use an RGB-only model");
  }
  if (!cache_->encoder || !sameIntrinsics(cache_->model, geometry_.model)) {
    CppEncoderOptions o;
    o.variant = spec_.encoding == PoseEncoding::kClip    ? CppVariant::kClip
                : spec_.encoding == PoseEncoding::kNaive ? CppVariant::kNaive
                                                         : CppVariant::kAtan;
    o.ceiling_m = spec_.ceiling_m;
    o.clip_tau_m = spec_.clip_tau_m;
    cache_->encoder.reset(new CppEncoder(geometry_.model, o));
    cache_->model = geometry_.model;
  }
  const CppEncoder& enc = *cache_->encoder;
  const CppEncodeStatus st = enc.encodeInto(*pose, out, enc.floatCount());
  return st.outside_room;
}

cv::Mat depthToModel(const cv::Mat& depth, const ModelGeometry& geometry, int width, int height) {
  if (depth.type() != CV_32FC1 || depth.cols != geometry.source.width ||
      depth.rows != geometry.source.height) {
    std::ostringstream s;
    s << "depth image must be 32-bit float, one channel, " << geometry.source.width << "x"
      << geometry.source.height << "; got " << depth.cols << "x" << depth.rows << " type " << depth.type();
    throw InputError(s.str());
  }
  const cv::Mat cropped =
      depth(cv::Rect(geometry.crop.x, geometry.crop.y, geometry.crop.width, geometry.crop.height));
  if (cropped.cols == width && cropped.rows == height) return cropped.clone();
  cv::Mat out;
  cv::resize(cropped, out, cv::Size(width, height), 0, 0, cv::INTER_NEAREST_EXACT);
  return out;
}

cv::Mat depthToSource(const cv::Mat& model_depth, const ModelGeometry& geometry) {
  if (model_depth.type() != CV_32FC1 || model_depth.empty()) {
    throw InputError("predicted depth must be a non-empty 32-bit float, one-channel image");
  }
  cv::Mat out(geometry.source.height, geometry.source.width, CV_32FC1);
  const cv::Rect crop(geometry.crop.x, geometry.crop.y, geometry.crop.width, geometry.crop.height);
  // NaN only outside the crop: filling the whole image first would write every pixel twice.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (crop.y > 0) out.rowRange(0, crop.y).setTo(nan);
  if (crop.y + crop.height < out.rows) out.rowRange(crop.y + crop.height, out.rows).setTo(nan);
  if (crop.x > 0) out(cv::Rect(0, crop.y, crop.x, crop.height)).setTo(nan);
  if (crop.x + crop.width < out.cols) {
    out(cv::Rect(crop.x + crop.width, crop.y, out.cols - crop.x - crop.width, crop.height)).setTo(nan);
  }
  cv::Mat roi = out(crop);
  if (model_depth.cols == roi.cols && model_depth.rows == roi.rows) {
    model_depth.copyTo(roi);
  } else {
    // Bilinear for the network's output: it is dense and smooth (no invalid holes to protect), and
    // nearest would print the model's pixel blocks onto the full-resolution map.
    cv::resize(model_depth, roi, roi.size(), 0, 0, cv::INTER_LINEAR);
  }
  return out;
}

}  // namespace pose_aware_depth
