#include "pose_aware_depth/core/floor/alignment_filter.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

namespace {

// The weighted median of values: the smallest v whose cumulative weight reaches half the total.
double weightedMedian(std::vector<std::pair<double, double>> vw) {
  std::sort(vw.begin(), vw.end());
  double total = 0;
  for (const auto& p : vw) total += p.second;
  double acc = 0;
  for (const auto& p : vw) {
    acc += p.second;
    if (acc >= 0.5 * total) return p.first;
  }
  return vw.back().first;
}

void checkSmoothing(double smoothing_s) {
  if (!std::isfinite(smoothing_s)) throw InputError("align_smoothing_s must be finite (seconds; 0: no smoothing)");
}

}  // namespace

const char* alignmentPoolingName(AlignmentPooling p) {
  return p == AlignmentPooling::kMedian ? "median" : "lowpass";
}

AlignmentPooling parseAlignmentPooling(const std::string& name) {
  if (name == "lowpass") return AlignmentPooling::kLowPass;
  if (name == "median") return AlignmentPooling::kMedian;
  throw InputError("align_pooling '" + name + "' is not one of lowpass, median");
}

AlignmentFilter::AlignmentFilter(double smoothing_s, double reset_gap_s, AlignmentPooling pooling)
    : smoothing_s_(smoothing_s), reset_gap_s_(reset_gap_s), pooling_(pooling) {
  checkSmoothing(smoothing_s);
}

void AlignmentFilter::setSmoothing(double smoothing_s) {
  checkSmoothing(smoothing_s);
  smoothing_s_ = smoothing_s;
}

void AlignmentFilter::setPooling(AlignmentPooling pooling) {
  if (pooling != pooling_) reset();
  pooling_ = pooling;
}

void AlignmentFilter::reset() {
  initialised_ = false;
  window_.clear();
}

DepthAlignment AlignmentFilter::update(const DepthAlignment& fit, double stamp_s, double weight) {
  if (!(fit.scale > 0) || !std::isfinite(fit.scale) || !std::isfinite(fit.shift)) {
    throw InputError("alignment filter: the fit must have a positive finite scale");
  }
  if (!(weight > 0) || !std::isfinite(weight)) throw InputError("alignment filter: the weight must be positive");
  const double dt = stamp_s - last_stamp_;
  const bool restart = !initialised_ || !(dt > 0) || dt > reset_gap_s_ || !(smoothing_s_ > 0);
  if (restart) window_.clear();
  if (pooling_ == AlignmentPooling::kMedian) {
    window_.push_back({stamp_s, std::log(fit.scale), fit.shift, weight});
    while (!window_.empty() && window_.front().stamp_s < stamp_s - 3.0 * smoothing_s_) window_.pop_front();
    std::vector<std::pair<double, double>> ls, sh;
    for (const Sample& s : window_) {
      ls.emplace_back(s.log_scale, s.weight);
      sh.emplace_back(s.shift, s.weight);
    }
    log_scale_ = weightedMedian(ls);
    shift_ = weightedMedian(sh);
  } else if (restart) {
    log_scale_ = std::log(fit.scale);
    shift_ = fit.shift;
  } else {
    const double k = 1.0 - std::exp(-dt / smoothing_s_);
    log_scale_ += k * (std::log(fit.scale) - log_scale_);
    shift_ += k * (fit.shift - shift_);
  }
  initialised_ = true;
  last_stamp_ = stamp_s;
  return current();
}

DepthAlignment AlignmentFilter::current() const {
  if (!initialised_) return identityAlignment();
  return DepthAlignment{std::exp(log_scale_), shift_};
}

}  // namespace pose_aware_depth
