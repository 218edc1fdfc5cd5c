// The evaluation's Markdown report (DatasetEvalOutput::markdown): the run, the metrics table, the
// frame counts and the breakdown by the true pose.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "dataset_evaluation_internal.h"

namespace pose_aware_depth {
namespace dataset_eval_internal {

// ---- reporting -------------------------------------------------------------------------------------

json poseJson(const CameraPose& p) {
  return {{"pitch_deg", p.pitch / kDeg}, {"roll_deg", p.roll / kDeg}, {"height_m", p.height}};
}

namespace {

std::string fmt(double v, int decimals = 4) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string metricsRow(const std::string& name, const DepthErrorMetrics& m, double coverage) {
  return "| " + name + " | " + fmt(m.abs_rel) + " | " + fmt(m.sq_rel) + " | " + fmt(m.rmse) + " | " +
         fmt(m.rms_log) + " | " + fmt(m.delta1) + " | " + fmt(m.delta2) + " | " + fmt(m.delta3) + " | " +
         fmt(coverage) + " |\n";
}

std::string fileName(const std::string& path) { return fs::path(path).filename().string(); }

std::string fmtRange(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::string markdownReport(const EvalRun& run, const ModelContract& contract, const DepthMetricsResult& r,
                           const DepthMetricsResult* unaligned, const Baseline* baseline, const DepthMetricsResult* br,
                           const std::vector<std::string>& warnings) {
  std::ostringstream o;
  o << "# padepth eval: " << fileName(run.model_path) << "\n\n";
  for (const std::string& w : warnings) o << "**Warning:** " << w << "\n\n";
  o << "- model: `" << run.model_path << "` (" << contract.architecture << ", pose encoding "
    << poseEncodingName(contract.pose_encoding) << ", input " << contract.input_width << "x"
    << contract.input_height << ")\n";
  const json& training = contract.document.contains("training") ? contract.document["training"] : json();
  if (training.is_object()) {
    o << "- trained: mode " << training.value("mode", std::string("?"));
    if (training.contains("dataset") && training["dataset"].is_object() && training["dataset"].contains("id")) {
      o << ", dataset " << training["dataset"]["id"].dump();
    }
    o << "\n";
  } else {
    o << "- trained: no training record in the model's contract (untrained model?)\n";
  }
  o << "- data: `" << run.data_dir << "` (dataset id " << run.dataset_id << "), list `" << run.list_path << "`, "
    << run.frames_listed << " frames\n";
  if (run.pose_source == "predicted") {
    o << "- pose given to the model: predicted by `" << run.pose_model_path << "`; mean absolute error "
      << fmt(run.pose_err_pitch / std::max<std::size_t>(1, run.frames_listed) / kDeg, 2) << " deg pitch, "
      << fmt(run.pose_err_roll / std::max<std::size_t>(1, run.frames_listed) / kDeg, 2) << " deg roll, "
      << fmt(run.pose_err_height / std::max<std::size_t>(1, run.frames_listed), 3) << " m height\n";
  } else if (run.noise.any()) {
    o << "- pose given to the model: true pose + uniform noise in [-x, +x] with x = " << fmt(run.noise.pitch_rad / kDeg, 2)
      << " deg pitch, " << fmt(run.noise.roll_rad / kDeg, 2) << " deg roll, " << fmt(run.noise.height_m, 3)
      << " m height (seed " << run.noise.seed << ")\n";
  } else {
    o << "- pose given to the model: the true pose (frames.csv)\n";
  }
  if (!contract.usesPose()) {
    o << "  (this model takes no pose: the pose source does not change its output"
      << (run.align == EvalAlignment::kFloor ? "; the floor alignment uses it" : "") << ")\n";
  }
  if (contract.isRelative() || unaligned) {
    o << "- output: " << depthOutputKindName(contract.output_kind) << "; alignment `" << evalAlignmentName(run.align)
      << "`: " << evalAlignmentDescription(run.align, contract.output_kind) << "\n";
    if (unaligned) {
      o << "- frames without an alignment (their pixels are uncovered, see coverage): " << run.frames_refused << " of "
        << run.frames_listed << "\n";
    }
  }
  o << "- breakdown: by the TRUE " << poseAxisName(run.axis) << " (bins of "
    << (run.axis == PoseAxis::kPitch ? "10 deg" : run.axis == PoseAxis::kRoll ? "5 deg" : "0.1 m") << ")\n";
  o << "- evaluated: ground truth finite and within [" << fmtRange(run.depth_min_m) << ", "
    << fmtRange(run.depth_max_m) << "] m (" << (run.depth_range_source == "contract" ? "the model's range" : "--depth-range")
    << ") at its own resolution; the model predicts " << contract.depthRange().describe()
    << "; depth outside the evaluated range is not scored\n\n";

  o << "## Metrics\n\nPooled = over all scored pixels of the test set (the headline, as in the paper); "
       "per-image mean = each frame's metric, then the mean over frames.\n\n";
  o << "| | AbsRel | SqRel (m) | RMSE (m) | RMSlog | delta1 | delta2 | delta3 | coverage |\n"
    << "|---|---|---|---|---|---|---|---|---|\n";
  o << metricsRow("model, pooled", r.overall.pooled, r.overall.coverage);
  o << metricsRow("model, per-image mean", r.overall.per_image_mean, r.overall.coverage);
  if (unaligned) {
    o << metricsRow("model without alignment, pooled", unaligned->overall.pooled, unaligned->overall.coverage);
  }
  if (br) {
    o << metricsRow("average depth map, pooled", br->overall.pooled, br->overall.coverage);
    o << metricsRow("average depth map, per-image mean", br->overall.per_image_mean, br->overall.coverage);
  }
  o << "\n## Frames\n\n"
    << "- listed: " << run.frames_listed << "\n"
    << "- used (at least one valid ground-truth pixel): " << r.overall.frames_used << "\n"
    << "- skipped (no valid ground-truth pixel): " << r.overall.frames_skipped << "\n"
    << "- used but without a single finite prediction: " << r.overall.frames_without_coverage << "\n"
    << "- pixels: " << r.overall.valid_pixels << " valid, " << r.overall.covered_pixels
    << " with a finite prediction (coverage " << fmt(r.overall.coverage) << ")\n";
  if (contract.usesPose()) {
    o << "- frames whose pose given to the model was outside the CPP room (h not in (0, C)): " << run.pose_outside_room
      << "\n";
  }
  if (baseline) {
    o << "- average depth map: " << baseline->frames << " training frames from `" << baseline->list_path
      << "`, " << fmt(100.0 * baseline->valid_fraction, 1) << " % of its pixels defined\n";
  }

  o << "\n## Breakdown by true " << poseAxisName(run.axis) << " (pooled per bin)\n\n";
  o << "| " << poseAxisName(run.axis) << " bin | frames | AbsRel | RMSE (m) | delta1 | coverage |";
  if (br) o << " baseline AbsRel | baseline RMSE (m) |";
  o << "\n|---|---|---|---|---|---|" << (br ? "---|---|" : "") << "\n";
  std::map<int, const DepthMetricsBin*> base_bins;
  if (br) {
    for (const DepthMetricsBin& b : br->bins(run.axis)) base_bins[b.bin] = &b;
  }
  for (const DepthMetricsBin& b : r.bins(run.axis)) {
    o << "| " << b.label << " | " << (b.stats.frames_used + b.stats.frames_skipped) << " | " << fmt(b.stats.pooled.abs_rel)
      << " | " << fmt(b.stats.pooled.rmse) << " | " << fmt(b.stats.pooled.delta1) << " | " << fmt(b.stats.coverage)
      << " |";
    if (br) {
      const auto it = base_bins.find(b.bin);
      const double a = it == base_bins.end() ? NAN : it->second->stats.pooled.abs_rel;
      const double e = it == base_bins.end() ? NAN : it->second->stats.pooled.rmse;
      o << " " << fmt(a) << " | " << fmt(e) << " |";
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace dataset_eval_internal
}  // namespace pose_aware_depth
