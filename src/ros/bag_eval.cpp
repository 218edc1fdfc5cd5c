// `padepth bag-eval` (evaluateBag): checking the options, loading the models, calling the run's
// phases (bag_eval_run.h) and putting its warnings and counts into the report.
#include "pose_aware_depth/ros/bag_eval.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/model_contract.h"

#include "bag_eval_run.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The alignment a model's scored depth goes through (null: none), for metrics.json and report.md.
json alignmentInfo(FramePipeline& pipe, EvalAlignment oracle) {
  const DepthOutputKind kind = pipe.predictor().contract().output_kind;
  if (oracle != EvalAlignment::kNone) {
    return {{"mode", evalAlignmentName(oracle)},
            {"description", evalAlignmentDescription(oracle, kind)},
            {"oracle", true},
            {"output_kind", depthOutputKindName(kind)}};
  }
  if (!pipe.aligning()) return json();
  return {{"mode", "floor"},
          {"description", evalAlignmentDescription(EvalAlignment::kFloor, kind) +
                              "; as the nodelet aligns: the log-scale filter with time constant align_smoothing_s = " +
                              std::to_string(pipe.config().align_smoothing_s) +
                              " s, and a refused frame borrows the filtered alignment of a recent one"},
          {"oracle", false},
          {"output_kind", depthOutputKindName(kind)},
          {"align_smoothing_s", pipe.config().align_smoothing_s}};
}

json contractInfo(const DepthPredictor& p, const FramePipeline& pipe, EvalAlignment oracle) {
  const ModelContract& c = p.contract();
  return {{"architecture", c.architecture},
          {"pose_encoding", poseEncodingName(c.pose_encoding)},
          {"uses_pose", c.usesPose()},
          {"input", {{"width", c.input_width}, {"height", c.input_height}, {"channels", c.input_channels}}},
          {"ceiling_m", pipe.ceiling()},
          {"ceiling_overridden", pipe.ceilingOverridden()},
          {"output_kind", depthOutputKindName(c.output_kind)},
          {"align", oracle != EvalAlignment::kNone ? evalAlignmentName(oracle) : pipe.aligning() ? "floor" : "none"},
          {"align_smoothing_s", pipe.config().align_smoothing_s},
          {"training", c.document.contains("training") ? c.document["training"] : json()}};
}

}  // namespace

std::string modelLabel(const std::string& model_path, const std::vector<std::string>& taken) {
  std::string stem = fs::path(model_path).filename().string();
  if (stem.size() > 3 && stem.substr(stem.size() - 3) == ".pt") stem = stem.substr(0, stem.size() - 3);
  std::string label;
  for (char c : stem) label += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  if (label.empty() || !std::isalpha(static_cast<unsigned char>(label[0]))) label = "m_" + label;
  std::string out = label;
  for (int i = 2; std::find(taken.begin(), taken.end(), out) != taken.end(); ++i) out = label + "_" + std::to_string(i);
  return out;
}

BagEvalResult evaluateBag(const BagEvalOptions& o) {
  const auto t_start = bag_eval_internal::Clock::now();
  if (o.model_paths.empty()) throw InputError("bag-eval: no model given (--model MODEL.pt)");
  if (o.model_paths.size() > 8) throw InputError("bag-eval: at most 8 models can be compared side by side");
  if (!(o.stamp_tolerance_s >= 0.0 && std::isfinite(o.stamp_tolerance_s))) {
    throw InputError("bag-eval: the stamp tolerance must be finite and >= 0");
  }
  if (!(o.reorder_window_s >= 0.0 && std::isfinite(o.reorder_window_s))) {
    throw InputError("bag-eval: the reorder window must be finite and >= 0");
  }
  if (o.oracle == EvalAlignment::kFloor) {
    throw InputError("bag-eval: the floor alignment runs in the pipeline (pipeline.align floor), not as an oracle");
  }
  BagEvalResult result;
  bag_eval_internal::BagEvalRun run(o, &result);
  run.loadModels();
  run.openInput();
  run.openOutput();
  run.readStaticTf();
  run.streamBag();
  run.finish(t_start);
  return result;
}

namespace bag_eval_internal {

BagEvalRun::BagEvalRun(const BagEvalOptions& options, BagEvalResult* run_result)
    : o(options),
      oracle(options.oracle != EvalAlignment::kNone),
      result(*run_result),
      warnings(options.warn),
      report(run_result->report),
      source(run_result->report.source) {
  report.tool = "padepth bag-eval";
  report.title = "padepth bag-eval: " + fs::path(o.bag_path).filename().string();
  report.pose_source = poseSourceName(o.pipeline.pose.source);
  report.depth_min_m = o.depth_min_m;
  report.depth_max_m = o.depth_max_m;
}

void BagEvalRun::loadModels() {
  // ---- models first: the cheapest mistake to report ----
  for (const std::string& path : o.model_paths) {
    FramePipelineConfig cfg = o.pipeline;
    cfg.model_path = path;
    cfg.output_resolution = OutputResolution::kInput;  // scored at the ground truth's (= image's) resolution
    cfg.pose.imu_wait_s = 0.0;                          // offline: the IMU data is already there
    if (oracle) {
      // The oracle aligns the raw output from the ground truth: the pipeline must not align it first.
      cfg.align = "none";
      cfg.allow_unaligned_relative = true;
    }
    pipes.emplace_back(new FramePipeline(cfg));
    labels.push_back(modelLabel(path, labels));
    result.scores.emplace_back(new ModelScore(labels.back(), path, o.depth_min_m, o.depth_max_m));
    result.scores.back()->info() = contractInfo(pipes.back()->predictor(), *pipes.back(), o.oracle);
    result.scores.back()->alignment() = alignmentInfo(*pipes.back(), o.oracle);
  }
  for (const auto& p : pipes) {
    need_imu = need_imu || p->needsImu();
    need_tf_for_pose = need_tf_for_pose || p->needsTf();
  }
}

void BagEvalRun::finish(Clock::time_point t_start) {
  if (n_gt_unmatched > 0) {
    warnings.add("gt_unmatched", std::to_string(n_gt_unmatched) + " ground-truth image(s) on " + t.gt +
                                     " had no colour image with the same stamp (within " +
                                     std::to_string(o.stamp_tolerance_s) + " s)");
  }
  if (n_without_depth > 0) {
    warnings.add("without_depth", std::to_string(n_without_depth) + " frame(s) with ground truth were not scored because "
                                      "at least one model produced no depth for them (pose source still waiting for its "
                                      "first pose, or a stale pose with on_stale_pose skip); see each model's counts");
  }
  if (n_tf_rejected > 0) {
    warnings.add("tf_rejected", std::to_string(n_tf_rejected) + " transform(s) were rejected by tf2 (NaN, unnormalised "
                                                                "quaternion or empty frame ids)");
  }

  for (std::size_t i = 0; i < pipes.size(); ++i) {
    ModelScore& s = *result.scores[i];
    for (const auto& kv : outcome[i]) s.counts()[kv.first] = kv.second;
    if (!s.alignment().is_null()) {
      std::vector<double>& sc = align_scales[i];
      json median_scale;
      if (!sc.empty()) {
        std::nth_element(sc.begin(), sc.begin() + sc.size() / 2, sc.end());
        median_scale = sc[sc.size() / 2];
      }
      s.alignment()["median_scale"] = median_scale;
      s.alignment()["frames_refused"] = outcome[i].count("alignment_refused") ? outcome[i]["alignment_refused"] : 0;
    }
    s.counts()["predict_ms_mean"] = predicted[i] > 0 ? json(predict_ms[i] / predicted[i]) : json();
    if (pipes[i]->needsImu()) {
      const ImuGravityStatus st = pipes[i]->imuStatus();
      s.counts()["imu_accepted"] = st.accepted;
      s.counts()["imu_rejected"] = st.rejected_non_finite + st.rejected_implausible + st.rejected_out_of_order;
    }
    report.models.push_back(&s);
  }
  if (!damage.empty()) complete = false;  // what lay after the damage is gone
  report.complete = complete;
  report.counts = {{"images", n_images},
                   {"camera_infos", n_infos},
                   {"ground_truth_images", n_gts},
                   {"imu_messages", n_imu},
                   {"tf_messages", n_tf},
                   {"tf_static_messages", n_tf_static},
                   {"frames_processed", n_frames_processed},
                   {"frames_scored", n_scored},
                   {"frames_without_camera_info", n_no_info},
                   {"frames_without_ground_truth", n_no_gt},
                   {"ground_truth_unmatched", n_gt_unmatched},
                   {"frames_without_true_pose", n_no_true_pose},
                   {"frames_without_depth_from_every_model", n_without_depth},
                   {"bad_images", n_bad_image},
                   {"bad_camera_infos", n_bad_info},
                   {"bad_ground_truth", n_bad_gt},
                   {"undecodable_messages", n_undecodable},
                   {"pipeline_errors", n_predict_error}};
  report.warnings = warnings.lines();
  report.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  source["frames_per_s"] = report.wall_s > 0 ? n_frames_processed / report.wall_s : 0.0;
  if (!stop_reason.empty()) source["stopped"] = stop_reason;
  result.frames_scored = n_scored;
  result.frames_processed = n_frames_processed;
}

}  // namespace bag_eval_internal

}  // namespace pose_aware_depth
