// The evaluation engine of `padepth eval` (dataset_evaluation.h). Moved out of the verb so that eval,
// bag-eval and later callers share one implementation; the verb parses flags and writes the files.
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

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kDeg = M_PI / 180.0;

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

// ---- input -----------------------------------------------------------------------------------------

// A list path as given, or relative to the data folder (so "splits/test.txt" works from anywhere),
// as `padepth train` resolves its lists.
std::string resolveList(const std::string& dir, const std::string& list, const std::string& flag) {
  return resolveFrameListPath(dir, list, "--" + flag, "test");
}

std::shared_ptr<const DatasetReader> openDataset(const std::string& dir, const std::string& flag) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    throw InputError("--" + flag + " '" + dir + "' does not exist (make a dataset with `padepth synth`)");
  }
  if (!fs::is_directory(dir, ec)) {
    throw InputError("--" + flag + " '" + dir + "' is not a folder; give the dataset folder holding frames.csv, "
                     "meta.json, rgb/ and depth/");
  }
  return std::make_shared<const DatasetReader>(dir);
}

// Rows of frames.csv for the listed ids, checked before any work starts: every id in frames.csv and
// both image files present (decoding errors, wrong types and sizes surface when a frame is read).
std::vector<std::size_t> listedRows(const DatasetReader& reader, const std::vector<std::int64_t>& ids,
                                    const std::string& list_path) {
  std::map<std::int64_t, std::size_t> row_of;
  for (std::size_t i = 0; i < reader.records().size(); ++i) row_of[reader.records()[i].id] = i;
  const std::string csv = (fs::path(reader.dir()) / "frames.csv").string();
  std::vector<std::size_t> rows;
  std::vector<std::string> missing;
  std::size_t missing_count = 0;
  for (std::int64_t id : ids) {
    const auto it = row_of.find(id);
    if (it == row_of.end()) {
      throw InputError(list_path + ": frame id " + std::to_string(id) + " is not in " + csv +
                       " (is the list meant for another dataset folder?); fix the list or the --data folder");
    }
    rows.push_back(it->second);
    std::error_code ec;
    for (const std::string& p : {rgbPath(reader.dir(), id), depthPath(reader.dir(), id)}) {
      if (!fs::is_regular_file(p, ec)) {
        ++missing_count;
        if (missing.size() < 5) missing.push_back(p);
      }
    }
  }
  if (missing_count > 0) {
    std::string names;
    for (const std::string& m : missing) names += (names.empty() ? "" : ", ") + m;
    throw InputError(list_path + ": " + std::to_string(missing_count) + " image file(s) of listed frames are missing (" +
                     names + (missing_count > missing.size() ? ", ..." : "") +
                     "); re-render the dataset or remove those frames from the list");
  }
  return rows;
}

DatasetFrame readListedFrame(const DatasetReader& reader, std::size_t row, const std::string& list_path) {
  try {
    return reader.frame(row);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (frame listed in " + list_path +
                     "; fix or re-render the frame, or remove it from the list)");
  }
}

// ---- average-depth-map baseline ----------------------------------------------------------------------

struct Baseline {
  cv::Mat mean_depth;           ///< CV_32FC1 at the model size, m; NaN where no training frame was valid
  std::size_t frames = 0;
  std::string list_path;
  std::string data_dir;
  double valid_fraction = 0.0;  ///< pixels of the mean map with at least one valid training value
};

Baseline averageDepthMap(const DatasetReader& reader, const std::vector<std::size_t>& rows, const ModelInputSpec& spec,
                         const DepthRange& range, const std::string& list_path) {
  cv::Mat sum(spec.height, spec.width, CV_64FC1, cv::Scalar(0.0));
  cv::Mat count(spec.height, spec.width, CV_64FC1, cv::Scalar(0.0));
  for (std::size_t row : rows) {
    const DatasetFrame f = readListedFrame(reader, row, list_path);
    const ModelGeometry geo = modelGeometry(f.record.intrinsics, spec);
    const cv::Mat d = depthToModel(f.depth, geo, spec.width, spec.height);
    for (int v = 0; v < d.rows; ++v) {
      const float* dp = d.ptr<float>(v);
      double* sp = sum.ptr<double>(v);
      double* cp = count.ptr<double>(v);
      for (int u = 0; u < d.cols; ++u) {
        if (range.isValidTarget(dp[u])) {
          sp[u] += dp[u];
          cp[u] += 1.0;
        }
      }
    }
  }
  Baseline b;
  b.frames = rows.size();
  b.list_path = list_path;
  b.data_dir = reader.dir();
  b.mean_depth.create(spec.height, spec.width, CV_32FC1);
  std::size_t valid = 0;
  for (int v = 0; v < spec.height; ++v) {
    for (int u = 0; u < spec.width; ++u) {
      const double c = count.at<double>(v, u);
      b.mean_depth.at<float>(v, u) = c > 0 ? static_cast<float>(sum.at<double>(v, u) / c) : NAN;
      valid += c > 0;
    }
  }
  b.valid_fraction = static_cast<double>(valid) / (static_cast<double>(spec.width) * spec.height);
  return b;
}

// ---- reporting -------------------------------------------------------------------------------------

json poseJson(const CameraPose& p) {
  return {{"pitch_deg", p.pitch / kDeg}, {"roll_deg", p.roll / kDeg}, {"height_m", p.height}};
}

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

struct EvalRun {
  std::string model_path;
  double depth_min_m = 1.0;          // the scored ground-truth range, m
  double depth_max_m = 10.0;
  std::string depth_range_source;    // "contract" | "--depth-range"
  std::string data_dir;
  std::string list_path;
  std::string dataset_id;
  std::string pose_source;  // "true" | "predicted"
  std::string pose_model_path;
  PoseNoise noise;
  PoseAxis axis = PoseAxis::kPitch;
  BreakdownMetric plot_metric = BreakdownMetric::kAbsRel;
  std::size_t frames_listed = 0;
  std::int64_t pose_outside_room = 0;
  double wall_s = 0.0;
  int threads = 0;
  int batch = 0;
  EvalAlignment align = EvalAlignment::kNone;
  std::int64_t frames_refused = 0;         ///< frames without an alignment (uncovered)
  std::int64_t invalid_output_pixels = 0;  ///< relative outputs that were NaN or non-positive
  // Pose regressor errors against the truth (predicted source only): sums of |error|.
  double pose_err_pitch = 0.0, pose_err_roll = 0.0, pose_err_height = 0.0;
};

std::string fmtRange(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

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

}  // namespace

CameraPose noisyPose(const CameraPose& truth, const PoseNoise& n, std::int64_t id) {
  CameraPose p = truth;
  p.pitch += noiseDraw(n, id, 0, n.pitch_rad);
  p.roll += noiseDraw(n, id, 1, n.roll_rad);
  p.height += noiseDraw(n, id, 2, n.height_m);
  return p;
}

// ---- alignment -------------------------------------------------------------------------------------

const char* evalAlignmentName(EvalAlignment a) {
  switch (a) {
    case EvalAlignment::kNone: return "none";
    case EvalAlignment::kMedian: return "median";
    case EvalAlignment::kLeastSquares: return "lsq";
    case EvalAlignment::kFloor: return "floor";
  }
  return "?";
}

EvalAlignment parseEvalAlignment(const std::string& name) {
  if (name == "none") return EvalAlignment::kNone;
  if (name == "median") return EvalAlignment::kMedian;
  if (name == "lsq") return EvalAlignment::kLeastSquares;
  if (name == "floor") return EvalAlignment::kFloor;
  throw InputError("alignment '" + name + "' is not one of none, median, lsq, floor");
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
                     const FloorAlignmentOptions& floor_options, FrameAlignment* outcome) {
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
                         c.depth_min_m, c.depth_max_m, &o.alignment)) {
      return uncovered();
    }
    return applyDepthAlignment(raw_source, kind, o.alignment, c.depth_min_m, c.depth_max_m);
  }
  if (mode == EvalAlignment::kFloor) {
    o.floor = alignToFloor(raw_model, geometry.model, prior, kind, floor_options);
    if (!o.floor.ok) return uncovered();
    o.alignment = o.floor.alignment;
  }
  return depthToSource(applyDepthAlignment(raw_model, kind, o.alignment, c.depth_min_m, c.depth_max_m), geometry);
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
        << "noise / pose source do not change its output" << (run.align == EvalAlignment::kFloor ? " (but the floor alignment uses it)" : "") << "\n";
  }
  if (contract.isRelative() && run.align == EvalAlignment::kNone) {
    log << "padepth eval: note: '" << run.model_path << "' outputs " << depthOutputKindName(contract.output_kind)
        << "; without --align its figures mean nothing (try --align floor)\n";
  }
  FloorAlignmentOptions floor_options = opt.floor;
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
          alignedDepth(raw, geometry[i], contract, run.align, chunk[i].depth, given[i], floor_options, &fa);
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
          ++run.frames_refused;
        }
        if (run.align == EvalAlignment::kFloor) {
          aj["support"] = fa.floor.support;
          aj["candidates"] = fa.floor.candidates;
          aj["residual_m"] = fa.floor.ok ? json(fa.floor.residual_m) : json();
          if (!fa.floor.ok) aj["reason"] = fa.floor.reason;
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
    log << "padepth eval: note: " << run.frames_refused << " of " << run.frames_listed << " frame(s) had no "
        << evalAlignmentName(run.align) << " alignment (their pixels count as uncovered)\n";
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
                        {"median_scale", median_scale}};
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
