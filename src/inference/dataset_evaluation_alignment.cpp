// The evaluation's alignment modes (none, median, lsq, floor, floor_scale): their names and descriptions, and the
// depth of one frame after its alignment (dataset_evaluation.h).
#include <limits>
#include <string>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/dataset_evaluation.h"

namespace pose_aware_depth {

// ---- alignment -------------------------------------------------------------------------------------

const char* evalAlignmentName(EvalAlignment a) {
  switch (a) {
    case EvalAlignment::kNone: return "none";
    case EvalAlignment::kMedian: return "median";
    case EvalAlignment::kLeastSquares: return "lsq";
    case EvalAlignment::kFloor: return "floor";
    case EvalAlignment::kFloorScale: return "floor_scale";
  }
  return "?";
}

EvalAlignment parseEvalAlignment(const std::string& name) {
  if (name == "none") return EvalAlignment::kNone;
  if (name == "median") return EvalAlignment::kMedian;
  if (name == "lsq") return EvalAlignment::kLeastSquares;
  if (name == "floor") return EvalAlignment::kFloor;
  if (name == "floor_scale") return EvalAlignment::kFloorScale;
  throw InputError("alignment '" + name + "' is not one of none, median, lsq, floor, floor_scale");
}

std::string evalAlignmentDescription(EvalAlignment a, DepthOutputKind kind) {
  const bool inverse = kind == DepthOutputKind::kRelativeInverseDepth;
  switch (a) {
    case EvalAlignment::kNone:
      return isRelative(kind) ? std::string("no alignment: the relative output taken as metres (") +
                                    (inverse ? "1 / raw" : "raw") + "), a figure without meaning for deployment"
                              : "no alignment: the model's metric output as it is";
    case EvalAlignment::kMedian:
      return std::string("per-image oracle alignment from the ground truth (") +
             (inverse ? "median and mean absolute deviation of inverse depth matched" : "median scaling of depth") +
             "): it measures structure only, not a deployable figure";
    case EvalAlignment::kLeastSquares:
      return std::string("per-image oracle alignment from the ground truth (least squares, ") +
             (inverse ? "scale and shift in inverse depth" : "scale in depth") +
             "): it measures structure only, not a deployable figure";
    case EvalAlignment::kFloor:
      return std::string("floor alignment from the pose prior given to the model (") +
             (inverse ? "scale and shift in inverse depth" : "scale in depth") +
             "), no ground truth: a deployment figure; refused frames are uncovered";
    case EvalAlignment::kFloorScale:
      return "scale correction of the metric output from the pose prior's floor where the fit is strong "
             "(floor_scale guard), else the model's own scale; no ground truth: a deployment figure";
  }
  return "";
}

FloorAlignmentOptions floorOptionsFor(const ModelContract& contract) {
  FloorAlignmentOptions o;
  o.min_depth_m = contract.depth_min_m;
  o.max_depth_m = contract.depth_max_m;
  return o;
}

cv::Mat alignedDepth(const cv::Mat& raw_model, const ModelGeometry& geometry, const ModelContract& c,
                     EvalAlignment mode, const cv::Mat& gt, const CameraPose& prior,
                     const FloorAlignmentOptions& floor_options, FrameAlignment* outcome,
                     const FloorScaleGuard& guard) {
  FrameAlignment local;
  FrameAlignment& o = outcome ? *outcome : local;
  o = FrameAlignment();
  const DepthOutputKind kind = c.output_kind;
  auto uncovered = [&] {
    o.refused = true;
    return cv::Mat(geometry.source.height, geometry.source.width, CV_32FC1,
                   cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  };
  if (mode == EvalAlignment::kMedian || mode == EvalAlignment::kLeastSquares) {
    const cv::Mat raw_source = depthToSource(raw_model, geometry);
    if (!oracleAlignment(raw_source, gt, kind,
                         mode == EvalAlignment::kMedian ? OracleAlignment::kMedian : OracleAlignment::kLeastSquares,
                         c.depth_min_m, c.depth_max_m, &o.alignment, &o.reason, &o.no_ground_truth)) {
      return uncovered();
    }
    return applyDepthAlignment(raw_source, kind, o.alignment, c.depth_min_m, c.depth_max_m);
  }
  if (mode == EvalAlignment::kFloor) {
    o.floor = alignToFloor(raw_model, geometry.model, prior, kind, floor_options);
    if (!o.floor.ok) {
      o.reason = o.floor.reason;
      return uncovered();
    }
    o.alignment = o.floor.alignment;
  }
  if (mode == EvalAlignment::kFloorScale) {
    if (isRelative(kind)) {
      throw InputError(std::string("floor_scale corrects metric_depth outputs only; this model outputs ") +
                       depthOutputKindName(kind) + ": use floor (for relative_depth and relative_inverse_depth)");
    }
    o.floor = alignToFloor(raw_model, geometry.model, prior, kind, floor_options);
    o.scale_guard = decideFloorScale(o.floor, static_cast<int>(raw_model.total()), guard);
    o.alignment = o.scale_guard.alignment;
  }
  return depthToSource(applyDepthAlignment(raw_model, kind, o.alignment, c.depth_min_m, c.depth_max_m), geometry);
}

}  // namespace pose_aware_depth
