// 7-Scenes (and ScanNet's exported frames) folders for the import (dataset_import.h).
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

SourceScene scanSevenScenesFolder(const fs::path& dir, int scene_id, const fs::path& src,
                                  const ImportOptions& o) {
  SourceScene s;
  s.scene_id = scene_id;
  s.source = dir.string();
  s.invalid_65535 = true;
  s.depth_scale = 0.001;
  const std::regex re("frame-([0-9]+)\\.(color\\.png|color\\.jpg|depth\\.png|pose\\.txt)");
  std::map<long long, std::map<std::string, std::string>> by_frame;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (!std::regex_match(name, m, re)) continue;
    by_frame[std::stoll(m[1].str())][m[2].str()] = e.path().string();
  }
  if (by_frame.empty()) return s;  // the caller says what it does with an empty folder
  for (const auto& kv : by_frame) {
    char stem[64];
    std::snprintf(stem, sizeof(stem), "frame-%06lld", kv.first);
    const fs::path base = dir / stem;
    SourceFrame f;
    const auto& files = kv.second;
    if (files.count("color.png")) f.colour = files.at("color.png");
    else if (files.count("color.jpg")) f.colour = files.at("color.jpg");
    else throw InputError(base.string() + ".color.png: missing (each frame needs a colour image, .png or .jpg)");
    if (!files.count("depth.png")) throw InputError(base.string() + ".depth.png: missing depth image");
    f.depth = files.at("depth.png");
    if (!files.count("pose.txt")) throw InputError(base.string() + ".pose.txt: missing pose file");
    f.pose_what = files.at("pose.txt");
    const std::vector<double> v = numbersIn(f.pose_what);
    if (v.size() != 16)
      throw InputError(f.pose_what + ": expected 16 numbers (a 4x4 camera-to-world matrix), got " +
                       std::to_string(v.size()));
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = v[i];
    f.T = orthonormalisePose(M, o.rigid_tolerance, f.pose_what);
    f.has_pose = true;
    s.frames.push_back(f);
  }
  // Intrinsics: the sequence's file, else the source folder's, else the dataset's default.
  s.k.fx = s.k.fy = 585.0;
  s.k.cx = 320.0;
  s.k.cy = 240.0;
  std::error_code ec;
  for (const fs::path& p : {dir / "camera-intrinsics.txt", src / "camera-intrinsics.txt"}) {
    if (!fs::is_regular_file(p, ec)) continue;
    const std::vector<double> v = numbersIn(p.string());
    if (v.size() != 9) {
      throw InputError(p.string() + ": expected a 3x3 intrinsic matrix [fx 0 cx; 0 fy cy; 0 0 1] (9 numbers), got " +
                       std::to_string(v.size()) + " numbers");
    }
    if (!(v[0] > 0) || !(v[4] > 0)) {
      throw InputError(p.string() + ": the focal lengths must be positive pixels, got fx " + fmt(v[0]) + " and fy " +
                       fmt(v[4]) + " (the matrix is [fx 0 cx; 0 fy cy; 0 0 1]); fix the file, or give --intrinsics "
                       "FX,FY,CX,CY");
    }
    if (v[1] != 0 || v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1) {
      throw InputError(p.string() + ": expected a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1]: the skew and the last row "
                       "must be 0 0 and 0 0 1");
    }
    s.k.fx = v[0];
    s.k.fy = v[4];
    s.k.cx = v[2];
    s.k.cy = v[5];
    break;
  }
  if (o.manual_intrinsics) {
    s.k.fx = o.fx;
    s.k.fy = o.fy;
    s.k.cx = o.cx;
    s.k.cy = o.cy;
  }
  return s;
}

}  // namespace

std::vector<SourceScene> scanSevenScenes(const ImportOptions& o, ImportReport* report) {
  const fs::path src(o.src);
  std::vector<std::pair<int, fs::path>> seqs;
  const std::regex re("seq-([0-9]+)");
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(src)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    // is_directory with an error code: a link loop among the entries is no folder, not an exception.
    if (e.is_directory(ec) && std::regex_match(name, m, re)) seqs.emplace_back(std::stoi(m[1].str()), e.path());
  }
  std::sort(seqs.begin(), seqs.end());
  const std::string layout = "frame-XXXXXX.color.png / .depth.png / .pose.txt files (expected the 7-Scenes layout, "
                             "or seq-NN/ sub-folders of it)";
  std::vector<SourceScene> out;
  if (seqs.empty()) {
    out.push_back(scanSevenScenesFolder(src, 0, src, o));
    if (out.back().frames.empty()) throw InputError(src.string() + ": no " + layout);
    return out;
  }
  // One empty sequence folder (an aborted download, a placeholder) is skipped with a note, not fatal.
  for (const auto& s : seqs) {
    SourceScene scene = scanSevenScenesFolder(s.second, s.first, src, o);
    if (scene.frames.empty()) {
      report->notes.push_back(s.second.string() + ": no frame files, skipped (scene " + std::to_string(s.first) +
                              " is not imported)");
      continue;
    }
    out.push_back(std::move(scene));
  }
  if (out.empty()) throw InputError(src.string() + ": every seq-NN folder is empty: no " + layout);
  return out;
}

}  // namespace import_detail
}  // namespace pose_aware_depth
