#pragma once
// Scale correction of a metric model from the floor (`align: floor_scale`), with a guard: a metric
// model on a camera or in a domain it was not trained for may be off by a constant factor, and the
// floor fit (floor_alignment.h, kind metric_depth) measures it per frame. A weak fit must not make a
// good model worse, so the correction is applied only when the fit is strong; otherwise the frame keeps
// the model's own scale (never uncovered), and the decision says why.
//
// Strong means: the fit was accepted, at least min_support_fraction of the prediction's pixels support
// it, the RMS of ln(aligned depth / floor depth) over the support is at most max_residual_rel, and the
// scale lies in [min_scale, max_scale] (a factor outside it is a wrong prior or a floor that is not
// the floor, not a camera change). Defaults measured on generated sets with the shipped models
// (docs/FLOOR_ALIGNMENT.md): the shipped models predict the floor 7-24 % nearer than it is while the
// rest of their depth is unbiased, so a per-frame floor scale adds error; only the strongest fits
// (a tenth to a third of the frames) are allowed to correct. A 5 % support minimum cost the shipped
// default_cpp_pda 2.7 % on its own recipe's Natural test set; 8 % costs 0.8 %.
//
// Core only (std).
#include <string>

#include "pose_aware_depth/core/floor/floor_alignment.h"

namespace pose_aware_depth {

struct FloorScaleGuard {
  double min_scale = 0.5;               ///< correction factors outside [min, max] are not applied
  double max_scale = 2.0;
  /// supporting pixels / pixels of the prediction; the user's knob (nodelet floor_scale_min_support,
  /// padepth eval / bag-eval --floor-scale-min-support): the best value depends on model and camera
  double min_support_fraction = 0.08;
  double max_residual_rel = 0.05;       ///< RMS of ln(aligned / floor depth) over the support
};

/// Why a frame kept the model's scale ("applied" when it did not), for counting.
enum class FloorScaleVerdict { kApplied, kFitRefused, kWeakSupport, kResidual, kOutOfRange };
const char* floorScaleVerdictName(FloorScaleVerdict v);  ///< applied, fit_refused, weak_support, residual, out_of_range

struct FloorScaleDecision {
  bool applied = false;
  FloorScaleVerdict verdict = FloorScaleVerdict::kFitRefused;
  DepthAlignment alignment;  ///< the fit's scale when applied, else identity (the model's own scale)
  std::string reason;        ///< why the model's scale was kept (empty when applied)
};

/// Throws InputError naming `name` (the parameter or flag that set it) unless 0 <= fraction <= 1.
void validateFloorScaleMinSupport(double fraction, const std::string& name);

/// fit: alignToFloor on the metric model's output (kind metric_depth); pixels: the prediction's pixel
/// count (rows x cols). Throws InputError for an inconsistent guard (min_scale <= 0, min > max,
/// negative fraction or residual).
FloorScaleDecision decideFloorScale(const FloorAlignmentResult& fit, int pixels, const FloorScaleGuard& guard = {});

}  // namespace pose_aware_depth
