// 7-Scenes and TUM RGB-D into dataset folders (dataset_import.h).
#include "pose_aware_depth/core/data/dataset_import.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <system_error>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/training/subset_sampler.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;

namespace {

/// One source frame before conversion.
struct SourceFrame {
  std::string colour, depth;  // paths
  std::string pose_what;      // where the pose came from (for messages)
  bool has_pose = false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // source world <- optical camera
  bool has_accel = false;
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

struct SourceScene {
  int scene_id = 0;
  std::string source;
  CameraIntrinsics k;  // width/height 0 until the first image is read
  double depth_scale = 0.001;      // metres per depth unit
  bool invalid_65535 = false;
  cv::Mat dist;                    // empty: no undistortion
  std::vector<SourceFrame> frames;
};

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

cv::Mat readImage(const std::string& path, int flags) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": missing image file");
  cv::Mat m;
  try {
    m = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": cannot decode the image (" + e.what() + ")");
  }
  if (m.empty()) throw InputError(path + ": cannot decode the image (corrupt or not an image)");
  return m;
}

/// Depth in metres (NaN invalid) from a 16-bit PNG.
cv::Mat readDepth(const std::string& path, const SourceScene& s) {
  const cv::Mat raw = readImage(path, cv::IMREAD_UNCHANGED);
  if (raw.type() != CV_16UC1)
    throw InputError(path + ": expected a 16-bit single-channel depth PNG, got a " + std::to_string(raw.channels()) +
                     "-channel image of depth " + std::to_string(raw.elemSize1() * 8) + " bits");
  cv::Mat m(raw.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < raw.rows; ++r) {
    const std::uint16_t* a = raw.ptr<std::uint16_t>(r);
    float* b = m.ptr<float>(r);
    for (int c = 0; c < raw.cols; ++c)
      b[c] = (a[c] == 0 || (s.invalid_65535 && a[c] == 65535)) ? nan : static_cast<float>(a[c] * s.depth_scale);
  }
  return m;
}

std::vector<double> numbersIn(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot open the file");
  std::vector<double> v;
  std::string tok;
  while (f >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
      throw InputError(path + ": '" + tok + "' is not a finite number");
    v.push_back(x);
  }
  return v;
}

// ---- 7-Scenes ---------------------------------------------------------------------------------------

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
  if (by_frame.empty())
    throw InputError(dir.string() + ": no frame-XXXXXX.color.png / .depth.png / .pose.txt files (expected the "
                                    "7-Scenes layout, or seq-NN/ sub-folders of it)");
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
    if (v.size() != 9 || !(v[0] > 0) || !(v[4] > 0) || v[1] != 0 || v[3] != 0 || v[6] != 0 || v[7] != 0 || v[8] != 1)
      throw InputError(p.string() + ": expected a 3x3 intrinsic matrix [fx 0 cx; 0 fy cy; 0 0 1] (9 numbers)");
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

std::vector<SourceScene> scanSevenScenes(const ImportOptions& o) {
  const fs::path src(o.src);
  std::vector<std::pair<int, fs::path>> seqs;
  const std::regex re("seq-([0-9]+)");
  for (const auto& e : fs::directory_iterator(src)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (e.is_directory() && std::regex_match(name, m, re)) seqs.emplace_back(std::stoi(m[1].str()), e.path());
  }
  std::sort(seqs.begin(), seqs.end());
  std::vector<SourceScene> out;
  if (seqs.empty()) {
    out.push_back(scanSevenScenesFolder(src, 0, src, o));
  } else {
    for (const auto& s : seqs) out.push_back(scanSevenScenesFolder(s.second, s.first, src, o));
  }
  return out;
}

// ---- TUM --------------------------------------------------------------------------------------------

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
  for (const StampedLine& r : rgb) {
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

/// Reads, checks and (TUM fr1/fr2) undistorts one frame: rgb CV_8UC3 R, G, B and depth metres.
void loadFrame(SourceScene* s, const SourceFrame& f, cv::Mat* rgb, cv::Mat* depth) {
  const cv::Mat bgr = readImage(f.colour, cv::IMREAD_COLOR);
  *depth = readDepth(f.depth, *s);
  if (depth->size() != bgr.size()) {
    std::ostringstream m;
    m << f.depth << ": depth is " << depth->cols << "x" << depth->rows << " but the colour image " << f.colour << " is "
      << bgr.cols << "x" << bgr.rows << " (colour and depth must have one size)";
    throw InputError(m.str());
  }
  if (s->k.width == 0) {
    s->k.width = bgr.cols;
    s->k.height = bgr.rows;
    s->k.validate(s->source + " intrinsics");
  } else if (bgr.cols != s->k.width || bgr.rows != s->k.height) {
    std::ostringstream m;
    m << f.colour << ": image is " << bgr.cols << "x" << bgr.rows << " but the sequence's first frame is " << s->k.width
      << "x" << s->k.height;
    throw InputError(m.str());
  }
  cv::cvtColor(bgr, *rgb, cv::COLOR_BGR2RGB);
  if (!s->dist.empty()) {
    cv::Mat K = (cv::Mat_<double>(3, 3) << s->k.fx, 0, s->k.cx, 0, s->k.fy, s->k.cy, 0, 0, 1);
    cv::Mat m1, m2;
    cv::initUndistortRectifyMap(K, s->dist, cv::Mat(), K, rgb->size(), CV_32FC1, m1, m2);
    cv::Mat r2, d2;
    cv::remap(*rgb, r2, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::remap(*depth, d2, m1, m2, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
              cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    *rgb = r2;
    *depth = d2;
  }
}

std::string tempFolderFor(const fs::path& out) {
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  for (int i = 0; i < 1000; ++i) {
    const fs::path p = parent / ("." + out.filename().string() + ".importing-" + std::to_string(i));
    std::error_code ec;
    if (!fs::exists(p, ec)) return p.string();
  }
  throw InputError(out.string() + ": cannot find a free temporary folder name beside it");
}

}  // namespace

ImportFormat parseImportFormat(const std::string& name) {
  if (name == "7scenes") return ImportFormat::kSevenScenes;
  if (name == "tum") return ImportFormat::kTum;
  throw InputError("import format '" + name + "' is not known; use 7scenes or tum");
}

Eigen::Isometry3d orthonormalisePose(const Eigen::Matrix4d& M, double tolerance, const std::string& what) {
  if (!M.allFinite()) throw InputError(what + ": the pose matrix has a non-finite value");
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance)
    throw InputError(what + ": the pose matrix's last row must be 0 0 0 1");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(2) = -U.col(2);
  const Eigen::Matrix3d Rn = U * V.transpose();
  const double err = (R - Rn).cwiseAbs().maxCoeff();
  if (err > tolerance || R.determinant() <= 0)
    throw InputError(what + ": the rotation part is not rigid (it differs from the nearest rotation by " + fmt(err) +
                     ", more than the tolerance " + fmt(tolerance) + "); is this a camera-to-world pose matrix?");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Rn;
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

ImportReport importDataset(const ImportOptions& o) {
  if (o.every < 1) throw InputError("--every must be >= 1");
  std::error_code ec;
  if (!fs::is_directory(o.src, ec)) throw InputError(o.src + ": not a folder (the dataset to import)");
  const fs::path out(o.out);
  if (fs::exists(out, ec)) throw InputError(o.out + ": already exists; choose a new output folder");
  ImportReport report;
  std::vector<SourceScene> scenes =
      o.format == ImportFormat::kSevenScenes ? scanSevenScenes(o) : scanTum(o, &report);

  // --every per sequence.
  for (SourceScene& s : scenes) {
    std::vector<SourceFrame> kept;
    for (std::size_t i = 0; i < s.frames.size(); i += static_cast<std::size_t>(o.every)) kept.push_back(s.frames[i]);
    s.frames.swap(kept);
  }

  const std::string tmp = tempFolderFor(out);
  try {
    createDatasetFolder(tmp);
    std::vector<FrameRecord> records;
    std::int64_t next_id = 0;
    for (SourceScene& s : scenes) {
      ImportedScene info;
      info.scene_id = s.scene_id;
      info.source = s.source;
      const bool posed = !s.frames.empty() && s.frames.front().has_pose;
      Eigen::Vector3d up = o.up;
      double D = o.floor_offset;
      if (posed && !o.manual_floor) {
        // The floor estimator over up to max_frames frames spread over the scene.
        std::vector<FloorFrame> ff;
        const std::size_t n = s.frames.size(), m = std::min<std::size_t>(n, std::max(1, o.floor.max_frames));
        for (std::size_t j = 0; j < m; ++j) {
          const std::size_t i = m == 1 ? 0 : static_cast<std::size_t>(std::llround(j * (n - 1.0) / (m - 1.0)));
          cv::Mat rgb;
          FloorFrame f;
          loadFrame(&s, s.frames[i], &rgb, &f.depth);
          f.intrinsics = s.k;
          f.T_world_cam = s.frames[i].T;
          ff.push_back(f);
        }
        FloorEstimatorOptions fo = o.floor;
        if (fo.manual_fix.empty())
          fo.manual_fix = "set the floor by hand: --up X,Y,Z --floor-offset D (in the world frame of " + s.source +
                          "'s poses)";
        try {
          info.floor = estimateFloor(ff, fo);
        } catch (const InputError& e) {
          throw InputError(s.source + ": " + e.what());
        }
        info.estimated = true;
        up = info.floor.up;
        D = info.floor.floor_offset;
      }
      const Eigen::Isometry3d A = floorWorldFromWorld(up, D);
      for (const SourceFrame& f : s.frames) {
        cv::Mat rgb, depth;
        loadFrame(&s, f, &rgb, &depth);
        Eigen::Isometry3d T;
        if (f.has_pose) {
          T = A * f.T;
        } else {
          // No pose: this frame's own floor, with the accelerometer as the hint.
          FloorEstimatorOptions fo = o.floor;
          if (f.has_accel) fo.up_hint = f.accel;
          fo.manual_fix = "this sequence has no groundtruth.txt; add it, or drop the frame";
          FloorEstimate e;
          try {
            e = estimateFloorSingleFrame(depth, s.k, fo);
          } catch (const InputError& err) {
            throw InputError(f.depth + ": " + err.what());
          }
          const CameraPose p = poseFromFloor(e, Eigen::Isometry3d::Identity());
          T = Eigen::Isometry3d::Identity();
          T.linear() = worldFromCameraRotation(0.0, p.pitch, p.roll);
          T.translation() = Eigen::Vector3d(0, 0, p.height);
        }
        writeFrameImages(tmp, next_id, rgb, depth, o.png_level);
        records.push_back(makeFrameRecord(next_id, s.scene_id, s.k, T));
        ++next_id;
        ++info.frames;
      }
      report.scenes.push_back(info);
    }
    if (records.empty()) throw InputError(o.src + ": no frames to import");
    report.frames = records.size();
    report.intrinsics = records.front().intrinsics;
    writeFramesCsv((fs::path(tmp) / "frames.csv").string(), records);

    // Splits.
    fs::create_directories(fs::path(tmp) / "splits");
    std::vector<std::int64_t> train, val, test;
    nlohmann::json split_json;
    if (scenes.size() > 1) {
      std::vector<int> ids;
      for (const SourceScene& s : scenes) ids.push_back(s.scene_id);
      const SceneSplit sp = splitScenes(ids, o.split_seed);
      report.train_scenes = sp.train;
      report.val_scenes = sp.validation;
      report.test_scenes = sp.test;
      train = frameIdsInScenes(records, sp.train);
      val = frameIdsInScenes(records, sp.validation);
      test = frameIdsInScenes(records, sp.test);
      report.split_kind = "by scene";
      split_json = {{"kind", "by scene"}, {"seed", o.split_seed}, {"train_scenes", sp.train},
                    {"val_scenes", sp.validation}, {"test_scenes", sp.test}};
    } else {
      // Contiguous blocks of time: train, then validation, then test (the last 15 %).
      const std::size_t n = records.size();
      const std::size_t n_test = n >= 2 ? std::max<std::size_t>(1, (n * kTestScenePercent + 50) / 100) : 0;
      const std::size_t m = n - n_test;
      const std::size_t n_val = m >= 2 ? std::max<std::size_t>(1, (m * kValidationScenePercent + 50) / 100) : 0;
      for (std::size_t i = 0; i < n; ++i)
        (i < m - n_val ? train : i < m ? val : test).push_back(records[i].id);
      report.split_kind = "by contiguous time blocks";
      split_json = {{"kind", "by contiguous time blocks"}, {"train_frames", train.size()},
                    {"val_frames", val.size()}, {"test_frames", test.size()}};
    }
    report.train_frames = train.size();
    report.val_frames = val.size();
    report.test_frames = test.size();
    const std::string note = report.split_kind;
    writeFrameList((fs::path(tmp) / "splits" / "train.txt").string(), train, "train frames, split " + note);
    writeFrameList((fs::path(tmp) / "splits" / "val.txt").string(), val, "validation frames, split " + note);
    writeFrameList((fs::path(tmp) / "splits" / "test.txt").string(), test, "test frames, split " + note);

    nlohmann::json scenes_json = nlohmann::json::array();
    for (const ImportedScene& s : report.scenes) {
      nlohmann::json j = {{"scene_id", s.scene_id}, {"source", s.source}, {"frames", s.frames}};
      if (s.estimated) {
        j["floor"] = {{"method", "floor estimator"},
                      {"up", {s.floor.up.x(), s.floor.up.y(), s.floor.up.z()}},
                      {"floor_offset_m", s.floor.floor_offset},
                      {"inliers", s.floor.inliers},
                      {"residual_m", s.floor.residual_m},
                      {"up_sigma_rad", s.floor.up_sigma_rad},
                      {"frames_used", s.floor.frames_used}};
      } else if (o.manual_floor) {
        j["floor"] = {{"method", "given"}, {"up", {o.up.x(), o.up.y(), o.up.z()}}, {"floor_offset_m", o.floor_offset}};
      } else {
        j["floor"] = {{"method", "per-frame floor estimate (no poses)"}};
      }
      scenes_json.push_back(j);
    }
    const nlohmann::json meta = {
        {"format", "pose_aware_depth dataset"},
        {"format_version", kDatasetFormatVersion},
        {"generator", "padepth import"},
        {"generator_version", PADEPTH_VERSION},
        {"source", {{"kind", o.format == ImportFormat::kSevenScenes ? "7scenes" : "tum"},
                    {"path", o.src},
                    {"every", o.every},
                    {"skipped_unmatched", report.skipped_unmatched}}},
        {"scenes_imported", scenes_json},
        {"frames", records.size()},
        {"scenes", scenes.size()},
        {"splits", split_json},
        {"depth", o.format == ImportFormat::kSevenScenes
                      ? "z-depth, uint16 millimetres, 0 = invalid (from 7-Scenes millimetres; 65535 -> invalid; "
                        "not registered to colour in 7-Scenes, imported as it is)"
                      : "z-depth, uint16 millimetres, 0 = invalid (from TUM's 1/5000 m)"}};
    writeMetaJson((fs::path(tmp) / "meta.json").string(), meta);
    fs::rename(tmp, out, ec);
    if (ec) throw InputError(o.out + ": cannot move the finished import into place (" + ec.message() + ")");
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  return report;
}

}  // namespace pose_aware_depth
