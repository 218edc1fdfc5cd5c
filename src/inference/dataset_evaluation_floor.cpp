// The floor modes' per-frame diagnostics against the ground truth (`padepth eval --align floor |
// floor_scale`): what the fit did, which pixels it took for the floor against the true floor, and its
// scale against the least-squares oracle; and their summary over the run (dataset_evaluation.h).
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "dataset_evaluation_internal.h"
#include "pose_aware_depth/core/evaluation/floor_mask_agreement.h"

namespace pose_aware_depth {
namespace dataset_eval_internal {

namespace {

json finiteOrNull(double v) { return std::isfinite(v) ? json(v) : json(); }

double medianOf(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

json floorFrameDiagnostics(const FrameAlignment& fa, EvalAlignment mode, const cv::Mat& raw_model,
                           const ModelGeometry& geometry, const ModelContract& c, const cv::Mat& gt,
                           const CameraPose& truth, const cv::Mat& depth, double min_depth_m, double max_depth_m) {
  const FloorAlignmentResult& f = fa.floor;
  json j = {{"fit", f.ok ? "ok" : floorRefusalName(f.refusal)},
            {"support", f.support},
            {"band_support", f.band_support},
            {"candidates", f.candidates},
            {"min_support", f.min_support},
            {"residual_m", f.ok ? json(f.residual_m) : json()},
            {"residual_rel", f.ok ? json(f.residual_rel) : json()},
            {"tilt_deg", f.ok ? json(f.tilt_rad / kDeg) : json()}};
  if (!f.ok) j["reason"] = f.reason;
  if (f.ok) {
    j["fit_scale"] = f.alignment.scale;
    j["fit_shift"] = f.alignment.shift;
  }
  if (mode == EvalAlignment::kFloorScale) {
    j["floor_scale"] = floorScaleVerdictName(fa.scale_guard.verdict);
    if (!fa.scale_guard.applied) j["floor_scale_reason"] = fa.scale_guard.reason;
  }
  // The pixels taken for the floor against the true floor, at the model's size.
  const cv::Mat gt_model = depthToModel(gt, geometry, geometry.width, geometry.height);
  cv::Mat floor;
  const FloorMaskAgreement a = floorMaskAgreement(f.support_mask, gt_model, geometry.model, truth, 0.01, &floor);
  j["floor_mask"] = {{"floor_fraction", a.floor_fraction},
                     {"precision", finiteOrNull(a.precision)},
                     {"recall", finiteOrNull(a.recall)}};
  if (c.output_kind == DepthOutputKind::kMetricDepth) {
    // The model's own floor against the rest of its view: median ln(true / predicted depth) on the true
    // floor and on the other scored pixels (a floor fit is only as good as the first is like the second).
    std::vector<double> on, off;
    for (int i = 0; i < static_cast<int>(gt_model.total()); ++i) {
      const float g = gt_model.at<float>(i), z = raw_model.at<float>(i);
      if (!(std::isfinite(g) && g >= min_depth_m && g <= max_depth_m && z > 0)) continue;
      (floor.data[i] ? on : off).push_back(std::log(g / z));
    }
    j["model_log_error"] = {{"floor", finiteOrNull(medianOf(on))}, {"elsewhere", finiteOrNull(medianOf(off))}};
  }
  // The aligned depth against the least-squares oracle's: median ln ratio over the scored pixels.
  DepthAlignment lsq;
  const cv::Mat raw_source = depthToSource(raw_model, geometry);
  if (!fa.refused && oracleAlignment(raw_source, gt, c.output_kind, OracleAlignment::kLeastSquares, c.depth_min_m,
                                     c.depth_max_m, &lsq)) {
    const cv::Mat z_lsq = applyDepthAlignment(raw_source, c.output_kind, lsq, c.depth_min_m, c.depth_max_m);
    std::vector<double> lr;
    for (int i = 0; i < static_cast<int>(gt.total()); ++i) {
      const float g = gt.at<float>(i), z = depth.at<float>(i), zl = z_lsq.at<float>(i);
      if (std::isfinite(g) && g >= min_depth_m && g <= max_depth_m && z > 0 && zl > 0) lr.push_back(std::log(z / zl));
    }
    j["log_ratio_to_lsq"] = finiteOrNull(medianOf(lr));
  }
  return j;
}

void FloorDiagnosticsSummary::add(const json& d) {
  const bool ok = d["fit"] == "ok";
  ++fits[d["fit"].get<std::string>()];
  if (d.contains("floor_scale")) ++scale_verdicts[d["floor_scale"].get<std::string>()];
  const bool floor_in_view = d["floor_mask"]["floor_fraction"].get<double>() >= kFloorInView;
  floor_in_view_frames += floor_in_view;
  if (ok && !floor_in_view) ++accepted_without_floor;
  if (!ok && floor_in_view) ++refused_with_floor;
  if (ok && floor_in_view) {
    if (!d["floor_mask"]["precision"].is_null()) precision.push_back(d["floor_mask"]["precision"].get<double>());
    if (!d["floor_mask"]["recall"].is_null()) recall.push_back(d["floor_mask"]["recall"].get<double>());
  }
  if (d.contains("model_log_error")) {
    if (!d["model_log_error"]["floor"].is_null()) model_floor.push_back(d["model_log_error"]["floor"].get<double>());
    if (!d["model_log_error"]["elsewhere"].is_null()) {
      model_elsewhere.push_back(d["model_log_error"]["elsewhere"].get<double>());
    }
  }
  if (ok && d.contains("log_ratio_to_lsq") && !d["log_ratio_to_lsq"].is_null()) {
    log_ratio.push_back(d["log_ratio_to_lsq"].get<double>());
  }
}

json FloorDiagnosticsSummary::toJson() const {
  std::vector<double> a;
  for (double l : log_ratio) a.push_back(std::abs(l));
  auto within = [&](double t) {
    if (a.empty()) return json();
    return json(static_cast<double>(std::count_if(a.begin(), a.end(), [t](double x) { return x < t; })) / a.size());
  };
  json j = {{"floor_in_view_fraction", kFloorInView},
            {"fits", fits},
            {"frames_floor_in_view", floor_in_view_frames},
            {"accepted_without_floor_in_view", accepted_without_floor},
            {"refused_with_floor_in_view", refused_with_floor},
            {"median_floor_mask_precision", finiteOrNull(medianOf(precision))},
            {"median_floor_mask_recall", finiteOrNull(medianOf(recall))},
            {"median_abs_log_ratio_to_lsq", finiteOrNull(medianOf(a))},
            {"median_log_ratio_to_lsq", finiteOrNull(medianOf(log_ratio))},
            {"log_ratio_to_lsq_within", {{"0.05", within(0.05)}, {"0.1", within(0.1)}, {"0.2", within(0.2)}}}};
  if (!scale_verdicts.empty()) j["floor_scale"] = scale_verdicts;
  if (!model_floor.empty() || !model_elsewhere.empty()) {
    j["median_model_log_error"] = {{"floor", finiteOrNull(medianOf(model_floor))},
                                   {"elsewhere", finiteOrNull(medianOf(model_elsewhere))}};
  }
  return j;
}

}  // namespace dataset_eval_internal
}  // namespace pose_aware_depth
