#pragma once
// The floor alignment over time (floor_alignment.h gives one per frame): the nodelet and bag-eval feed
// each accepted fit and use the pooled alignment, so a camera's scale does not flicker with the
// per-frame fit's noise.
//
// Two poolings, both with time constant tau = smoothing_s:
//  - lowpass: first-order low-pass of ln(scale) (and of the shift, same gain): each accepted fit moves
//    the state by k = 1 - exp(-dt / tau) of the way, dt = time since the previous fit. A step is
//    followed to 63 % within tau, 95 % within 3 tau; per-frame noise is divided by about
//    sqrt((2 - k) / k) (10 Hz, tau = 1 s: by 4.5), but every outlier moves it.
//  - median: a robust estimate over the evidence of the last 3 tau (the low-pass's 95 % time): the
//    weighted median of ln(scale) and, separately, of the shift of the fits in that window, each
//    weighted by its supporting pixels. An outlier frame (a wall fitted as floor) moves it not at all
//    while it is a minority; a step is followed once it holds half the window's weight (1.5 tau at a
//    steady rate); on a static camera it changes only when the median sample changes.
// tau <= 0: no pooling (each fit as it is). The first fit, a dt <= 0 (time went back: a bag
// restarted) or a gap longer than reset_gap_s resets the state to the new fit.
//
// Core only (std).
#include <deque>
#include <string>

#include "pose_aware_depth/core/outputs/depth_output.h"

namespace pose_aware_depth {

enum class AlignmentPooling { kLowPass, kMedian };
const char* alignmentPoolingName(AlignmentPooling p);            ///< "lowpass", "median"
AlignmentPooling parseAlignmentPooling(const std::string& name);  ///< InputError naming both

class AlignmentFilter {
 public:
  explicit AlignmentFilter(double smoothing_s = 1.0, double reset_gap_s = 5.0,
                           AlignmentPooling pooling = AlignmentPooling::kLowPass);
  /// Feeds a fit at time stamp_s (s) with its evidence (weight > 0, e.g. supporting pixels; the
  /// low-pass ignores it) and returns the pooled alignment.
  DepthAlignment update(const DepthAlignment& fit, double stamp_s, double weight = 1.0);
  bool initialised() const { return initialised_; }
  /// The pooled alignment (identity before the first update).
  DepthAlignment current() const;
  double lastStamp() const { return last_stamp_; }
  void reset();
  /// A new time constant (s, finite; <= 0: none) from the next update on; the state is kept.
  void setSmoothing(double smoothing_s);
  double smoothing() const { return smoothing_s_; }
  /// A new pooling from the next update on; the state restarts from the next fit.
  void setPooling(AlignmentPooling pooling);
  AlignmentPooling pooling() const { return pooling_; }

 private:
  struct Sample {
    double stamp_s, log_scale, shift, weight;
  };
  double smoothing_s_;
  double reset_gap_s_;
  AlignmentPooling pooling_;
  bool initialised_ = false;
  double log_scale_ = 0.0;
  double shift_ = 0.0;
  double last_stamp_ = 0.0;
  std::deque<Sample> window_;  // median pooling: the fits of the last 3 tau
};

}  // namespace pose_aware_depth
