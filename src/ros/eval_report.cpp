#include "pose_aware_depth/ros/eval_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "pose_aware_depth/core/evaluation/breakdown_plot.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/staged_file.h"
#include "pose_aware_depth/core/geometry/pose_bins.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180.0;

json numberOrNull(double v) { return std::isfinite(v) ? json(v) : json(); }

json poseJson(const CameraPose& p) {
  return {{"pitch_deg", p.pitch / kDeg}, {"roll_deg", p.roll / kDeg}, {"height_m", p.height}};
}

std::string fmt(double v, int decimals = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// A range bound as written on the command line: 0.25, 1, 10.
std::string fmtMetres(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

void writeFile(const std::string& path, const std::string& text) {
  StagedFile staged(path);  // complete or absent: written under a temporary name, then renamed
  std::ofstream f(staged.path(), std::ios::binary);
  if (!f) throw InputError("report: cannot write '" + path + "' (does the folder exist? permissions?)");
  f << text;
  f.close();
  if (!f) throw InputError("report: writing '" + path + "' failed (disk full?)");
  staged.commit();
}

std::vector<DepthMetricsResult> results(const EvalReport& r) {
  std::vector<DepthMetricsResult> out;
  for (const ModelScore* m : r.models) out.push_back(m->result());
  return out;
}

}  // namespace

const char* priorSourceName(PriorSource s) {
  switch (s) {
    case PriorSource::kImu: return "imu";
    case PriorSource::kTf: return "tf";
    case PriorSource::kFixed: return "fixed";
    case PriorSource::kPredicted: return "predicted";
    case PriorSource::kNone: return "none";
  }
  return "none";
}

// ---- ModelScore ------------------------------------------------------------------------------------

ModelScore::ModelScore(std::string label, std::string path, double min_m, double max_m)
    : label_(std::move(label)),
      path_(std::move(path)),
      min_m_(min_m),
      max_m_(max_m),
      acc_(min_m, max_m),
      unaligned_acc_(min_m, max_m) {}

DepthMetricsGroup ModelScore::addFrame(double stamp_s, const cv::Mat& depth, const cv::Mat& ground_truth,
                                       const CameraPose& true_pose, const PosePriorInfo* prior) {
  DepthMetricsAccumulator one(min_m_, max_m_);
  one.addFrame(depth, ground_truth, true_pose);  // throws before anything is recorded
  acc_.merge(one);
  const DepthMetricsGroup g = one.result().overall;
  ++frames_;
  json rec = {{"stamp", stamp_s},
              {"true_pose", poseJson(true_pose)},
              {"skipped", g.frames_skipped > 0},
              {"metrics", depthErrorMetricsToJson(g.pooled)},
              {"valid_pixels", g.valid_pixels},
              {"coverage", numberOrNull(g.coverage)}};
  const bool has_pose = prior != nullptr && prior->source != PriorSource::kNone && std::isfinite(prior->pitch);
  if (prior != nullptr) {
    json pj = {{"source", priorSourceName(prior->source)},
               {"height_source", priorSourceName(prior->height_source)},
               {"age_s", prior->age_s},
               {"stale", prior->stale},
               {"outside_room", prior->outside_room}};
    if (has_pose) {
      pj["pitch_deg"] = prior->pitch / kDeg;
      pj["roll_deg"] = prior->roll / kDeg;
      pj["height_m"] = prior->height;
    }
    rec["prior"] = pj;
  } else {
    rec["prior"] = nullptr;
  }
  if (has_pose) {
    const double e[3] = {std::abs(prior->pitch - true_pose.pitch),
                         std::abs(std::remainder(prior->roll - true_pose.roll, 2.0 * M_PI)),
                         std::abs(prior->height - true_pose.height)};
    for (int i = 0; i < 3; ++i) {
      err_sum_[i] += e[i];
      err_max_[i] = std::max(err_max_[i], e[i]);
    }
    ++pose_frames_;
  }
  records_.push_back(std::move(rec));
  return g;
}

void ModelScore::addUnalignedFrame(const cv::Mat& depth, const cv::Mat& ground_truth, const CameraPose& true_pose,
                                   const json& alignment) {
  DepthMetricsAccumulator one(min_m_, max_m_);
  one.addFrame(depth, ground_truth, true_pose);
  unaligned_acc_.merge(one);
  ++unaligned_frames_;
  if (!records_.empty()) {
    json& rec = records_.back();
    rec["alignment"] = alignment;
    rec["unaligned_metrics"] = depthErrorMetricsToJson(one.result().overall.pooled);
  }
}

json ModelScore::poseErrorJson() const {
  if (pose_frames_ == 0) return json();
  const double n = static_cast<double>(pose_frames_);
  return {{"frames", pose_frames_},
          {"description", "|pose given to the model - true pose|, over frames where a pose was given"},
          {"mean", {{"pitch_deg", err_sum_[0] / n / kDeg}, {"roll_deg", err_sum_[1] / n / kDeg}, {"height_m", err_sum_[2] / n}}},
          {"max", {{"pitch_deg", err_max_[0] / kDeg}, {"roll_deg", err_max_[1] / kDeg}, {"height_m", err_max_[2]}}}};
}

// ---- the report ------------------------------------------------------------------------------------

json evalReportJson(const EvalReport& r) {
  json out;
  out["format"] = "pose_aware_depth.bag_eval/1";
  out["tool"] = r.tool;
  out["project_version"] = PADEPTH_VERSION;
  out["source"] = r.source;
  out["pose_source"] = r.pose_source;
  out["true_pose"] = r.true_pose;
  out["binned_by"] = "true pose";
  out["depth_range_m"] = {r.depth_min_m, r.depth_max_m};
  out["headline"] = "pooled";
  out["complete"] = r.complete;
  out["counts"] = r.counts;
  out["warnings"] = r.warnings;
  out["wall_s"] = r.wall_s;
  json models = json::array();
  for (const ModelScore* m : r.models) {
    json e;
    e["label"] = m->label();
    e["path"] = m->path();
    e["model"] = m->info();
    e["counts"] = m->counts();
    e["counts"]["frames_scored"] = m->frameCount();
    e["pose_error"] = m->poseErrorJson();
    e["metrics"] = m->result().toJson();
    if (!m->alignment().is_null()) e["alignment"] = m->alignment();
    // As `padepth eval`: with an alignment, `metrics` are the aligned figures and an unaligned copy of
    // the same frames goes under `unaligned`.
    if (m->hasUnaligned()) e["unaligned"] = {{"metrics", m->unalignedResult().toJson()}};
    e["frames"] = m->frameRecords();
    models.push_back(std::move(e));
  }
  out["models"] = std::move(models);
  return out;
}

std::string evalSummaryTable(const EvalReport& r) {
  std::ostringstream o;
  std::size_t w = 5;
  for (const ModelScore* m : r.models) w = std::max(w, m->label().size());
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%-*s  %7s  %8s  %7s  %8s  %6s\n", static_cast<int>(w), "model", "AbsRel", "RMSE m",
                "delta1", "coverage", "used");
  o << buf;
  for (const ModelScore* m : r.models) {
    const DepthMetricsGroup g = m->result().overall;
    std::snprintf(buf, sizeof(buf), "%-*s  %7s  %8s  %7s  %8s  %6lld\n", static_cast<int>(w), m->label().c_str(),
                  fmt(g.pooled.abs_rel).c_str(), fmt(g.pooled.rmse, 3).c_str(), fmt(g.pooled.delta1).c_str(),
                  fmt(g.coverage, 3).c_str(), static_cast<long long>(g.frames_used));
    o << buf;
  }
  for (const ModelScore* m : r.models) {
    if (!m->hasUnaligned()) continue;
    const DepthMetricsGroup g = m->unalignedResult().overall;
    std::snprintf(buf, sizeof(buf), "%-*s  aligned (%s); without alignment: AbsRel %s, coverage %s\n",
                  static_cast<int>(w), m->label().c_str(), m->alignment().value("mode", std::string("?")).c_str(),
                  fmt(g.pooled.abs_rel).c_str(), fmt(g.coverage, 3).c_str());
    o << buf;
  }
  return o.str();
}

std::string evalReportMarkdown(const EvalReport& r) {
  const std::vector<DepthMetricsResult> res = results(r);
  std::ostringstream o;
  o << "# " << (r.title.empty() ? r.tool : r.title) << "\n\n";
  if (r.source.contains("bag")) o << "- bag: `" << r.source["bag"].get<std::string>() << "`\n";
  if (r.source.contains("duration_s") && r.source["duration_s"].is_number()) {
    o << "- sequence: " << fmt(r.source["duration_s"].get<double>(), 2) << " s";
    if (r.source.contains("image_topic")) o << ", images `" << r.source["image_topic"].get<std::string>() << "`";
    if (r.source.contains("gt_topic")) o << ", ground truth `" << r.source["gt_topic"].get<std::string>() << "`";
    o << "\n";
  }
  o << "- pose given to the models: " << r.pose_source << "\n";
  if (r.true_pose.contains("description")) o << "- true pose (binning): " << r.true_pose["description"].get<std::string>() << "\n";
  o << "- scored: ground truth finite and within [" << fmtMetres(r.depth_min_m) << ", " << fmtMetres(r.depth_max_m)
    << "] m at its own resolution; depth outside that range is not scored\n";
  o << "- models are scored on the same frames (a frame counts only when every model produced depth for it)\n";
  if (!r.complete) o << "- **incomplete**: reading stopped early; the results cover the frames read before that\n";
  o << "\n## Pooled metrics (headline)\n\nOver all scored pixels of all scored frames.\n\n";
  o << "| model | AbsRel | SqRel (m) | RMSE (m) | RMSlog | delta1 | delta2 | delta3 | coverage | frames used | "
       "skipped (no valid ground truth) |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < r.models.size(); ++i) {
    const DepthMetricsGroup& g = res[i].overall;
    const DepthErrorMetrics& m = g.pooled;
    o << "| " << r.models[i]->label() << " | " << fmt(m.abs_rel) << " | " << fmt(m.sq_rel) << " | " << fmt(m.rmse)
      << " | " << fmt(m.rms_log) << " | " << fmt(m.delta1) << " | " << fmt(m.delta2) << " | " << fmt(m.delta3)
      << " | " << fmt(g.coverage) << " | " << g.frames_used << " | " << g.frames_skipped << " |\n";
  }
  o << "\n## Per-image means\n\nEach frame's metric, then the mean over frames.\n\n";
  o << "| model | AbsRel | SqRel (m) | RMSE (m) | RMSlog | delta1 | delta2 | delta3 | frames in mean |\n"
    << "|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < r.models.size(); ++i) {
    const DepthMetricsGroup& g = res[i].overall;
    const DepthErrorMetrics& m = g.per_image_mean;
    o << "| " << r.models[i]->label() << " | " << fmt(m.abs_rel) << " | " << fmt(m.sq_rel) << " | " << fmt(m.rmse)
      << " | " << fmt(m.rms_log) << " | " << fmt(m.delta1) << " | " << fmt(m.delta2) << " | " << fmt(m.delta3)
      << " | " << g.frames_in_per_image_mean << " |\n";
  }
  bool any_aligned = false;
  for (const ModelScore* m : r.models) any_aligned = any_aligned || !m->alignment().is_null();
  if (any_aligned) {
    o << "\n## Alignment\n\n";
    for (const ModelScore* m : r.models) {
      if (m->alignment().is_null()) {
        o << "- **" << m->label() << "**: none (the model's output as it is)\n";
        continue;
      }
      o << "- **" << m->label() << "**: " << m->alignment().value("mode", std::string("?")) << ": "
        << m->alignment().value("description", std::string()) << "\n";
    }
    bool any_oracle = false;
    for (const ModelScore* m : r.models) any_oracle = any_oracle || m->alignment().value("oracle", false);
    if (any_oracle) {
      o << "\nmedian and lsq are oracle alignments: fitted per frame to that frame's ground truth, they report "
           "structure error only (the scale error is removed by the ground truth, which a robot does not have); "
           "floor uses only the pose prior and is a deployment figure.\n";
    }
    o << "\nThe tables above are the aligned figures; the same frames without alignment:\n\n"
      << "| model | AbsRel | SqRel (m) | RMSE (m) | RMSlog | delta1 | delta2 | delta3 | coverage |\n"
      << "|---|---|---|---|---|---|---|---|---|\n";
    for (const ModelScore* m : r.models) {
      if (!m->hasUnaligned()) continue;
      const DepthMetricsGroup g = m->unalignedResult().overall;
      const DepthErrorMetrics& x = g.pooled;
      o << "| " << m->label() << " | " << fmt(x.abs_rel) << " | " << fmt(x.sq_rel) << " | " << fmt(x.rmse) << " | "
        << fmt(x.rms_log) << " | " << fmt(x.delta1) << " | " << fmt(x.delta2) << " | " << fmt(x.delta3) << " | "
        << fmt(g.coverage) << " |\n";
    }
  }
  o << "\n## Models\n\n";
  for (const ModelScore* m : r.models) {
    o << "- **" << m->label() << "**: `" << m->path() << "`";
    if (m->info().contains("architecture")) {
      o << " (" << m->info()["architecture"].get<std::string>() << ", pose encoding "
        << m->info().value("pose_encoding", std::string("?")) << ")";
    }
    const json pe = m->poseErrorJson();
    if (!pe.is_null()) {
      o << "; pose given vs true: mean |error| " << fmt(pe["mean"]["pitch_deg"].get<double>(), 2) << " deg pitch, "
        << fmt(pe["mean"]["roll_deg"].get<double>(), 2) << " deg roll, " << fmt(pe["mean"]["height_m"].get<double>(), 3)
        << " m height (max " << fmt(pe["max"]["pitch_deg"].get<double>(), 2) << " deg, "
        << fmt(pe["max"]["roll_deg"].get<double>(), 2) << " deg, " << fmt(pe["max"]["height_m"].get<double>(), 3)
        << " m)";
    } else if (m->info().contains("uses_pose") && !m->info()["uses_pose"].get<bool>()) {
      o << "; takes no pose";
    }
    if (!m->counts().empty()) o << "; " << m->counts().dump();
    o << "\n";
  }
  o << "\n## Counts\n\n";
  for (auto it = r.counts.begin(); it != r.counts.end(); ++it) o << "- " << it.key() << ": " << it.value().dump() << "\n";
  if (!r.warnings.empty()) {
    o << "\n## Warnings\n\n";
    for (const std::string& w : r.warnings) o << "- " << w << "\n";
  }
  for (PoseAxis axis : {PoseAxis::kPitch, PoseAxis::kRoll, PoseAxis::kHeight}) {
    o << "\n## By true " << poseAxisName(axis) << " (pooled AbsRel per bin)\n\n| " << poseAxisName(axis)
      << " bin | frames |";
    for (const ModelScore* m : r.models) o << " " << m->label() << " |";
    o << "\n|---|---|";
    for (std::size_t i = 0; i < r.models.size(); ++i) o << "---|";
    o << "\n";
    std::set<int> bins;
    for (const DepthMetricsResult& x : res) {
      for (const DepthMetricsBin& b : x.bins(axis)) bins.insert(b.bin);
    }
    for (int bin : bins) {
      std::int64_t frames = 0;
      std::string cells;
      for (std::size_t i = 0; i < res.size(); ++i) {
        double v = std::numeric_limits<double>::quiet_NaN();
        for (const DepthMetricsBin& b : res[i].bins(axis)) {
          if (b.bin != bin) continue;
          v = b.stats.pooled.abs_rel;
          if (i == 0) frames = b.stats.frames_used + b.stats.frames_skipped;
        }
        cells += " " + fmt(v) + " |";
      }
      o << "| " << poseBinLabel(axis, bin) << " | " << frames << " |" << cells << "\n";
    }
  }
  o << "\n![AbsRel per true pitch bin](breakdown.png)\n";
  return o.str();
}

OutputRequest evalReportFolderOutput(const std::string& flag, const std::string& dir) {
  OutputRequest r;
  r.flag = flag;
  r.path = dir;
  r.folder = true;
  r.kind = "a report folder";
  r.ours = [](const std::string& d) -> std::string {
    std::ifstream f(fs::path(d) / "metrics.json", std::ios::binary);
    const std::string head((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (head.find("\"pose_aware_depth.bag_eval/1\"") != std::string::npos) return "";
    return describePath(d) + ", without an earlier report's metrics.json";
  };
  return r;
}

std::vector<std::string> writeEvalReport(const std::string& dir, const EvalReport& r) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) {
    throw InputError("report folder '" + dir + "' cannot be created (" + ec.message() + "); choose another --report");
  }
  std::vector<std::string> written;
  const std::string json_path = (fs::path(dir) / "metrics.json").string();
  writeFile(json_path, evalReportJson(r).dump(1) + "\n");
  written.push_back(json_path);
  std::string md = evalReportMarkdown(r);
  std::int64_t scored = 0;
  for (const ModelScore* m : r.models) scored += m->frameCount();
  const std::string png = (fs::path(dir) / "breakdown.png").string();
  if (scored > 0 && !r.models.empty()) {
    std::vector<std::string> names;
    std::vector<DepthMetricsResult> res = results(r);
    std::vector<const DepthMetricsResult*> ptrs;
    for (std::size_t i = 0; i < r.models.size() && i < static_cast<std::size_t>(kMaxBreakdownSeries); ++i) {
      names.push_back(r.models[i]->label());
      ptrs.push_back(&res[i]);
    }
    BreakdownPlotData d = breakdownPlotData(PoseAxis::kPitch, BreakdownMetric::kAbsRel, names, ptrs);
    d.title = "AbsRel per true pitch bin";
    d.count_label = "frames in the sequence";
    writeBreakdownPlot(png, d);
    written.push_back(png);
  } else {
    fs::remove(png, ec);  // never leave a figure of an earlier run beside these results
    md += "\n(no frame was scored: no breakdown figure)\n";
  }
  const std::string md_path = (fs::path(dir) / "report.md").string();
  writeFile(md_path, md);
  written.push_back(md_path);
  return written;
}

}  // namespace pose_aware_depth
