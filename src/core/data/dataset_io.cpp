// Dataset folder reading and writing (dataset_io.h, docs/DATASET.md).
#include "pose_aware_depth/core/data/dataset_io.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/printable.h"
#include "pose_aware_depth/core/base/staged_file.h"
#include "pose_aware_depth/core/geometry/rgbd_sample.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> splitCommas(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(trim(cur));
  return out;
}

/// Locale-independent shortest round-trip text of a double (17 significant digits at most).
std::string formatDouble(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, 17);
  return std::string(buf, r.ptr);
}

bool parseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;  // from_chars rejects a leading '+'
  const auto r = std::from_chars(b, e, *v);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(*v);
}

bool parseInt64(const std::string& s, std::int64_t* v) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  const auto r = std::from_chars(b, e, *v);
  return r.ec == std::errc() && r.ptr == e;
}

[[noreturn]] void failAt(const std::string& path, int line, const std::string& what) {
  std::ostringstream s;
  s << path << ":" << line << ": " << what;
  throw InputError(s.str());
}

}  // namespace

const std::vector<std::string>& frameCsvColumns() {
  static const std::vector<std::string> cols = {
      "id",  "scene_id", "pitch_rad", "roll_rad", "cam_height_m", "fx",  "fy",  "cx",
      "cy",  "width_px", "height_px", "T00",      "T01",          "T02", "T03", "T10",
      "T11", "T12",      "T13",       "T20",      "T21",          "T22", "T23"};
  return cols;
}

std::string frameFileStem(std::int64_t id) {
  if (id < 0) throw InputError("frame id " + std::to_string(id) + " must be >= 0");
  std::string s = std::to_string(id);
  if (s.size() < 6) s.insert(0, 6 - s.size(), '0');
  return s;
}

std::string rgbPath(const std::string& dir, std::int64_t id) {
  return (fs::path(dir) / "rgb" / (frameFileStem(id) + ".png")).string();
}
std::string depthPath(const std::string& dir, std::int64_t id) {
  return (fs::path(dir) / "depth" / (frameFileStem(id) + ".png")).string();
}

cv::Mat depthToMillimetres(const cv::Mat& depth_m) {
  if (depth_m.type() != CV_32FC1)
    throw InputError("depth image: expected CV_32FC1 (metres), got " + matTypeName(depth_m.type()));
  cv::Mat mm(depth_m.size(), CV_16UC1);
  for (int r = 0; r < depth_m.rows; ++r) {
    const float* src = depth_m.ptr<float>(r);
    std::uint16_t* dst = mm.ptr<std::uint16_t>(r);
    for (int c = 0; c < depth_m.cols; ++c) {
      const double z = src[c];
      // NaN compares false, so it lands in the invalid branch too.
      const double v = std::nearbyint(static_cast<double>(z) * 1000.0);
      dst[c] = (z > 0.0 && v >= 1.0 && v <= 65535.0) ? static_cast<std::uint16_t>(v) : 0;
    }
  }
  return mm;
}

cv::Mat depthFromMillimetres(const cv::Mat& depth_mm) {
  if (depth_mm.type() != CV_16UC1)
    throw InputError("depth image: expected CV_16UC1 (millimetres), got " + matTypeName(depth_mm.type()));
  cv::Mat m(depth_mm.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int r = 0; r < depth_mm.rows; ++r) {
    const std::uint16_t* src = depth_mm.ptr<std::uint16_t>(r);
    float* dst = m.ptr<float>(r);
    for (int c = 0; c < depth_mm.cols; ++c)
      dst[c] = src[c] == 0 ? nan : static_cast<float>(src[c] * 0.001);
  }
  return m;
}

// ---- writing -------------------------------------------------------------------------------------

void createDatasetFolder(const std::string& dir, bool overwrite) {
  const fs::path d(dir);
  std::error_code ec;
  if (!overwrite && fs::exists(d / "frames.csv", ec))
    throw InputError(dir + ": already holds a dataset (frames.csv); choose another folder or allow "
                           "overwriting");
  for (const fs::path& p : {d, d / "rgb", d / "depth"}) {
    fs::create_directories(p, ec);
    if (ec || !fs::is_directory(p))
      throw InputError(p.string() + ": cannot create the folder (" + ec.message() + ")");
  }
}

void writeFrameImages(const std::string& dir, std::int64_t id, const cv::Mat& rgb, const cv::Mat& depth,
                      int png_level) {
  if (rgb.type() != CV_8UC3)
    throw InputError("frame " + std::to_string(id) + ": rgb must be CV_8UC3, got " + matTypeName(rgb.type()));
  if (depth.type() != CV_32FC1 || depth.size() != rgb.size())
    throw InputError("frame " + std::to_string(id) + ": depth must be CV_32FC1 of the rgb image's size");
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, std::min(9, std::max(0, png_level))};
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  const std::string rp = rgbPath(dir, id), dp = depthPath(dir, id);
  bool ok = false;
  try {
    ok = cv::imwrite(rp, bgr, params);
  } catch (const cv::Exception& e) {
    throw InputError(rp + ": cannot write the PNG (" + e.what() + ")");
  }
  if (!ok) throw InputError(rp + ": cannot write the PNG (does the folder exist and is it writable?)");
  try {
    ok = cv::imwrite(dp, depthToMillimetres(depth), params);
  } catch (const cv::Exception& e) {
    throw InputError(dp + ": cannot write the PNG (" + e.what() + ")");
  }
  if (!ok) throw InputError(dp + ": cannot write the PNG (does the folder exist and is it writable?)");
}

void writeFramesCsv(const std::string& path, const std::vector<FrameRecord>& records) {
  std::ostringstream out;
  const auto& cols = frameCsvColumns();
  for (std::size_t i = 0; i < cols.size(); ++i) out << (i ? "," : "") << cols[i];
  out << "\n";
  for (const FrameRecord& r : records) {
    const Eigen::Matrix4d T = r.T_world_cam.matrix();
    std::vector<double> v = {r.pose.pitch, r.pose.roll, r.pose.height, r.intrinsics.fx,
                             r.intrinsics.fy, r.intrinsics.cx, r.intrinsics.cy};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) v.push_back(T(i, j));
    for (double x : v) {
      if (!std::isfinite(x))
        throw InputError(path + ": frame " + std::to_string(r.id) + " has a non-finite value");
    }
    out << r.id << "," << r.scene_id;
    for (int i = 0; i < 7; ++i) {
      out << "," << formatDouble(v[i]);
      if (i == 6) out << "," << r.intrinsics.width << "," << r.intrinsics.height;
    }
    for (std::size_t i = 7; i < v.size(); ++i) out << "," << formatDouble(v[i]);
    out << "\n";
  }
  StagedFile staged(path);  // complete or absent: written under a temporary name, then renamed
  std::ofstream f(staged.path(), std::ios::binary);
  f << out.str();
  f.close();
  if (!f) throw InputError(path + ": cannot write the file");
  staged.commit();
}

void writeMetaJson(const std::string& path, const nlohmann::json& meta) {
  StagedFile staged(path);
  std::ofstream f(staged.path(), std::ios::binary);
  f << meta.dump(2) << "\n";
  f.close();
  if (!f) throw InputError(path + ": cannot write the file");
  staged.commit();
}

FrameRecord makeFrameRecord(std::int64_t id, int scene_id, const CameraIntrinsics& intrinsics,
                            const Eigen::Isometry3d& T_world_cam) {
  FrameRecord r;
  r.id = id;
  r.scene_id = scene_id;
  r.intrinsics = intrinsics;
  r.T_world_cam = T_world_cam;
  r.pose = poseFromWorldTransform(T_world_cam);
  return r;
}

// ---- reading -------------------------------------------------------------------------------------

std::vector<FrameRecord> readFramesCsv(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f)
    throw InputError(path + ": cannot open frames.csv (missing or unreadable); a dataset folder "
                            "needs one (docs/DATASET.md)");
  std::string line;
  int line_no = 0;
  const auto& cols = frameCsvColumns();
  // Header: the first non-empty line.
  bool have_header = false;
  while (std::getline(f, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const std::vector<std::string> h = splitCommas(line);
    if (h != cols) {
      std::string expected;
      for (std::size_t i = 0; i < cols.size(); ++i) expected += (i ? "," : "") + cols[i];
      failAt(path, line_no, "wrong header; expected exactly: " + expected);
    }
    have_header = true;
    break;
  }
  if (!have_header) throw InputError(path + ": empty file; expected a header row (docs/DATASET.md)");

  std::vector<FrameRecord> records;
  std::map<std::int64_t, int> line_of_id;
  while (std::getline(f, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const std::vector<std::string> v = splitCommas(line);
    if (v.size() != cols.size())
      failAt(path, line_no, "expected " + std::to_string(cols.size()) + " comma-separated values, got " +
                                std::to_string(v.size()));
    FrameRecord r;
    std::int64_t iv = 0;
    auto integer = [&](std::size_t i, std::int64_t lo, std::int64_t hi) {
      if (!parseInt64(v[i], &iv) || iv < lo || iv > hi)
        failAt(path, line_no, "column " + cols[i] + " = '" + printable(v[i]) + "' is not an integer in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return iv;
    };
    auto number = [&](std::size_t i) {
      double x = 0.0;
      if (!parseDouble(v[i], &x))
        failAt(path, line_no, "column " + cols[i] + " = '" + printable(v[i]) + "' is not a finite number");
      return x;
    };
    r.id = integer(0, 0, INT64_MAX);
    r.scene_id = static_cast<int>(integer(1, 0, INT32_MAX));
    r.pose.pitch = number(2);
    r.pose.roll = number(3);
    r.pose.height = number(4);
    r.intrinsics.fx = number(5);
    r.intrinsics.fy = number(6);
    r.intrinsics.cx = number(7);
    r.intrinsics.cy = number(8);
    r.intrinsics.width = static_cast<int>(integer(9, 1, 1 << 20));
    r.intrinsics.height = static_cast<int>(integer(10, 1, 1 << 20));
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) T(i, j) = number(11 + 4 * i + j);
    if (r.pose.pitch < 0.0 || r.pose.pitch > M_PI + 1e-9)
      failAt(path, line_no, "pitch_rad " + printable(v[2]) + " is outside [0, pi]");
    if (std::abs(r.pose.roll) > M_PI + 1e-9)
      failAt(path, line_no, "roll_rad " + printable(v[3]) + " is outside [-pi, pi]");
    const std::string problem = r.intrinsics.problem();
    if (!problem.empty()) failAt(path, line_no, "intrinsics: " + problem);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (err > 1e-6 || R.determinant() < 0.0)
      failAt(path, line_no, "T00..T22 is not a rotation (|R^T R - I| = " + formatDouble(err) +
                                "); T_world_cam must be a rigid transform");
    r.T_world_cam.matrix() = T;
    const auto it = line_of_id.find(r.id);
    if (it != line_of_id.end())
      failAt(path, line_no, "duplicate id " + std::to_string(r.id) + " (first on line " +
                                std::to_string(it->second) + ")");
    line_of_id[r.id] = line_no;
    records.push_back(r);
  }
  return records;
}

nlohmann::json readMetaJson(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open meta.json (missing or unreadable); a dataset folder needs one");
  std::stringstream ss;
  ss << f.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw InputError(path + ": expected a JSON object at the top level");
  return j;
}

std::string foreignToDatasetFolder(const std::string& dir, bool other_files_allowed) {
  const fs::path meta = fs::path(dir) / "meta.json";
  std::error_code ec;
  if (!fs::is_regular_file(meta, ec)) return describePath(dir) + ", without a dataset's meta.json";
  nlohmann::json j;
  try {
    j = readMetaJson(meta.string());
  } catch (const InputError&) {
    return "a folder whose meta.json cannot be read as JSON";
  }
  if (!j.contains("format_version") || j["format_version"] != kDatasetFormatVersion) {
    return "a folder whose meta.json is not of the dataset format (format_version " +
           std::to_string(kDatasetFormatVersion) + ")";
  }
  const std::vector<std::string> extra =
      unexpectedEntries(dir, {"rgb/", "depth/", "splits/", "frames.csv", "meta.json"});
  if (extra.empty() || other_files_allowed) return "";
  std::string names;
  for (std::size_t i = 0; i < extra.size() && i < 4; ++i) names += (i ? ", " : "") + printable(extra[i]);
  if (extra.size() > 4) names += " and " + std::to_string(extra.size() - 4) + " more";
  return "a dataset folder that also holds other files (" + names + ")";
}

OutputRequest datasetFolderOutput(const std::string& flag, const std::string& dir, bool replaced_whole) {
  OutputRequest r;
  r.flag = flag;
  r.path = dir;
  r.folder = true;
  r.kind = "a dataset folder";
  r.ours = [replaced_whole](const std::string& d) { return foreignToDatasetFolder(d, !replaced_whole); };
  return r;
}

namespace {

cv::Mat readPng(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": missing image file");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": cannot decode the image (" + e.what() + ")");
  }
  if (m.empty()) throw InputError(path + ": cannot decode the image (corrupt or not a PNG)");
  return m;
}

void checkSize(const std::string& path, const cv::Mat& m, const FrameRecord& r) {
  if (m.cols != r.intrinsics.width || m.rows != r.intrinsics.height) {
    std::ostringstream s;
    s << path << ": image is " << m.cols << "x" << m.rows << " but frames.csv says " << r.intrinsics.width
      << "x" << r.intrinsics.height << " for frame " << r.id;
    throw InputError(s.str());
  }
}

}  // namespace

DatasetFrame readFrame(const std::string& dir, const FrameRecord& record) {
  DatasetFrame out;
  out.record = record;
  const std::string rp = rgbPath(dir, record.id), dp = depthPath(dir, record.id);
  const cv::Mat bgr = readPng(rp);
  if (bgr.type() != CV_8UC3)
    throw InputError(rp + ": expected an 8-bit 3-channel colour PNG, got " + matTypeName(bgr.type()));
  checkSize(rp, bgr, record);
  cv::cvtColor(bgr, out.rgb, cv::COLOR_BGR2RGB);
  const cv::Mat mm = readPng(dp);
  if (mm.type() != CV_16UC1)
    throw InputError(dp + ": expected a 16-bit single-channel PNG (millimetres), got " +
                     matTypeName(mm.type()));
  checkSize(dp, mm, record);
  out.depth = depthFromMillimetres(mm);
  return out;
}

DatasetReader::DatasetReader(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": not a folder (expected a dataset folder)");
  records_ = readFramesCsv((fs::path(dir) / "frames.csv").string());
  meta_ = readMetaJson((fs::path(dir) / "meta.json").string());
}

DatasetFrame DatasetReader::frame(std::size_t index) const {
  if (index >= records_.size())
    throw InputError(dir_ + ": frame index " + std::to_string(index) + " out of range (" +
                     std::to_string(records_.size()) + " frames)");
  return readFrame(dir_, records_[index]);
}

std::size_t DatasetReader::indexOfId(std::int64_t id) const {
  for (std::size_t i = 0; i < records_.size(); ++i)
    if (records_[i].id == id) return i;
  throw InputError((fs::path(dir_) / "frames.csv").string() + ": no frame with id " + std::to_string(id));
}

// ---- frame lists ---------------------------------------------------------------------------------

void writeFrameList(const std::string& path, const std::vector<std::int64_t>& ids, const std::string& comment) {
  std::ostringstream out;
  if (!comment.empty()) {
    std::istringstream c(comment);
    std::string l;
    while (std::getline(c, l)) out << "# " << l << "\n";
  }
  for (std::int64_t id : ids) out << id << "\n";
  StagedFile staged(path);
  std::ofstream f(staged.path(), std::ios::binary);
  f << out.str();
  f.close();
  if (!f) throw InputError(path + ": cannot write the frame list");
  staged.commit();
}

std::vector<std::int64_t> readFrameList(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open the frame list (missing or unreadable)");
  std::vector<std::int64_t> ids;
  std::map<std::int64_t, int> seen;
  std::string line;
  int line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    std::int64_t id = 0;
    if (!parseInt64(t, &id) || id < 0) failAt(path, line_no, "'" + printable(t) + "' is not a frame id (integer >= 0)");
    const auto it = seen.find(id);
    if (it != seen.end())
      failAt(path, line_no, "duplicate frame id " + printable(t) + " (first on line " + std::to_string(it->second) + ")");
    seen[id] = line_no;
    ids.push_back(id);
  }
  return ids;
}

std::string resolveFrameListPath(const std::string& dir, const std::string& list, const std::string& what,
                                 const std::string& example) {
  const std::string fix = "give a frame list, one frame id per line, e.g. " +
                          (fs::path(dir) / "splits" / (example + ".txt")).string();
  if (list.empty()) throw InputError(what + ": no frame list given; " + fix);
  std::error_code ec;
  if (fs::is_regular_file(list, ec)) return list;
  if (fs::is_directory(list, ec)) throw InputError(what + " '" + printable(list) + "' is a folder, not a file; " + fix);
  const std::string inside = (fs::path(dir) / list).string();
  if (fs::path(list).is_relative()) {
    if (fs::is_regular_file(inside, ec)) return inside;
    if (fs::is_directory(inside, ec)) {
      throw InputError(what + " '" + printable(inside) + "' is a folder, not a file; " + fix);
    }
  }
  throw InputError(what + " '" + printable(list) + "' does not exist (also looked for '" + printable(inside) + "'); " + fix);
}

std::vector<std::int64_t> frameIdsInScenes(const std::vector<FrameRecord>& records, const std::vector<int>& scenes) {
  std::vector<std::int64_t> out;
  for (const FrameRecord& r : records)
    if (std::find(scenes.begin(), scenes.end(), r.scene_id) != scenes.end()) out.push_back(r.id);
  return out;
}

}  // namespace pose_aware_depth
