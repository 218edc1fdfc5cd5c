#include "pose_aware_depth/core/floor/floor_scale_guard.h"

#include <cmath>
#include <sstream>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {

const char* floorScaleVerdictName(FloorScaleVerdict v) {
  switch (v) {
    case FloorScaleVerdict::kApplied: return "applied";
    case FloorScaleVerdict::kFitRefused: return "fit_refused";
    case FloorScaleVerdict::kWeakSupport: return "weak_support";
    case FloorScaleVerdict::kResidual: return "residual";
    case FloorScaleVerdict::kOutOfRange: return "out_of_range";
  }
  return "?";
}

void validateFloorScaleMinSupport(double fraction, const std::string& name) {
  if (!(fraction >= 0.0 && fraction <= 1.0)) {
    std::ostringstream o;
    o << name << " " << fraction << " must be in [0, 1]: the share of the image that must support a floor fit "
      << "before floor_scale applies it (default " << FloorScaleGuard{}.min_support_fraction << ")";
    throw InputError(o.str());
  }
}

FloorScaleDecision decideFloorScale(const FloorAlignmentResult& fit, int pixels, const FloorScaleGuard& g) {
  validateFloorScaleMinSupport(g.min_support_fraction, "floor_scale guard min_support_fraction");
  if (!(g.min_scale > 0 && g.max_scale >= g.min_scale && std::isfinite(g.max_scale) && g.max_residual_rel >= 0)) {
    throw InputError("floor_scale guard: need 0 < min_scale <= max_scale (finite) and max_residual_rel >= 0");
  }
  FloorScaleDecision d;
  std::ostringstream o;
  o.precision(3);
  if (!fit.ok) {
    d.verdict = FloorScaleVerdict::kFitRefused;
    o << "no floor fit (" << fit.reason << ")";
  } else if (fit.support < g.min_support_fraction * pixels) {
    d.verdict = FloorScaleVerdict::kWeakSupport;
    o << "the floor fit has " << fit.support << " supporting pixels, " << 100.0 * fit.support / pixels
      << " % of the image (need " << 100.0 * g.min_support_fraction << " %)";
  } else if (!(fit.residual_rel <= g.max_residual_rel)) {
    d.verdict = FloorScaleVerdict::kResidual;
    o << "the floor fit's residual " << fit.residual_rel << " exceeds " << g.max_residual_rel;
  } else if (!(fit.alignment.scale >= g.min_scale && fit.alignment.scale <= g.max_scale)) {
    d.verdict = FloorScaleVerdict::kOutOfRange;
    o << "the floor scale " << fit.alignment.scale << " lies outside [" << g.min_scale << ", " << g.max_scale
      << "]: a wrong prior or a surface that is not the floor, not a camera change";
  } else {
    d.applied = true;
    d.verdict = FloorScaleVerdict::kApplied;
    d.alignment = DepthAlignment{fit.alignment.scale, 0.0};
    return d;
  }
  d.reason = o.str() + "; the model's own scale is kept";
  return d;
}

}  // namespace pose_aware_depth
