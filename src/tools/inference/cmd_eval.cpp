// padepth eval: evaluates a depth model on a dataset folder's frame list (CONVENTIONS.md, "Depth
// targets, evaluation and binning"): pooled metrics (the headline, as in the paper) and per-image
// means, coverage, skipped frames, and a breakdown by pose bin of the TRUE pose, as JSON, a markdown
// report and a figure like the paper's Figure 4 (breakdown_plot.h). The engine is the inference
// layer's evaluateDataset (dataset_evaluation.h); this verb parses flags and writes the files.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "pose_aware_depth/core/evaluation/breakdown_plot.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/base/staged_file.h"
#include "pose_aware_depth/inference/dataset_evaluation.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;

constexpr double kDeg = M_PI / 180.0;

std::string fmt(double v, int decimals = 4) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string fileName(const std::string& path) { return fs::path(path).filename().string(); }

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
      .option("align", "none|median|lsq|floor|floor_scale",
              "alignment of the prediction before scoring: none; median / lsq = per-image oracle alignments "
              "from the ground truth (structure only, not deployable); floor = from the pose prior given to the "
              "model (a deployment figure; refused frames are uncovered); floor_scale = metric models only: the "
              "floor's scale correction where the fit is strong, else the model's own scale. JSON metrics are "
              "then the aligned figures, an unaligned copy under 'unaligned'; the floor modes add per-frame "
              "diagnostics against the ground truth (alignment.diagnostics)",
              "none")
      .option("floor-band", "B",
              "floor modes: |ln(aligned / floor depth)| below which a pixel supports the floor (floor_alignment.h)",
              "0.08")
      .option("floor-plane-tolerance", "T",
              "floor modes: relative tolerance of the plane test on the prediction's gradient; 0 turns it off",
              "0.7")
      .option("floor-scale-min-support", "F",
              "--align floor_scale: share of the image that must support a floor fit before its scale is applied "
              "(floor_scale_guard.h)",
              [] {
                std::ostringstream o;
                o << FloorScaleGuard{}.min_support_fraction;  // the guard's own default, one copy
                return o.str();
              }())
      .option("threads", "N", "LibTorch intra-op threads (0: one per core)", "0")
      .option("device", "cpu|cuda|cuda:N", "where the model runs (CUDA needs a CUDA LibTorch, see docs/DISTRIBUTED.md)", "cpu")
      .option("batch", "N", "frames per forward pass", "8")
      .option("depth-range", "MIN,MAX",
              "score ground truth in [MIN, MAX] m (default: the model contract's range, [1, 10] m for the paper's "
              "models, [0.25, 10] m for the robot models); e.g. 1,10 to compare with the paper's tables, 0.25,1 "
              "for the near range on its own")
      .flag("quiet", "no progress line on stderr");
  p.epilog(
      "Metrics (CONVENTIONS.md): on pixels whose ground truth is finite and within the evaluated range (the\n"
      "model's own, or --depth-range; the JSON's depth_range says which), at the ground\n"
      "truth's resolution (predictions are resized back; NaN outside the model's centre crop). Non-finite\n"
      "predictions lower the coverage and are not scored; frames without a valid pixel are skipped and\n"
      "counted. Pooled over all pixels is the headline (as in the paper); per-image means are reported beside.\n"
      "Breakdowns always bin by the TRUE pose (frames.csv), also with noisy or predicted poses.\n"
      "Depth outside the model's range cannot be predicted by it.\n\n"
      "Relative models (output kind relative_depth / relative_inverse_depth, scripts/wrap_model.py) need\n"
      "--align: lsq fits scale (depth) or scale and shift in inverse depth per image from the ground truth,\n"
      "median matches medians (and, for inverse depth, mean absolute deviations); both measure structure\n"
      "only. floor fits the same from the pose prior alone (floor_alignment.h), as the nodelet does.\n"
      "Metric models: floor_scale corrects a constant scale error (another camera or domain) from the same\n"
      "fit, frame by frame, only where it is strong (floor_scale_guard.h); floor_scale on a relative model\n"
      "is a usage error (exit 2).\n\n"
      "Blind models (pose encoding blind) are compared with the average-depth-map baseline: the per-pixel\n"
      "mean of the training frames' valid depth (--baseline-list, from --baseline-data or --data) at the model's\n"
      "input size, scored on the same test frames like a prediction.\n\n"
      "Outputs (--json, --report, --plot) are never an input of the run and replace only a file of their own\n"
      "kind (an eval JSON, an eval report, a PNG). Exit status: 0; 1 when nothing could be scored (no listed\n"
      "frame has ground truth in range, or the model gave no finite positive depth: coverage 0), the files\n"
      "are still written; 2 for bad flags or an output that may not be written.\n\n"
      "examples:\n"
      "  padepth eval --model models/default_cpp_pda.pt --data data/interiornet --list splits/test.txt \\\n"
      "    --json out/cpp_pda.json --report out/cpp_pda.md --plot out/cpp_pda_pitch.png\n"
      "  padepth eval --model m.pt --data D --list splits/test.txt --pose-noise-pitch-deg 5 --json noisy.json\n"
      "  padepth eval --model m.pt --data D --list splits/test.txt --pose-source predicted \\\n"
      "    --pose-model models/pose_regressor.pt --json pred.json\n"
      "  padepth eval --model blind.pt --data D --list splits/test.txt --baseline-list splits/train.txt --json b.json\n"
      "  padepth eval --model midas_wrapped.pt --data D --list splits/test.txt --align floor --json floor.json");
  if (!p.parse(args)) return 0;

  DatasetEvalOptions run;
  run.model_path = p.str("model");
  run.data_dir = p.str("data");
  run.list = p.str("list");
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
  BreakdownMetric plot_metric = BreakdownMetric::kAbsRel;
  try {
    run.align = parseEvalAlignment(p.str("align"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--align: ") + e.what());
  }
  try {
    plot_metric = parseBreakdownMetric(p.str("plot-metric"));
  } catch (const InputError& e) {
    throw cli::UsageError(std::string("--plot-metric: ") + e.what());
  }
  run.noise.pitch_rad = nonNegative(p, "pose-noise-pitch-deg") * kDeg;
  run.noise.roll_rad = nonNegative(p, "pose-noise-roll-deg") * kDeg;
  run.noise.height_m = nonNegative(p, "pose-noise-height-m");
  const long long seed = p.integer64("noise-seed");
  if (seed < 0) throw cli::UsageError("--noise-seed must be >= 0");
  run.noise.seed = static_cast<std::uint64_t>(seed);
  run.floor.inlier_band = p.num("floor-band");
  if (!(run.floor.inlier_band > 0)) throw cli::UsageError("--floor-band must be > 0 (0.08: an 8 % band)");
  run.floor.gradient_tolerance = p.num("floor-plane-tolerance");
  if (!(run.floor.gradient_tolerance >= 0)) throw cli::UsageError("--floor-plane-tolerance must be >= 0 (0: off)");
  if ((p.isSet("floor-band") || p.isSet("floor-plane-tolerance")) && !isFloorAlignment(run.align)) {
    throw cli::UsageError("--floor-band and --floor-plane-tolerance tune --align floor or floor_scale; add one");
  }
  run.floor_scale_guard.min_support_fraction = p.num("floor-scale-min-support");
  try {
    validateFloorScaleMinSupport(run.floor_scale_guard.min_support_fraction, "--floor-scale-min-support");
  } catch (const InputError& e) {
    throw cli::UsageError(e.what());
  }
  if (p.isSet("floor-scale-min-support") && run.align != EvalAlignment::kFloorScale) {
    throw cli::UsageError("--floor-scale-min-support tunes --align floor_scale; add it");
  }
  run.batch = p.integer("batch");
  if (p.isSet("depth-range")) {
    try {
      const DepthRange r = parseDepthRangeText(p.str("depth-range"), DepthNormalisation::kLinear, "--depth-range");
      run.depth_range_set = true;
      run.depth_min_m = r.min_m;
      run.depth_max_m = r.max_m;
    } catch (const InputError& e) {
      throw cli::UsageError(e.what());
    }
  }
  if (run.batch < 1) throw cli::UsageError("--batch must be >= 1");
  run.threads = p.integer("threads");
  if (run.threads < 0) throw cli::UsageError("--threads must be >= 0 (0: one per core)");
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
  if (p.isSet("baseline-list")) run.baseline_list = p.str("baseline-list");
  if (p.isSet("baseline-data")) run.baseline_data = p.str("baseline-data");
  run.no_baseline = p.on("no-baseline");
  run.progress = !p.on("quiet") && isatty(2);
  run.log = &std::cerr;
  checkWritable(json_path, "json");
  checkWritable(report_path, "report");
  checkWritable(plot_path, "plot");
  std::string plot_ext = fs::path(plot_path).extension().string();
  std::transform(plot_ext.begin(), plot_ext.end(), plot_ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!plot_path.empty() && plot_ext != ".png") {
    throw cli::UsageError("--plot '" + plot_path + "' must end in .png");
  }
  // No output may be an input of the run, nor replace a file that eval did not write.
  std::vector<std::pair<std::string, std::string>> inputs = {
      {"--model", run.model_path}, {"--data", run.data_dir}, {"--list", run.list}};
  if (!run.pose_model_path.empty()) inputs.emplace_back("--pose-model", run.pose_model_path);
  if (!run.baseline_list.empty()) inputs.emplace_back("--baseline-list", run.baseline_list);
  auto checked = [&](OutputRequest r) {
    r.inputs = inputs;
    return checkOutputPath(r);
  };
  checked(fileOutput("--json", json_path, "{", "an eval JSON file"));
  if (!report_path.empty()) checked(fileOutput("--report", report_path, "# padepth eval", "an eval report"));
  if (!plot_path.empty()) checked(arrayFileOutput("--plot", plot_path));

  run.device = p.str("device");
  DatasetEvalOutput r;
  try {
    r = evaluateDataset(run);
  } catch (const EvalOptionsError& e) {
    throw cli::UsageError(e.what());
  }
  writeText(json_path, r.json.dump(1) + "\n", "json");
  if (!report_path.empty()) writeText(report_path, r.markdown, "report");
  if (!plot_path.empty()) {
    std::vector<std::string> names = {fileName(run.model_path)};
    std::vector<const DepthMetricsResult*> results = {&r.result};
    if (r.has_baseline) {
      names.push_back("average depth map (training set)");
      results.push_back(&r.baseline);
    }
    BreakdownPlotData d = breakdownPlotData(run.axis, plot_metric, names, results);
    d.count_label = "test frames";
    writeBreakdownPlot(plot_path, d);
  }

  // ---- summary on stdout ----
  const DepthMetricsGroup& g = r.result.overall;
  std::printf("%s on %s (%zu frames listed, %lld used, %lld skipped):\n", fileName(run.model_path).c_str(),
              r.list_path.c_str(), r.frames_listed, static_cast<long long>(g.frames_used),
              static_cast<long long>(g.frames_skipped));
  if (run.align != EvalAlignment::kNone) std::printf("  aligned with --align %s\n", evalAlignmentName(run.align));
  std::printf("  pooled (headline): AbsRel %s  RMSE %s m  delta1 %s  coverage %s\n", fmt(g.pooled.abs_rel).c_str(),
              fmt(g.pooled.rmse).c_str(), fmt(g.pooled.delta1).c_str(), fmt(g.coverage).c_str());
  std::printf("  per-image mean:    AbsRel %s  RMSE %s m  delta1 %s\n", fmt(g.per_image_mean.abs_rel).c_str(),
              fmt(g.per_image_mean.rmse).c_str(), fmt(g.per_image_mean.delta1).c_str());
  if (run.align != EvalAlignment::kNone) {
    std::printf("  without alignment: AbsRel %s  coverage %s (pooled)\n", fmt(r.unaligned.overall.pooled.abs_rel).c_str(),
                fmt(r.unaligned.overall.coverage).c_str());
  }
  if (r.has_baseline) {
    std::printf("  average depth map: AbsRel %s  RMSE %s m  delta1 %s (pooled)\n",
                fmt(r.baseline.overall.pooled.abs_rel).c_str(), fmt(r.baseline.overall.pooled.rmse).c_str(),
                fmt(r.baseline.overall.pooled.delta1).c_str());
  }
  std::printf("  wrote %s%s%s%s%s (%.1f s)\n", json_path.c_str(), report_path.empty() ? "" : ", ",
              report_path.c_str(), plot_path.empty() ? "" : ", ", plot_path.c_str(), r.wall_s);
  // Results without a single scored pixel are no result: say why and exit 1 (the files say it too).
  if (g.frames_used == 0) {
    std::fprintf(stderr, "padepth eval: nothing was scored: none of the %zu listed frames has ground truth in the "
                         "depth range (see the skipped frames above)\n", r.frames_listed);
    return 1;
  }
  if (!(g.coverage > 0)) {
    std::fprintf(stderr, "padepth eval: nothing was scored: the model gave no finite positive depth on any of the "
                         "ground-truth pixels of %lld frames (coverage 0; an all-NaN or non-positive output, see the "
                         "warnings above)\n", static_cast<long long>(g.frames_used));
    return 1;
  }
  return 0;
}

}  // namespace
PADEPTH_REGISTER_VERB("eval", "evaluate a depth model on a dataset list (pooled, per-image, per pose bin)", runEval);
}  // namespace pose_aware_depth
