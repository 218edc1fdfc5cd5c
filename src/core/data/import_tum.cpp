// TUM RGB-D folders for the import (dataset_import.h).
#include "import_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <system_error>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"

namespace pose_aware_depth {
namespace import_detail {

namespace fs = std::filesystem;

namespace {

struct StampedLine {
  double stamp = 0;
  std::vector<std::string> fields;  // after the stamp
  int line = 0;
};

std::vector<StampedLine> readStampedFile(const std::string& path, std::size_t fields) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot open the file (missing or unreadable)");
  std::vector<StampedLine> out;
  std::string line;
  int no = 0;
  while (std::getline(f, line)) {
    ++no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto b = line.find_first_not_of(" \t");
    if (b == std::string::npos || line[b] == '#') continue;
    std::istringstream s(line);
    StampedLine l;
    l.line = no;
    std::string tok;
    s >> tok;
    char* end = nullptr;
    l.stamp = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(l.stamp))
      throw InputError(path + ":" + std::to_string(no) + ": '" + tok + "' is not a timestamp");
    while (s >> tok) l.fields.push_back(tok);
    if (l.fields.size() != fields)
      throw InputError(path + ":" + std::to_string(no) + ": expected a stamp and " + std::to_string(fields) +
                       " fields, got " + std::to_string(l.fields.size()));
    out.push_back(l);
  }
  std::stable_sort(out.begin(), out.end(), [](const StampedLine& a, const StampedLine& b) { return a.stamp < b.stamp; });
  return out;
}

/// Index of the line with the nearest stamp, or -1 when the nearest is farther than max_gap.
int nearest(const std::vector<StampedLine>& v, double t, double max_gap) {
  if (v.empty()) return -1;
  const auto it = std::lower_bound(v.begin(), v.end(), t, [](const StampedLine& a, double x) { return a.stamp < x; });
  int best = -1;
  double gap = std::numeric_limits<double>::infinity();
  for (auto j : {it - v.begin() - 1, it - v.begin()}) {
    if (j < 0 || j >= static_cast<long>(v.size())) continue;
    const double g = std::abs(v[j].stamp - t);
    if (g < gap) {
      gap = g;
      best = static_cast<int>(j);
    }
  }
  return gap <= max_gap ? best : -1;
}

double number(const StampedLine& l, std::size_t i, const std::string& path) {
  char* end = nullptr;
  const double x = std::strtod(l.fields[i].c_str(), &end);
  if (end == l.fields[i].c_str() || *end != '\0' || !std::isfinite(x))
    throw InputError(path + ":" + std::to_string(l.line) + ": '" + l.fields[i] + "' is not a finite number");
  return x;
}

}  // namespace

std::vector<SourceScene> scanTum(const ImportOptions& o, ImportReport* report) {
  const fs::path src(o.src);
  SourceScene s;
  s.scene_id = 0;
  s.source = src.string();
  s.depth_scale = 1.0 / 5000.0;
  std::string cam = o.tum_camera;
  if (cam.empty()) {
    const std::string name = fs::absolute(src).lexically_normal().filename().string() + "/" +
                             fs::absolute(src).lexically_normal().parent_path().filename().string();
    for (const char* c : {"1", "2", "3"})
      if (name.find(std::string("freiburg") + c) != std::string::npos) cam = std::string("fr") + c;
  }
  if (o.manual_intrinsics) {
    s.k.fx = o.fx;
    s.k.fy = o.fy;
    s.k.cx = o.cx;
    s.k.cy = o.cy;
  } else if (cam == "fr1") {
    s.k.fx = 517.3; s.k.fy = 516.5; s.k.cx = 318.6; s.k.cy = 255.3;
  } else if (cam == "fr2") {
    s.k.fx = 520.9; s.k.fy = 521.0; s.k.cx = 325.1; s.k.cy = 249.7;
  } else if (cam == "fr3") {
    s.k.fx = 535.4; s.k.fy = 539.2; s.k.cx = 320.1; s.k.cy = 247.6;
  } else {
    throw InputError(src.string() + ": cannot tell the TUM camera (fr1, fr2, fr3) from the folder name; name it "
                                    "(--camera fr1|fr2|fr3) or give --intrinsics fx,fy,cx,cy");
  }
  // Distortion.
  std::vector<double> d;
  const std::string& dist = o.distortion;
  if (dist == "published") {
    if (cam == "fr1") d = {0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
    else if (cam == "fr2") d = {0.2312, -0.7849, -0.0033, -0.0001, 0.9172};
    else if (cam != "fr3")
      throw InputError("--distortion published needs a known TUM camera (fr1 or fr2; fr3 is rectified)");
  } else if (dist == "none" || dist.empty()) {
    if (dist.empty() && (cam == "fr1" || cam == "fr2"))
      throw InputError(src.string() + ": TUM " + cam + " colour images are distorted; pass --distortion published to "
                       "undistort them with the dataset's coefficients (or --distortion none if they are rectified)");
  } else {
    std::stringstream ss(dist);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
        throw InputError("--distortion: '" + dist + "' is not 'published', 'none' or k1,k2,p1,p2,k3");
      d.push_back(x);
    }
    if (d.size() != 5) throw InputError("--distortion: expected 5 coefficients k1,k2,p1,p2,k3, got " + std::to_string(d.size()));
  }
  if (!d.empty() && std::any_of(d.begin(), d.end(), [](double x) { return x != 0.0; }))
    s.dist = cv::Mat(d, true).reshape(1, 1);

  const std::string rgb_txt = (src / "rgb.txt").string(), depth_txt = (src / "depth.txt").string();
  const std::string gt_txt = (src / "groundtruth.txt").string(), acc_txt = (src / "accelerometer.txt").string();
  const std::vector<StampedLine> rgb = readStampedFile(rgb_txt, 1), depth = readStampedFile(depth_txt, 1);
  std::error_code ec;
  const bool has_gt = fs::is_regular_file(gt_txt, ec), has_acc = fs::is_regular_file(acc_txt, ec);
  const std::vector<StampedLine> gt = has_gt ? readStampedFile(gt_txt, 7) : std::vector<StampedLine>{};
  const std::vector<StampedLine> acc = has_acc ? readStampedFile(acc_txt, 3) : std::vector<StampedLine>{};
  if (rgb.empty()) throw InputError(rgb_txt + ": no frames listed");
  const StampedLine* previous = nullptr;
  for (const StampedLine& r : rgb) {
    // A stamp listed twice (a concatenated or re-exported rgb.txt) is one frame: the first line wins.
    if (previous && r.stamp == previous->stamp) {
      if (report->duplicate_stamps++ == 0) {
        std::ostringstream m;
        m << std::fixed << rgb_txt << ":" << r.line << ": stamp " << r.stamp << " repeats line " << previous->line;
        report->notes.push_back(m.str() + "; frames whose stamp repeats an earlier one are skipped (counted)");
      }
      continue;
    }
    previous = &r;
    const int di = nearest(depth, r.stamp, o.max_gap_s);
    const int gi = has_gt ? nearest(gt, r.stamp, o.max_gap_s) : -1;
    if (di < 0 || (has_gt && gi < 0)) {
      if (o.skip_unmatched) {
        ++report->skipped_unmatched;
        continue;
      }
      std::ostringstream m;
      m << rgb_txt << ":" << r.line << ": colour frame at stamp " << std::fixed << r.stamp << " has no "
        << (di < 0 ? depth_txt : gt_txt) << " entry within " << o.max_gap_s
        << " s; raise --max-gap or pass --skip-unmatched to skip (and count) such frames";
      throw InputError(m.str());
    }
    SourceFrame f;
    f.colour = (src / r.fields[0]).string();
    f.depth = (src / depth[di].fields[0]).string();
    if (has_gt) {
      const StampedLine& g = gt[gi];
      f.pose_what = gt_txt + ":" + std::to_string(g.line);
      const Eigen::Quaterniond q(number(g, 6, gt_txt), number(g, 3, gt_txt), number(g, 4, gt_txt), number(g, 5, gt_txt));
      if (std::abs(q.norm() - 1.0) > o.rigid_tolerance)
        throw InputError(f.pose_what + ": the quaternion has norm " + fmt(q.norm()) + ", not a rotation (|q| must be 1)");
      f.T.linear() = q.normalized().toRotationMatrix();
      f.T.translation() = Eigen::Vector3d(number(g, 0, gt_txt), number(g, 1, gt_txt), number(g, 2, gt_txt));
      f.has_pose = true;
    }
    if (has_acc) {
      const int ai = nearest(acc, r.stamp, std::max(o.max_gap_s, 0.1));
      if (ai >= 0) {
        f.accel = Eigen::Vector3d(number(acc[ai], 0, acc_txt), number(acc[ai], 1, acc_txt), number(acc[ai], 2, acc_txt));
        f.has_accel = f.accel.norm() > 1e-6;
      }
    }
    s.frames.push_back(f);
  }
  if (s.frames.empty()) throw InputError(rgb_txt + ": no colour frame has a matching depth (and ground truth) frame");
  return {s};
}

}  // namespace import_detail
}  // namespace pose_aware_depth
