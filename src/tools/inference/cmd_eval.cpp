// padepth eval: evaluates a depth model on a dataset folder's frame list (CONVENTIONS.md, "Depth
// targets, evaluation and binning"): pooled metrics (the headline, as in the paper) and per-image
// means, coverage, skipped frames, and a breakdown by pose bin of the TRUE pose, as JSON, a markdown
// report and a figure like the paper's Figure 4 (breakdown_plot.h).
//
// Per frame: the pose given to the model is the true pose from frames.csv, optionally plus uniform
// noise in [-x, +x] per axis (the paper's U[-delta, delta] resilience study), or the pose regressor's
// estimate. Inputs are built by the predictor's own preprocessing (ModelInputBuilder), run in batches
// through DepthPredictor::forwardNormalised, de-normalised exactly as DepthPredictor::predict does and
// brought back to the ground truth's resolution (depthToSource: NaN outside the centre crop). Metrics
// come from the core DepthMetricsAccumulator only.
//
// Blind models (pose encoding "blind": the CPP map alone) are compared with the average-depth-map
// baseline: the per-pixel mean of the training frames' valid depth (finite, in [1, 10] m) at the
// model's input size (same centre crop and nearest-exact resize as the training targets), resized back
// to each test frame like a prediction. It shows what a model can get from the pose-free average alone.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "cli.h"
#include "pose_aware_depth/core/breakdown_plot.h"
#include "pose_aware_depth/core/camera_pose.h"
#include "pose_aware_depth/core/dataset_io.h"
#include "pose_aware_depth/core/staged_file.h"
#include "pose_aware_depth/core/depth_metrics.h"
#include "pose_aware_depth/core/depth_normalisation.h"
#include "pose_aware_depth/core/error.h"
#include "pose_aware_depth/core/model_input.h"
#include "pose_aware_depth/core/pose_bins.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/inference/model_contract.h"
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

struct PoseNoise {
  double pitch_rad = 0.0;  ///< half ranges x: noise uniform in [-x, +x]
  double roll_rad = 0.0;
  double height_m = 0.0;
  std::uint64_t seed = 0;
  bool any() const { return pitch_rad > 0 || roll_rad > 0 || height_m > 0; }
};

// Uniform in [-half, +half) from the hash of (seed, id, axis); the 53 top bits give the fraction.
double noiseDraw(const PoseNoise& n, std::int64_t id, int axis, double half) {
  if (!(half > 0)) return 0.0;
  const std::uint64_t h = mix64(mix64(mix64(n.seed) ^ static_cast<std::uint64_t>(id)) + static_cast<std::uint64_t>(axis));
  const double u = static_cast<double>(h >> 11) * 0x1.0p-53;
  return half * (2.0 * u - 1.0);
}

// The true pose plus noise. The result may leave [0, pi] in pitch or the room in height: the CPP
// encoder accepts any finite pitch (only gravity matters) and flags a height outside (0, C).
CameraPose noisyPose(const CameraPose& truth, const PoseNoise& n, std::int64_t id) {
  CameraPose p = truth;
  p.pitch += noiseDraw(n, id, 0, n.pitch_rad);
  p.roll += noiseDraw(n, id, 1, n.roll_rad);
  p.height += noiseDraw(n, id, 2, n.height_m);
  return p;
}

// ---- input -----------------------------------------------------------------------------------------

// A list path as given, or relative to the data folder, as `padepth train` resolves its lists.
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

// ---- model output ----------------------------------------------------------------------------------

// Normalised network output (model size) to metres with the contract's one formula, exactly as
// DepthPredictor::predict does it.
cv::Mat denormalisedModelDepth(const float* normalised, const ModelContract& c) {
  cv::Mat d(c.input_height, c.input_width, CV_32FC1);
  c.denormalise(normalised, static_cast<std::size_t>(c.input_width) * c.input_height, d.ptr<float>());
  return d;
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
                         const std::string& list_path) {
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
        if (isValidDepthTarget(dp[u])) {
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
  // Pose regressor errors against the truth (predicted source only): sums of |error|.
  double pose_err_pitch = 0.0, pose_err_roll = 0.0, pose_err_height = 0.0;
};

std::string markdownReport(const EvalRun& run, const ModelContract& contract, const DepthMetricsResult& r,
                           const Baseline* baseline, const DepthMetricsResult* br,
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
  if (!contract.usesPose()) o << "  (this model takes no pose: the pose source does not change its output)\n";
  o << "- breakdown: by the TRUE " << poseAxisName(run.axis) << " (bins of "
    << (run.axis == PoseAxis::kPitch ? "10 deg" : run.axis == PoseAxis::kRoll ? "5 deg" : "0.1 m") << ")\n";
  o << "- evaluated: ground truth finite and within [1, 10] m at its own resolution; depth outside that "
       "range cannot be predicted and is not scored\n\n";

  o << "## Metrics\n\nPooled = over all scored pixels of the test set (the headline, as in the paper); "
       "per-image mean = each frame's metric, then the mean over frames.\n\n";
  o << "| | AbsRel | SqRel (m) | RMSE (m) | RMSlog | delta1 | delta2 | delta3 | coverage |\n"
    << "|---|---|---|---|---|---|---|---|---|\n";
  o << metricsRow("model, pooled", r.overall.pooled, r.overall.coverage);
  o << metricsRow("model, per-image mean", r.overall.per_image_mean, r.overall.coverage);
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

void writeText(const std::string& path, const std::string& text, const std::string& flag) {
  StagedFile staged(path);  // complete or absent: written under a temporary name, then renamed
  std::ofstream f(staged.path(), std::ios::binary);
  if (!f) throw InputError("--" + flag + " '" + path + "' cannot be written (does its folder exist?)");
  f << text;
  f.close();
  if (!f) throw InputError("--" + flag + " '" + path + "': write failed (disk full?)");
  staged.commit();
}

void checkWritable(const std::string& path, const std::string& flag) {
  if (path.empty()) return;
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) {
    throw InputError("--" + flag + " '" + path + "': folder '" + parent.string() +
                     "' does not exist; create it first");
  }
}

// ---- the verb ----------------------------------------------------------------------------------------

double nonNegative(const cli::ArgParser& p, const std::string& name) {
  const double v = p.num(name);
  if (v < 0) throw cli::UsageError("--" + name + " must be >= 0 (it is the half range x of U[-x, +x])");
  return v;
}

int runEval(const std::vector<std::string>& args) {
  cli::ArgParser p("eval", "Evaluate a depth model on a dataset frame list: pooled and per-image metrics, "
                           "coverage, and a breakdown by the true camera pose (JSON, markdown, figure).");
  p.option("model", "MODEL.pt", "depth model (TorchScript with a pose_aware_depth contract)", "", true)
      .option("data", "DIR", "dataset folder (frames.csv, meta.json, rgb/, depth/; see docs/DATASET.md)", "", true)
      .option("list", "FILE", "test frame list, one frame id per line (also looked up inside DIR)", "", true)
      .option("json", "OUT.json", "write the results here", "", true)
      .option("report", "OUT.md", "also write a markdown report (headline table and breakdown table)")
      .option("plot", "OUT.png", "also write the breakdown figure: error per bin over the test set's pose histogram")
      .option("plot-metric", "NAME", "metric of the figure: abs_rel, sq_rel, rmse, rms_log, delta1, delta2, delta3",
              "abs_rel")
      .option("breakdown", "pitch|roll|height", "pose axis of the report's table and the figure (the JSON holds all three)",
              "pitch")
      .option("pose-source", "true|predicted",
              "pose given to the model: frames.csv's true pose, or the pose regressor's estimate from the image",
              "true")
      .option("pose-model", "POSE.pt", "pose regressor for --pose-source predicted (`padepth train-pose`)")
      .option("pose-noise-pitch-deg", "X", "add uniform noise in [-X, +X] deg to the true pitch given to the model", "0")
      .option("pose-noise-roll-deg", "Z", "add uniform noise in [-Z, +Z] deg to the true roll given to the model", "0")
      .option("pose-noise-height-m", "Y", "add uniform noise in [-Y, +Y] m to the true height given to the model", "0")
      .option("noise-seed", "S", "seed of the pose noise (each frame's draw depends only on S and its id)", "0")
      .option("baseline-list", "FILE",
              "training frame list for the average-depth-map baseline (required for blind models, optional "
              "for others)")
      .option("baseline-data", "DIR", "dataset folder of --baseline-list (default: --data)")
      .flag("no-baseline", "blind models: skip the average-depth-map baseline (no --baseline-list needed)")
      .option("threads", "N", "LibTorch intra-op threads (0: one per core)", "0")
      .option("batch", "N", "frames per forward pass", "8")
      .flag("quiet", "no progress line on stderr");
  p.epilog(
      "Metrics (CONVENTIONS.md): on pixels whose ground truth is finite and within [1, 10] m, at the ground\n"
      "truth's resolution (predictions are resized back; NaN outside the model's centre crop). Non-finite\n"
      "predictions lower the coverage and are not scored; frames without a valid pixel are skipped and\n"
      "counted. Pooled over all pixels is the headline (as in the paper); per-image means are reported beside.\n"
      "Breakdowns always bin by the TRUE pose (frames.csv), also with noisy or predicted poses.\n"
      "Depth outside [1, 10] m cannot be predicted by these models.\n\n"
      "Blind models (pose encoding blind) are compared with the average-depth-map baseline: the per-pixel\n"
      "mean of the training frames' valid depth (--baseline-list, from --baseline-data or --data) at the model's\n"
      "input size, scored on the same test frames like a prediction.\n\n"
      "examples:\n"
      "  padepth eval --model models/default_cpp_pda.pt --data data/interiornet --list splits/test.txt \\\n"
      "    --json out/cpp_pda.json --report out/cpp_pda.md --plot out/cpp_pda_pitch.png\n"
      "  padepth eval --model m.pt --data D --list splits/test.txt --pose-noise-pitch-deg 5 --json noisy.json\n"
      "  padepth eval --model m.pt --data D --list splits/test.txt --pose-source predicted \\\n"
      "    --pose-model models/pose_regressor.pt --json pred.json\n"
      "  padepth eval --model blind.pt --data D --list splits/test.txt --baseline-list splits/train.txt --json b.json");
  if (!p.parse(args)) return 0;

  EvalRun run;
  run.model_path = p.str("model");
  run.data_dir = p.str("data");
  const std::string json_path = p.str("json");
  const std::string report_path = p.str("report");
  const std::string plot_path = p.str("plot");
  run.pose_source = p.str("pose-source");
  if (run.pose_source != "true" && run.pose_source != "predicted") {
    throw cli::UsageError("--pose-source must be 'true' or 'predicted', got '" + run.pose_source + "'");
  }
  try {
    run.axis = parsePoseAxis(p.str("breakdown"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--breakdown: ") + e.what());
  }
  try {
    run.plot_metric = parseBreakdownMetric(p.str("plot-metric"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--plot-metric: ") + e.what());
  }
  run.noise.pitch_rad = nonNegative(p, "pose-noise-pitch-deg") * kDeg;
  run.noise.roll_rad = nonNegative(p, "pose-noise-roll-deg") * kDeg;
  run.noise.height_m = nonNegative(p, "pose-noise-height-m");
  const long long seed = p.integer64("noise-seed");
  if (seed < 0) throw cli::UsageError("--noise-seed must be >= 0");
  run.noise.seed = static_cast<std::uint64_t>(seed);
  run.batch = p.integer("batch");
  if (run.batch < 1) throw cli::UsageError("--batch must be >= 1");
  const int threads_flag = p.integer("threads");
  if (threads_flag < 0) throw cli::UsageError("--threads must be >= 0 (0: one per core)");
  if (run.pose_source == "predicted") {
    if (!p.isSet("pose-model")) {
      throw cli::UsageError("--pose-source predicted needs --pose-model POSE.pt (a pose regressor from "
                            "`padepth train-pose`, e.g. models/pose_regressor.pt)");
    }
    if (run.noise.any()) {
      throw cli::UsageError("--pose-noise-* adds noise to the TRUE pose; it cannot be combined with "
                            "--pose-source predicted");
    }
    run.pose_model_path = p.str("pose-model");
  } else if (p.isSet("pose-model")) {
    throw cli::UsageError("--pose-model is only used with --pose-source predicted; add that flag or drop --pose-model");
  }
  if (p.isSet("baseline-data") && !p.isSet("baseline-list")) {
    throw cli::UsageError("--baseline-data needs --baseline-list (the training frame list in that folder)");
  }
  if (p.on("no-baseline") && p.isSet("baseline-list")) {
    throw cli::UsageError("--no-baseline and --baseline-list contradict each other; give one");
  }
  checkWritable(json_path, "json");
  checkWritable(report_path, "report");
  checkWritable(plot_path, "plot");
  std::string plot_ext = fs::path(plot_path).extension().string();
  std::transform(plot_ext.begin(), plot_ext.end(), plot_ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!plot_path.empty() && plot_ext != ".png") {
    throw cli::UsageError("--plot '" + plot_path + "' must end in .png");
  }

  // Model(s) first: a wrong model is the cheapest mistake to report.
  DepthPredictor predictor(run.model_path);
  const ModelContract& contract = predictor.contract();
  std::unique_ptr<PoseRegressor> pose_model;
  if (run.pose_source == "predicted") pose_model.reset(new PoseRegressor(run.pose_model_path));
  const bool blind = contract.pose_encoding == PoseEncoding::kBlind;
  if (blind && !p.isSet("baseline-list") && !p.on("no-baseline")) {
    throw cli::UsageError("'" + run.model_path + "' is a blind model (pose encoding blind): give the training "
                          "frame list with --baseline-list FILE for the average-depth-map baseline it is "
                          "compared with, or --no-baseline");
  }
  if (!contract.usesPose() && (run.noise.any() || run.pose_source == "predicted")) {
    std::cerr << "padepth eval: note: '" << run.model_path << "' takes no pose (encoding none); the pose "
              << "noise / pose source do not change its output\n";
  }
  run.threads = setTorchThreads(threads_flag);

  const std::shared_ptr<const DatasetReader> reader = openDataset(run.data_dir, "data");
  run.dataset_id = datasetIdFromMeta(reader->meta());
  run.list_path = resolveList(run.data_dir, p.str("list"), "list");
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
    for (const std::pair<const char*, const char*>& list : {std::make_pair("train_list_path", "training"),
                                                            std::make_pair("val_list_path", "validation")}) {
      const std::string lp = training["dataset"].value(list.first, std::string());
      std::error_code ec;
      if (lp.empty() || !fs::is_regular_file(lp, ec)) continue;
      std::size_t shared = 0;
      try {
        for (std::int64_t id : readFrameList(lp)) shared += test_ids.count(id);
      } catch (const InputError&) {
        continue;  // the training list changed since; nothing to compare
      }
      if (shared > 0) {
        warnings.push_back(std::to_string(shared) + " test frame(s) are in the model's " +
                           list.second + " list " + lp +
                           " (same dataset id): these results are not a held-out evaluation");
      }
    }
  }
  for (const std::string& w : warnings) std::cerr << "padepth eval: warning: " << w << "\n";

  const ModelInputSpec spec = contract.inputSpec();
  std::unique_ptr<Baseline> baseline;
  if (p.isSet("baseline-list")) {
    const std::string bdir = p.isSet("baseline-data") ? p.str("baseline-data") : run.data_dir;
    std::shared_ptr<const DatasetReader> breader = p.isSet("baseline-data") ? openDataset(bdir, "baseline-data") : reader;
    const std::string blist = resolveList(bdir, p.str("baseline-list"), "baseline-list");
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
    baseline.reset(new Baseline(averageDepthMap(*breader, brows, spec, blist)));
    baseline->data_dir = bdir;
  }

  // ---- the evaluation loop: batches of frames, the next batch decoded while this one runs ----
  const auto t0 = std::chrono::steady_clock::now();
  ModelInputBuilder builder(spec);
  const std::size_t per_sample = builder.floatCount();
  const std::size_t out_per_sample = static_cast<std::size_t>(spec.width) * spec.height;
  std::vector<float> input(per_sample * run.batch), output(out_per_sample * run.batch);
  DepthMetricsAccumulator acc, base_acc;
  json frames_json = json::array();
  const bool progress = !p.on("quiet") && isatty(2);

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
      if (contract.usesPose() && outside[i]) ++run.pose_outside_room;
    }
    predictor.forwardNormalised(input.data(), n, output.data());
    for (int i = 0; i < n; ++i) {
      const FrameRecord& rec = chunk[i].record;
      const cv::Mat model_depth = denormalisedModelDepth(output.data() + out_per_sample * i, contract);
      const cv::Mat depth = depthToSource(model_depth, geometry[i]);
      // Binning by the TRUE pose, whatever the model was given.
      acc.addFrame(depth, chunk[i].depth, rec.pose);
      DepthMetricsAccumulator one;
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
      if (baseline) {
        const cv::Mat bdepth = depthToSource(baseline->mean_depth, geometry[i]);
        base_acc.addFrame(bdepth, chunk[i].depth, rec.pose);
        DepthMetricsAccumulator bone;
        bone.addFrame(bdepth, chunk[i].depth, rec.pose);
        fj["baseline_metrics"] = depthErrorMetricsToJson(bone.result().overall.pooled);
      }
      frames_json.push_back(std::move(fj));
    }
    if (progress) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::size_t done = begin + n;
      std::fprintf(stderr, "\reval: %zu/%zu frames, %.1f frames/s   ", done, rows.size(), done / std::max(1e-9, s));
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const DepthMetricsResult result = acc.result();
  DepthMetricsResult base_result;
  if (baseline) base_result = base_acc.result();

  // ---- JSON ----
  std::error_code ec;
  json out;
  out["format"] = "pose_aware_depth.eval/1";
  out["project_version"] = PADEPTH_VERSION;
  out["model"] = {{"path", run.model_path},
                  {"absolute_path", fs::absolute(run.model_path, ec).lexically_normal().string()},
                  {"architecture", contract.architecture},
                  {"pose_encoding", poseEncodingName(contract.pose_encoding)},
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
                   {"frames_used", result.overall.frames_used},
                   {"frames_skipped", result.overall.frames_skipped},
                   {"frames_without_coverage", result.overall.frames_without_coverage},
                   {"frames_pose_outside_room", run.pose_outside_room},
                   {"valid_pixels", result.overall.valid_pixels},
                   {"covered_pixels", result.overall.covered_pixels}};
  out["metrics"] = result.toJson();
  if (baseline) {
    out["baseline"] = {{"kind", "average_depth_map"},
                       {"description", "per-pixel mean of the training frames' valid depth (finite, in [1, 10] m) "
                                       "at the model's input size, resized back to each test frame"},
                       {"data", baseline->data_dir},
                       {"list", baseline->list_path},
                       {"training_frames", baseline->frames},
                       {"defined_pixel_fraction", baseline->valid_fraction},
                       {"metrics", base_result.toJson()}};
  } else {
    out["baseline"] = nullptr;
  }
  out["warnings"] = warnings;
  out["run"] = {{"threads", run.threads}, {"batch", run.batch}, {"wall_s", run.wall_s}};
  out["frames"] = frames_json;
  writeText(json_path, out.dump(1) + "\n", "json");

  if (!report_path.empty()) {
    writeText(report_path,
              markdownReport(run, contract, result, baseline.get(), baseline ? &base_result : nullptr, warnings),
              "report");
  }
  if (!plot_path.empty()) {
    std::vector<std::string> names = {fileName(run.model_path)};
    std::vector<const DepthMetricsResult*> results = {&result};
    if (baseline) {
      names.push_back("average depth map (training set)");
      results.push_back(&base_result);
    }
    BreakdownPlotData d = breakdownPlotData(run.axis, run.plot_metric, names, results);
    d.count_label = "test frames";
    writeBreakdownPlot(plot_path, d);
  }

  // ---- summary on stdout ----
  const DepthMetricsGroup& g = result.overall;
  std::printf("%s on %s (%zu frames listed, %lld used, %lld skipped):\n", fileName(run.model_path).c_str(),
              run.list_path.c_str(), run.frames_listed, static_cast<long long>(g.frames_used),
              static_cast<long long>(g.frames_skipped));
  std::printf("  pooled (headline): AbsRel %s  RMSE %s m  delta1 %s  coverage %s\n", fmt(g.pooled.abs_rel).c_str(),
              fmt(g.pooled.rmse).c_str(), fmt(g.pooled.delta1).c_str(), fmt(g.coverage).c_str());
  std::printf("  per-image mean:    AbsRel %s  RMSE %s m  delta1 %s\n", fmt(g.per_image_mean.abs_rel).c_str(),
              fmt(g.per_image_mean.rmse).c_str(), fmt(g.per_image_mean.delta1).c_str());
  if (baseline) {
    std::printf("  average depth map: AbsRel %s  RMSE %s m  delta1 %s (pooled)\n",
                fmt(base_result.overall.pooled.abs_rel).c_str(), fmt(base_result.overall.pooled.rmse).c_str(),
                fmt(base_result.overall.pooled.delta1).c_str());
  }
  std::printf("  wrote %s%s%s%s%s (%.1f s)\n", json_path.c_str(), report_path.empty() ? "" : ", ",
              report_path.c_str(), plot_path.empty() ? "" : ", ", plot_path.c_str(), run.wall_s);
  return 0;
}

}  // namespace
PADEPTH_REGISTER_VERB("eval", "evaluate a depth model on a dataset list (pooled, per-image, per pose bin)", runEval);
}  // namespace pose_aware_depth
