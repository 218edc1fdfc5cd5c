// padepth bag-eval: replays a bag offline through the nodelet's per-frame pipeline for one or more
// models and scores them against the bag's ground-truth depth (bag_eval.h, eval_report.h).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "bag_flags.h"
#include "cli.h"
#include "pose_aware_depth/core/outputs/depth_normalisation.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/floor/floor_scale_guard.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/ros/bag_eval.h"
#include "pose_aware_depth/ros/bag_output.h"
#include "pose_aware_depth/ros/eval_report.h"

namespace pose_aware_depth {
namespace {

int runBagEval(const std::vector<std::string>& raw_args) {
  // --model may be given several times; the shared parser keeps one value per flag, so collect them
  // here and hand it the first.
  std::vector<std::string> models, args;
  for (std::size_t i = 0; i < raw_args.size(); ++i) {
    const std::string& a = raw_args[i];
    if (a == "--model") {
      if (i + 1 >= raw_args.size()) throw cli::UsageError("--model needs a value (MODEL.pt)");
      models.push_back(raw_args[++i]);
    } else if (a.rfind("--model=", 0) == 0) {
      models.push_back(a.substr(8));
    } else {
      args.push_back(a);
    }
  }
  if (!models.empty()) {
    args.push_back("--model");
    args.push_back(models.front());
  }

  cli::ArgParser p("bag-eval",
                   "Replay a bag offline through the nodelet's per-frame pipeline (pose source + predictor) for one "
                   "or more models and score them against the bag's ground-truth depth: DIR/metrics.json, "
                   "DIR/report.md, DIR/breakdown.png.");
  p.option("bag", "BAG", "input bag (e.g. from `padepth synth-bag`)", "", true)
      .option("model", "MODEL.pt", "depth model; repeat --model to compare several side by side on the same frames",
              "", true)
      .option("report", "DIR", "output folder (created): metrics.json, report.md, breakdown.png", "", true);
  bag_flags::addPoseFlags(p, /*with_pose_model=*/true);
  p.option("align", "auto|none|median|lsq|floor|floor_scale",
           "alignment of the predictions before scoring. floor: to the pose prior's floor, as the nodelet does "
           "it (pooled over time; no ground truth: a deployment figure); floor_scale: metric models only, the "
           "floor's guarded scale correction, as the nodelet's align floor_scale; auto = floor for relative "
           "models, none for metric ones; median / lsq = per-image oracle alignments from the ground truth "
           "(median scaling; least squares: scale in depth, or scale and shift in disparity for inverse-depth "
           "models) that measure structure error only, as in `padepth eval`. When aligning, metrics.json's "
           "models[i].metrics are the aligned figures and models[i].unaligned.metrics the same frames without "
           "alignment (default: the config's align, else auto)");
  p.option("align-smoothing-s", "S", "time constant of the alignment's pooling, s (default: the config's, else 1)");
  p.option("floor-scale-min-support", "F",
           "align floor_scale: share of the image that must support a floor fit before its scale is applied "
           "(default: the config's floor_scale_min_support, else the guard's default, floor_scale_guard.h)");
  p.option("align-pooling", "lowpass|median",
           "pooling of the per-frame fits over time (core/floor/alignment_filter.h; default: the config's, else "
           "lowpass)");
  bag_flags::addTopicFlags(
      p, "ground-truth depth (32FC1 m, NaN invalid; 16UC1 mm; or CompressedImage compressedDepth), registered to "
         "the colour image");
  p.option("true-gravity-frame", "F", "gravity-aligned frame (z up) of the TRUE pose used for the breakdowns "
                                         "(default: the config's gravity_frame, else odom)")
      .option("true-floor-frame", "F", "floor frame (z = 0 on the floor) of the TRUE height (default: the config's "
                                       "floor_frame, else base_footprint)")
      .option("stamp-tolerance", "S", "largest stamp difference when pairing image, camera_info and ground truth, s",
              "0.001")
      .option("reorder-window", "S", "bag time read past a frame's stamp before it is processed (late tf / IMU), s",
              "0.5")
      .option("max-frames", "N", "stop after N scored frames (0: all)", "0")
      .option("depth-range", "MIN,MAX",
              "score ground truth in [MIN, MAX] m, the same range for every model (default 1,10: the paper's, "
              "comparable across models of any range; 0.25,1: the near range)", "1,10")
      .option("write-bag", "OUT.bag", "also write, per model, /bag_eval/<label>/depth/image, depth/camera_info, "
                                      "pose_prior and cpp_map at the image stamps (for rviz: rosbag play --clock "
                                      "BAG OUT.bag); with --align median|lsq the depth written is the unaligned "
                                      "output (the oracle alignment exists only where ground truth does)")
      .flag("write-bag-inputs", "with --write-bag: also copy the input messages read (a self-contained bag, "
                                "about twice the size)")
      .option("threads", "N", "LibTorch intra-op threads (0: one per core). Default 1: on a busy 2-core machine 2 "
                              "threads were 9x slower than 1 (docs/BAG_EVAL.md)", "1")
      .flag("no-reindex", "do not try `rosbag reindex` on a copy of a bag whose index is missing (truncated)")
      .flag("quiet", "no progress or warnings on stderr");
  p.epilog(
      "The bag is streamed in stamp order (never loaded whole). /tf and /tf_static feed a tf2 buffer, the IMU feeds\n"
      "each model's pose estimator, as in the live nodelet. Each colour image is paired with the ground truth of\n"
      "the same stamp; a frame is scored only when every model produced depth for it (models side by side on the\n"
      "same frames). Breakdowns bin by the TRUE pose from the bag's tf chain (gravity from --true-gravity-frame,\n"
      "height from --true-floor-frame), whatever pose the models were given.\n"
      "Scored: ground truth finite and within --depth-range (default [1, 10] m).\n"
      "--align median|lsq are oracle alignments from the ground truth, per image: they report structure error\n"
      "only (never reachable on a robot); --align floor uses only the pose prior: a fair deployment figure.\n"
      "Exit status: 0 when at least one frame was scored (a damaged bag gives partial results, flagged in the\n"
      "report), 1 when nothing could be evaluated or a model scored no pixel (coverage 0; the report still\n"
      "lists why), 2 for bad flags.\n\n"
      "examples:\n"
      "  padepth bag-eval --bag run.bag --model models/default_cpp_pda.pt --model models/default_vanilla.pt --report out/\n"
      "  padepth bag-eval --bag run.bag --model m.pt --pose-source tf --report out_tf --write-bag out_tf/pred.bag\n"
      "  padepth bag-eval --bag run.bag --model m.pt --config config/default.yaml --pose-source imu --report out");
  if (!p.parse(args)) return 0;

  BagEvalOptions o;
  o.bag_path = p.str("bag");
  o.model_paths = models;
  FramePipelineConfig& c = o.pipeline;
  bag_flags::applyPoseFlags(p, &c, /*with_pose_model=*/true);
  o.topics = bag_flags::topics(p);
  if (p.isSet("align")) {
    const std::string a = p.str("align");
    if (a == "median" || a == "lsq") {
      o.oracle = parseEvalAlignment(a);
    } else if (a == "auto" || a == "none" || a == "floor" || a == "floor_scale") {
      c.align = a;
    } else {
      throw cli::UsageError("--align must be auto, none, median, lsq, floor or floor_scale, got '" + a + "'");
    }
  }
  if (p.isSet("align-pooling")) {
    c.align_pooling = p.str("align-pooling");
    try {
      parseAlignmentPooling(c.align_pooling);
    } catch (const InputError& e) {
      throw cli::UsageError(std::string("--align-pooling: ") + e.what());
    }
  }
  if (p.isSet("floor-scale-min-support")) {
    c.floor_scale_guard.min_support_fraction = p.num("floor-scale-min-support");
    try {
      validateFloorScaleMinSupport(c.floor_scale_guard.min_support_fraction, "--floor-scale-min-support");
    } catch (const InputError& e) {
      throw cli::UsageError(e.what());
    }
  }
  if (p.isSet("align-smoothing-s")) {
    c.align_smoothing_s = p.num("align-smoothing-s");
    if (!(c.align_smoothing_s >= 0)) throw cli::UsageError("--align-smoothing-s must be >= 0 (0: no smoothing)");
  }
  o.true_gravity_frame = p.isSet("true-gravity-frame") ? p.str("true-gravity-frame") : c.pose.gravity_frame;
  o.true_floor_frame = p.isSet("true-floor-frame") ? p.str("true-floor-frame") : c.pose.floor_frame;
  o.stamp_tolerance_s = p.num("stamp-tolerance");
  if (o.stamp_tolerance_s < 0) throw cli::UsageError("--stamp-tolerance must be >= 0");
  o.reorder_window_s = p.num("reorder-window");
  if (o.reorder_window_s < 0) throw cli::UsageError("--reorder-window must be >= 0");
  o.max_frames = p.integer64("max-frames");
  try {
    const DepthRange r = parseDepthRangeText(p.str("depth-range"), DepthNormalisation::kLinear, "--depth-range");
    o.depth_min_m = r.min_m;
    o.depth_max_m = r.max_m;
  } catch (const InputError& e) {
    throw cli::UsageError(e.what());
  }
  if (o.max_frames < 0) throw cli::UsageError("--max-frames must be >= 0");
  if (p.isSet("write-bag")) o.write_bag_path = p.str("write-bag");
  o.write_bag_inputs = p.on("write-bag-inputs");
  if (o.write_bag_inputs && o.write_bag_path.empty()) throw cli::UsageError("--write-bag-inputs needs --write-bag OUT.bag");
  o.reindex_truncated = !p.on("no-reindex");
  const int threads = p.integer("threads");
  if (threads < 0) throw cli::UsageError("--threads must be >= 0 (0: one per core)");
  std::string report_dir = p.str("report");
  const bool quiet = p.on("quiet");
  const bool tty = isatty(2) != 0;
  o.warn = [&](const std::string& w) {
    if (!quiet) std::cerr << (tty ? "\n" : "") << "padepth bag-eval: warning: " << w << "\n";
  };
  int last_decile = -1;
  o.progress = [&](const BagEvalProgress& pr) {
    if (quiet) return;
    const int decile = static_cast<int>(pr.bag_fraction * 10);
    if (!tty && decile == last_decile) return;
    last_decile = decile;
    std::fprintf(stderr, "%sbag-eval: %3.0f %% of the bag, %lld frames processed, %lld scored%s", tty ? "\r" : "",
                 100.0 * pr.bag_fraction, static_cast<long long>(pr.frames_processed),
                 static_cast<long long>(pr.frames_scored), tty ? "   " : "\n");
  };
  setTorchThreads(threads);
  {
    // The outputs before the evaluation: none is an input of the run; the report folder is empty or
    // an earlier report, --write-bag replaces only a bag padepth wrote.
    std::vector<std::pair<std::string, std::string>> inputs = {{"--bag", o.bag_path}};
    for (const std::string& m : o.model_paths) inputs.emplace_back("--model", m);
    if (p.isSet("config")) inputs.emplace_back("--config", p.str("config"));
    if (!c.pose_model_path.empty()) inputs.emplace_back("--pose-model", c.pose_model_path);
    OutputRequest report = evalReportFolderOutput("--report", report_dir);
    report.inputs = inputs;
    report_dir = checkOutputPath(report);
    if (!o.write_bag_path.empty()) {
      OutputRequest bag = bagFileOutput("--write-bag", o.write_bag_path);
      bag.inputs = inputs;
      o.write_bag_path = checkOutputPath(bag);
    }
    // The report folder first: a --write-bag inside it then works, and an unwritable folder fails
    // before the evaluation rather than after it.
    std::error_code ec;
    std::filesystem::create_directories(report_dir, ec);
    if (!std::filesystem::is_directory(report_dir, ec)) {
      throw InputError("--report '" + report_dir + "' cannot be created: " + ec.message());
    }
  }

  BagEvalResult r;
  try {
    r = evaluateBag(o);
  } catch (const EvalOptionsError& e) {
    throw cli::UsageError(e.what());
  }
  if (!quiet) {
    std::fprintf(stderr, "%sbag-eval: done, %lld frames processed, %lld scored\n", tty ? "\r" : "",
                 static_cast<long long>(r.frames_processed), static_cast<long long>(r.frames_scored));
  }
  const std::vector<std::string> written = writeEvalReport(report_dir, r.report);

  // Said on stdout, so also under --quiet: a damaged bag is never reported as merely short.
  std::string incomplete;
  if (r.report.source.contains("damage")) {
    incomplete = " -- INCOMPLETE: the bag is damaged (" + r.report.source["damage"].get<std::string>() +
                 ") and was read from a reindexed copy; messages after the damage are lost, partial results";
  } else if (!r.report.complete) {
    incomplete = " -- INCOMPLETE: reading stopped early, partial results";
  }
  std::printf("%s: %lld frames processed, %lld scored (pose source %s), %.1f s, %.2f frames/s%s\n", o.bag_path.c_str(),
              static_cast<long long>(r.frames_processed), static_cast<long long>(r.frames_scored),
              r.report.pose_source.c_str(), r.report.wall_s,
              r.report.wall_s > 0 ? r.frames_processed / r.report.wall_s : 0.0, incomplete.c_str());
  std::printf("%s", evalSummaryTable(r.report).c_str());
  std::printf("pooled metrics (headline) over the same frames for every model; depth scored in [%g, %g] m; 'used': "
              "frames with at least one valid ground-truth pixel\n", r.report.depth_min_m, r.report.depth_max_m);
  for (const std::string& w : written) std::printf("wrote %s\n", w.c_str());
  if (!r.written_bag.empty()) std::printf("wrote %s\n", r.written_bag.c_str());
  if (r.frames_scored == 0) {
    std::cerr << "padepth bag-eval: nothing could be evaluated: no frame had a colour image, camera_info, ground truth, "
                 "a true pose from tf and depth from every model";
    if (!r.report.warnings.empty()) {
      std::cerr << ". Reasons:\n";
      for (const std::string& w : r.report.warnings) std::cerr << "  - " << w << "\n";
    } else {
      std::cerr << "\n";
    }
    return 1;
  }
  // A model without a single scored pixel (all-NaN or non-positive output) has no result to compare.
  int rc = 0;
  for (const ModelScore* m : r.report.models) {
    if (m->result().overall.coverage > 0) continue;
    std::cerr << "padepth bag-eval: nothing was scored for model " << m->label() << " (" << m->path()
              << "): it gave no finite positive depth on any ground-truth pixel of " << r.frames_scored
              << " frames (coverage 0; an all-NaN or non-positive output)\n";
    rc = 1;
  }
  return rc;
}

}  // namespace
PADEPTH_REGISTER_VERB("bag-eval", "evaluate depth models on a bag through the nodelet's pipeline (metrics, report, plot)",
                      runBagEval);
}  // namespace pose_aware_depth
