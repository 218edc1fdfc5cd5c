// The evaluation engine of `padepth eval` (dataset_evaluation.h). Moved out of the verb so that eval,
// bag-eval and later callers share one implementation; the verb parses flags and writes the files.
// This file holds the pose noise and the evaluation loop; the rest is in dataset_evaluation_*.cpp
// (see dataset_evaluation_internal.h).
#include "pose_aware_depth/inference/dataset_evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/pose_regressor.h"
#include "pose_aware_depth/inference/trainer.h"
#include "dataset_evaluation_internal.h"

namespace pose_aware_depth {

using namespace dataset_eval_internal;

namespace {

// ---- pose noise ------------------------------------------------------------------------------------

// splitmix64: a well-mixed 64-bit hash, so that every (seed, frame id, axis) gets its own draw,
// independent of list order, batch size and thread count.
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Uniform in [-half, +half) from the hash of (seed, id, axis); the 53 top bits give the fraction.
double noiseDraw(const PoseNoise& n, std::int64_t id, int axis, double half) {
  if (!(half > 0)) return 0.0;
  const std::uint64_t h = mix64(mix64(mix64(n.seed) ^ static_cast<std::uint64_t>(id)) + static_cast<std::uint64_t>(axis));
  const double u = static_cast<double>(h >> 11) * 0x1.0p-53;
  return half * (2.0 * u - 1.0);
}

}  // namespace

CameraPose noisyPose(const CameraPose& truth, const PoseNoise& n, std::int64_t id) {
  CameraPose p = truth;
  p.pitch += noiseDraw(n, id, 0, n.pitch_rad);
  p.roll += noiseDraw(n, id, 1, n.roll_rad);
  p.height += noiseDraw(n, id, 2, n.height_m);
  return p;
}

// ---- the dataset evaluation ------------------------------------------------------------------------

DatasetEvalOutput evaluateDataset(const DatasetEvalOptions& opt) {
  std::ostream null_stream(nullptr);
  std::ostream& log = opt.log ? *opt.log : null_stream;
  EvalRun run;
  run.model_path = opt.model_path;
  run.data_dir = opt.data_dir;
  run.pose_source = opt.pose_source;
  run.pose_model_path = opt.pose_model_path;
  run.noise = opt.noise;
  run.axis = opt.axis;
  run.batch = opt.batch;
  run.align = opt.align;
  if (run.batch < 1) throw EvalOptionsError("--batch must be >= 1");

  // Model(s) first: a wrong model is the cheapest mistake to report.
  DepthPredictor predictor(run.model_path, std::numeric_limits<double>::quiet_NaN(), opt.device);
  const ModelContract& contract = predictor.contract();
  std::unique_ptr<PoseRegressor> pose_model;
  if (run.pose_source == "predicted") pose_model.reset(new PoseRegressor(run.pose_model_path));
  const bool blind = contract.pose_encoding == PoseEncoding::kBlind;
  if (blind && opt.baseline_list.empty() && !opt.no_baseline) {
    throw EvalOptionsError("'" + run.model_path + "' is a blind model (pose encoding blind): give the training "
                           "frame list with --baseline-list FILE for the average-depth-map baseline it is "
                           "compared with, or --no-baseline");
  }
  if (!contract.usesPose() && (run.noise.any() || run.pose_source == "predicted")) {
    log << "padepth eval: note: '" << run.model_path << "' takes no pose (encoding none); the pose "
        << "noise / pose source do not change its output" << (isFloorAlignment(run.align) ? " (but the floor alignment uses it)" : "") << "\n";
  }
  if (contract.isRelative() && run.align == EvalAlignment::kNone) {
    log << "padepth eval: note: '" << run.model_path << "' outputs " << depthOutputKindName(contract.output_kind)
        << "; without --align its figures mean nothing (try --align floor)\n";
  }
  if (run.align == EvalAlignment::kFloorScale && contract.isRelative()) {
    throw EvalOptionsError("--align floor_scale corrects the scale of metric_depth models only; '" + run.model_path +
                           "' outputs " + depthOutputKindName(contract.output_kind) +
                           ": use --align floor (relative_depth, relative_inverse_depth)");
  }
  FloorAlignmentOptions floor_options = opt.floor;
  floor_options.keep_support_mask = isFloorAlignment(run.align);
  floor_options.min_depth_m = contract.depth_min_m;
  floor_options.max_depth_m = contract.depth_max_m;
  run.threads = setTorchThreads(opt.threads);
  run.depth_min_m = contract.depth_min_m;
  run.depth_max_m = contract.depth_max_m;
  run.depth_range_source = "contract";
  if (opt.depth_range_set) {
    run.depth_min_m = opt.depth_min_m;
    run.depth_max_m = opt.depth_max_m;
    run.depth_range_source = "--depth-range";
  }

  const std::shared_ptr<const DatasetReader> reader = openDataset(run.data_dir, "data");
  run.dataset_id = datasetIdFromMeta(reader->meta());
  run.list_path = resolveList(run.data_dir, opt.list, "list");
  const std::vector<std::int64_t> ids = readFrameList(run.list_path);
  if (ids.empty()) throw InputError(run.list_path + ": the frame list is empty; list at least one frame id");
  const std::vector<std::size_t> rows = listedRows(*reader, ids, run.list_path);
  run.frames_listed = rows.size();

  // A model evaluated on frames it was trained or validated on says nothing: warn when the model's
  // training record names this dataset and its lists share frames with the test list.
  std::vector<std::string> warnings;
  const json training = contract.document.contains("training") ? contract.document["training"] : json();
  if (training.is_object() && training.contains("dataset") && training["dataset"].is_object() &&
      training["dataset"].value("id", std::string()) == run.dataset_id) {
    const std::set<std::int64_t> test_ids(ids.begin(), ids.end());
    // The record names each list inside the dataset folder (with its digest); records of older
    // models carry an absolute "<which>_list_path" instead.
    struct ListRef { const char* name_key; const char* digest_key; const char* legacy_key; const char* what; };
    for (const ListRef& list : {ListRef{"train_list", "train_list_digest", "train_list_path", "training"},
                                ListRef{"val_list", "val_list_digest", "val_list_path", "validation"}}) {
      const json& d = training["dataset"];
      std::string lp;
      std::error_code ec;
      const std::string name = d.value(list.name_key, std::string());
      if (!name.empty() && fs::path(name).is_relative()) {
        for (const fs::path& candidate : {fs::path(run.data_dir) / name, fs::path(run.data_dir) / "splits" / name}) {
          if (fs::is_regular_file(candidate, ec)) { lp = candidate.string(); break; }
        }
      }
      if (lp.empty()) lp = d.value(list.legacy_key, std::string());
      if (lp.empty() || !fs::is_regular_file(lp, ec)) continue;
      std::size_t shared = 0;
      try {
        const std::vector<std::int64_t> listed = readFrameList(lp);
        const std::string digest = d.value(list.digest_key, std::string());
        if (!digest.empty() && digest != frameListDigest(listed)) continue;  // the list changed since
        for (std::int64_t id : listed) shared += test_ids.count(id);
      } catch (const InputError&) {
        continue;  // the training list changed since; nothing to compare
      }
      if (shared > 0) {
        warnings.push_back(std::to_string(shared) + " test frame(s) are in the model's " +
                           list.what + " list " + lp +
                           " (same dataset id): these results are not a held-out evaluation");
      }
    }
  }
  for (const std::string& w : warnings) log << "padepth eval: warning: " << w << "\n";

  const ModelInputSpec spec = contract.inputSpec();
  std::unique_ptr<Baseline> baseline;
  if (!opt.baseline_list.empty()) {
    const std::string bdir = !opt.baseline_data.empty() ? opt.baseline_data : run.data_dir;
    std::shared_ptr<const DatasetReader> breader = !opt.baseline_data.empty() ? openDataset(bdir, "baseline-data") : reader;
    const std::string blist = resolveList(bdir, opt.baseline_list, "baseline-list");
    const std::vector<std::int64_t> bids = readFrameList(blist);
    if (bids.empty()) throw InputError(blist + ": the baseline (training) frame list is empty");
    if (breader == reader) {
      const std::set<std::int64_t> test_ids(ids.begin(), ids.end());
      for (std::int64_t id : bids) {
        if (test_ids.count(id)) {
          throw InputError(blist + ": frame id " + std::to_string(id) + " is also in the test list " + run.list_path +
                           "; the average depth map must come from training frames only (split by scene)");
        }
      }
    }
    const std::vector<std::size_t> brows = listedRows(*breader, bids, blist);
    baseline.reset(new Baseline(averageDepthMap(*breader, brows, spec, contract.depthRange(), blist)));
    baseline->data_dir = bdir;
  }

  // ---- the evaluation loop: batches of frames, the next batch decoded while this one runs ----
  const auto t0 = std::chrono::steady_clock::now();
  ModelInputBuilder builder(spec);
  const std::size_t per_sample = builder.floatCount();
  const std::size_t out_per_sample = static_cast<std::size_t>(spec.width) * spec.height;
  std::vector<float> input(per_sample * run.batch), output(out_per_sample * run.batch);
  DepthMetricsAccumulator acc(run.depth_min_m, run.depth_max_m), base_acc(run.depth_min_m, run.depth_max_m),
      unaligned_acc(run.depth_min_m, run.depth_max_m);
  const bool aligning = run.align != EvalAlignment::kNone;
  json frames_json = json::array();
  std::vector<double> scales;
  FloorDiagnosticsSummary floor_summary;

  auto loadChunk = [&](std::size_t begin) {
    std::vector<DatasetFrame> chunk;
    const std::size_t end = std::min(rows.size(), begin + static_cast<std::size_t>(run.batch));
    for (std::size_t i = begin; i < end; ++i) chunk.push_back(readListedFrame(*reader, rows[i], run.list_path));
    return chunk;
  };
  std::future<std::vector<DatasetFrame>> next = std::async(std::launch::async, loadChunk, 0);
  for (std::size_t begin = 0; begin < rows.size(); begin += run.batch) {
    std::vector<DatasetFrame> chunk = next.get();
    if (begin + run.batch < rows.size()) next = std::async(std::launch::async, loadChunk, begin + run.batch);
    const int n = static_cast<int>(chunk.size());
    std::vector<ModelGeometry> geometry(n);
    std::vector<CameraPose> given(n);
    std::vector<bool> outside(n, false);
    bool all_full_size = true;
    for (int i = 0; i < n; ++i) {
      const FrameRecord& rec = chunk[i].record;
      if (pose_model) {
        given[i] = pose_model->predict(chunk[i].rgb, rec.intrinsics);
        run.pose_err_pitch += std::abs(given[i].pitch - rec.pose.pitch);
        run.pose_err_roll += std::abs(std::remainder(given[i].roll - rec.pose.roll, 2.0 * M_PI));
        run.pose_err_height += std::abs(given[i].height - rec.pose.height);
      } else {
        given[i] = noisyPose(rec.pose, run.noise, rec.id);
      }
      outside[i] = builder.build(chunk[i].rgb, rec.intrinsics, &given[i], input.data() + per_sample * i);
      geometry[i] = builder.geometry();
      all_full_size = all_full_size && geometry[i].width == spec.width && geometry[i].height == spec.height;
      if (contract.usesPose() && outside[i]) ++run.pose_outside_room;
    }
    if (all_full_size) {
      predictor.forwardNormalised(input.data(), n, output.data());
    } else {
      // Models with a size multiple: each image has its own size; one forward per frame.
      for (int i = 0; i < n; ++i) {
        predictor.forwardNormalised(input.data() + per_sample * i, 1, output.data() + out_per_sample * i,
                                    geometry[i].width, geometry[i].height);
      }
    }
    for (int i = 0; i < n; ++i) {
      const FrameRecord& rec = chunk[i].record;
      cv::Mat raw(geometry[i].height, geometry[i].width, CV_32FC1);
      contract.rawOutput(output.data() + out_per_sample * i, raw.total(), raw.ptr<float>());
      if (contract.isRelative()) {
        std::size_t invalid = 0;
        applyDepthAlignment(raw, contract.output_kind, identityAlignment(), contract.depth_min_m,
                            contract.depth_max_m, &invalid);
        run.invalid_output_pixels += static_cast<std::int64_t>(invalid);
      }
      FrameAlignment fa;
      const cv::Mat depth =
          alignedDepth(raw, geometry[i], contract, run.align, chunk[i].depth, given[i], floor_options, &fa,
                       opt.floor_scale_guard);
      // Binning by the TRUE pose, whatever the model was given.
      acc.addFrame(depth, chunk[i].depth, rec.pose);
      DepthMetricsAccumulator one(run.depth_min_m, run.depth_max_m);
      one.addFrame(depth, chunk[i].depth, rec.pose);
      const DepthMetricsGroup g = one.result().overall;
      json fj = {{"id", rec.id},
                 {"scene_id", rec.scene_id},
                 {"true_pose", poseJson(rec.pose)},
                 {"model_pose", contract.usesPose() ? poseJson(given[i]) : json()},
                 {"pose_outside_room", contract.usesPose() && outside[i]},
                 {"skipped", g.frames_skipped > 0},
                 {"metrics", depthErrorMetricsToJson(g.pooled)},
                 {"valid_pixels", g.valid_pixels},
                 {"coverage", std::isnan(g.coverage) ? json() : json(g.coverage)}};
      if (aligning) {
        const cv::Mat plain = alignedDepth(raw, geometry[i], contract, EvalAlignment::kNone, chunk[i].depth,
                                           given[i], floor_options, nullptr);
        unaligned_acc.addFrame(plain, chunk[i].depth, rec.pose);
        json aj = {{"refused", fa.refused}};
        if (!fa.refused) {
          aj["scale"] = fa.alignment.scale;
          aj["shift"] = fa.alignment.shift;
          scales.push_back(fa.alignment.scale);
        } else {
          // Every refusal says why; a frame without ground truth is counted apart from failed fits.
          aj["reason"] = fa.reason;
          if (fa.no_ground_truth) {
            aj["no_ground_truth"] = true;
            ++run.frames_without_ground_truth;
          } else {
            ++run.frames_refused;
            ++run.refusal_reasons[fa.reason.substr(0, fa.reason.find(':'))];
          }
        }
        if (isFloorAlignment(run.align)) {
          aj["support"] = fa.floor.support;
          aj["candidates"] = fa.floor.candidates;
          aj["residual_m"] = fa.floor.ok ? json(fa.floor.residual_m) : json();
          if (!fa.floor.ok) aj["reason"] = fa.floor.reason;  // floor_scale keeps the frame, says why not fitted
          aj["diagnostics"] = floorFrameDiagnostics(fa, run.align, raw, geometry[i], contract, chunk[i].depth,
                                                    rec.pose, depth, run.depth_min_m, run.depth_max_m);
          floor_summary.add(aj["diagnostics"]);
        }
        fj["alignment"] = aj;
      }
      if (baseline) {
        const cv::Mat bdepth = depthToSource(baseline->mean_depth, geometry[i]);
        base_acc.addFrame(bdepth, chunk[i].depth, rec.pose);
        DepthMetricsAccumulator bone(run.depth_min_m, run.depth_max_m);
        bone.addFrame(bdepth, chunk[i].depth, rec.pose);
        fj["baseline_metrics"] = depthErrorMetricsToJson(bone.result().overall.pooled);
      }
      frames_json.push_back(std::move(fj));
    }
    if (opt.progress) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::size_t done = begin + n;
      std::fprintf(stderr, "\reval: %zu/%zu frames, %.1f frames/s   ", done, rows.size(), done / std::max(1e-9, s));
    }
  }
  if (opt.progress) std::fprintf(stderr, "\n");
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (run.invalid_output_pixels > 0) {
    const std::string w = std::to_string(run.invalid_output_pixels) +
                          " pixel(s) of the model's relative output were NaN or non-positive: scored as uncovered";
    warnings.push_back(w);
    log << "padepth eval: warning: " << w << "\n";
  }
  if (aligning && run.frames_refused > 0) {
    std::string why;
    for (const auto& kv : run.refusal_reasons) {
      why += (why.empty() ? "" : "; ") + std::to_string(kv.second) + " x " + kv.first;
    }
    log << "padepth eval: note: " << run.frames_refused << " of "
        << run.frames_listed - static_cast<std::size_t>(run.frames_without_ground_truth)
        << " frame(s) with ground truth had no " << evalAlignmentName(run.align)
        << " alignment (their pixels count as uncovered): " << why << "\n";
  }

  DatasetEvalOutput result;
  result.result = acc.result();
  if (aligning) result.unaligned = unaligned_acc.result();
  if (baseline) result.baseline = base_acc.result();
  result.has_baseline = baseline != nullptr;
  result.frames_listed = run.frames_listed;
  result.list_path = run.list_path;
  result.wall_s = run.wall_s;
  const DepthMetricsResult& res = result.result;

  // ---- JSON ----
  std::error_code ec;
  json out;
  out["format"] = "pose_aware_depth.eval/1";
  out["project_version"] = PADEPTH_VERSION;
  out["model"] = {{"path", run.model_path},
                  {"absolute_path", fs::absolute(run.model_path, ec).lexically_normal().string()},
                  {"architecture", contract.architecture},
                  {"pose_encoding", poseEncodingName(contract.pose_encoding)},
                  {"output_kind", depthOutputKindName(contract.output_kind)},
                  {"input", {{"width", contract.input_width}, {"height", contract.input_height},
                             {"channels", contract.input_channels}}},
                  {"training", contract.document.contains("training") ? contract.document["training"] : json()},
                  {"contract", contract.document}};
  out["dataset"] = {{"folder", run.data_dir},
                    {"absolute_folder", fs::absolute(run.data_dir, ec).lexically_normal().string()},
                    {"id", run.dataset_id},
                    {"list", run.list_path},
                    {"frames_in_dataset", reader->size()}};
  json pose_source = {{"kind", run.pose_source}, {"used_by_model", contract.usesPose()}};
  if (pose_model) {
    const double nf = static_cast<double>(std::max<std::size_t>(1, run.frames_listed));
    pose_source["pose_model"] = run.pose_model_path;
    pose_source["pose_model_training"] = pose_model->contract().document.contains("training")
                                             ? pose_model->contract().document["training"]
                                             : json();
    pose_source["mean_abs_error"] = {{"pitch_deg", run.pose_err_pitch / nf / kDeg},
                                     {"roll_deg", run.pose_err_roll / nf / kDeg},
                                     {"height_m", run.pose_err_height / nf}};
  }
  pose_source["noise"] = {{"distribution", "uniform in [-x, +x], added to the true value"},
                          {"pitch_deg", run.noise.pitch_rad / kDeg},
                          {"roll_deg", run.noise.roll_rad / kDeg},
                          {"height_m", run.noise.height_m},
                          {"seed", run.noise.seed}};
  out["pose_source"] = pose_source;
  out["binned_by"] = "true pose";
  out["breakdown_axis"] = poseAxisName(run.axis);
  out["counts"] = {{"frames_listed", run.frames_listed},
                   {"frames_used", res.overall.frames_used},
                   {"frames_skipped", res.overall.frames_skipped},
                   {"frames_without_coverage", res.overall.frames_without_coverage},
                   {"frames_pose_outside_room", run.pose_outside_room},
                   {"valid_pixels", res.overall.valid_pixels},
                   {"covered_pixels", res.overall.covered_pixels}};
  out["metrics"] = res.toJson();
  out["depth_range"] = {{"evaluated_m", {run.depth_min_m, run.depth_max_m}},
                        {"source", run.depth_range_source},
                        {"model_m", {contract.depth_min_m, contract.depth_max_m}},
                        {"model_normalisation", depthNormalisationName(contract.depth_normalisation)}};
  if (aligning) {
    std::vector<double> s = scales;
    json median_scale;
    if (!s.empty()) {
      std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
      median_scale = s[s.size() / 2];
    }
    out["alignment"] = {{"mode", evalAlignmentName(run.align)},
                        {"description", evalAlignmentDescription(run.align, contract.output_kind)},
                        {"output_kind", depthOutputKindName(contract.output_kind)},
                        {"frames_refused", run.frames_refused},
                        {"frames_without_ground_truth", run.frames_without_ground_truth},
                        {"refusal_reasons", run.refusal_reasons},
                        {"median_scale", median_scale}};
    if (isFloorAlignment(run.align)) {
      out["alignment"]["diagnostics"] = floor_summary.toJson();
      if (run.align == EvalAlignment::kFloorScale) out["alignment"]["guard"] = {
          {"min_scale", opt.floor_scale_guard.min_scale}, {"max_scale", opt.floor_scale_guard.max_scale},
          {"min_support_fraction", opt.floor_scale_guard.min_support_fraction},
          {"max_residual_rel", opt.floor_scale_guard.max_residual_rel}};
    }
    out["counts"]["frames_alignment_refused"] = run.frames_refused;
    out["unaligned"] = {{"metrics", result.unaligned.toJson()}};
  }
  if (contract.isRelative()) out["counts"]["invalid_output_pixels"] = run.invalid_output_pixels;
  if (baseline) {
    out["baseline"] = {{"kind", "average_depth_map"},
                       {"description", "per-pixel mean of the training frames' valid depth (finite, in the model's "
                                       "range) at the model's input size, resized back to each test frame"},
                       {"data", baseline->data_dir},
                       {"list", baseline->list_path},
                       {"training_frames", baseline->frames},
                       {"defined_pixel_fraction", baseline->valid_fraction},
                       {"metrics", result.baseline.toJson()}};
  } else {
    out["baseline"] = nullptr;
  }
  out["warnings"] = warnings;
  out["run"] = {{"threads", run.threads}, {"batch", run.batch}, {"wall_s", run.wall_s}};
  out["frames"] = frames_json;
  result.json = std::move(out);
  result.markdown = markdownReport(run, contract, res, aligning ? &result.unaligned : nullptr, baseline.get(),
                                   baseline ? &result.baseline : nullptr, warnings);
  return result;
}

}  // namespace pose_aware_depth
