#pragma once
// Dataset folders (docs/DATASET.md): what `padepth synth` writes and `padepth train / eval` read.
//
//   DIR/rgb/NNNNNN.png     8-bit, 3 channels, colour (on disk in PNG's RGB order)
//   DIR/depth/NNNNNN.png   16-bit, 1 channel, z-depth in millimetres, 0 = invalid
//   DIR/frames.csv         header + one row per frame (columns below)
//   DIR/meta.json          a JSON object (generator version, preset, seed, parameters, ...)
//   DIR/splits/{train,val,test}.txt   optional frame lists (one frame id per line)
//
// NNNNNN is the frame id, zero-padded to at least 6 digits (frameFileStem). frames.csv columns:
//   id, scene_id, pitch_rad, roll_rad, cam_height_m, fx, fy, cx, cy, width_px, height_px,
//   T00, T01, T02, T03, T10, T11, T12, T13, T20, T21, T22, T23
// T = T_world_cam row-major without its last row (optical camera -> world; world z up, floor z = 0).
// pitch, roll, cam_height_m follow CONVENTIONS.md; they are the truth that CPP and binning use and
// must agree with T (poseFromWorldTransform) for generated data.
//
// In memory: rgb is CV_8UC3 in R, G, B order (as render.h produces it; OpenCV's imread/imwrite use
// B, G, R, so this module converts); depth is CV_32FC1 in metres with NaN for invalid.
//
// Depth encoding: mm = round(1000 * z); NaN, z <= 0, and z that rounds to 0 or above 65535 mm
// (65.535 m) are written as 0 (invalid). A round trip is exact to 0.5 mm.
//
// Errors: every problem with a file is an InputError whose message starts with the file's path
// (and line number for CSV / list files) and says what is wrong and what was expected.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"

namespace pose_aware_depth {

/// Format version written into meta.json as "format_version".
constexpr int kDatasetFormatVersion = 1;

/// One row of frames.csv.
struct FrameRecord {
  std::int64_t id = 0;  ///< >= 0, unique in a dataset; names the image files
  int scene_id = 0;     ///< >= 0; splits are by scene
  CameraPose pose;      ///< pitch, roll (rad), height (m)
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d T_world_cam = Eigen::Isometry3d::Identity();
};

/// A frame with its images.
struct DatasetFrame {
  FrameRecord record;
  cv::Mat rgb;    ///< CV_8UC3, R, G, B order
  cv::Mat depth;  ///< CV_32FC1, metres, NaN invalid
};

/// The frames.csv column names in order (23).
const std::vector<std::string>& frameCsvColumns();
/// "000042" for 42; ids of more than 6 digits are written in full. InputError for id < 0.
std::string frameFileStem(std::int64_t id);
/// DIR/rgb/<stem>.png and DIR/depth/<stem>.png.
std::string rgbPath(const std::string& dir, std::int64_t id);
std::string depthPath(const std::string& dir, std::int64_t id);

/// Metres (CV_32FC1, NaN invalid) -> CV_16UC1 millimetres (0 invalid), see the encoding above.
/// InputError when `depth_m` is not CV_32FC1.
cv::Mat depthToMillimetres(const cv::Mat& depth_m);
/// CV_16UC1 millimetres -> CV_32FC1 metres with NaN for 0.
cv::Mat depthFromMillimetres(const cv::Mat& depth_mm);

// ---- writing ---------------------------------------------------------------------------------------

/// Creates DIR, DIR/rgb and DIR/depth (parents included). InputError naming DIR when that fails or
/// when DIR already holds a frames.csv and `overwrite` is false.
void createDatasetFolder(const std::string& dir, bool overwrite = false);
/// Writes rgb/<id>.png and depth/<id>.png (PNG compression `png_level`, 0..9). rgb must be CV_8UC3
/// (R, G, B), depth CV_32FC1 of the same size. Safe to call from several threads for different ids.
void writeFrameImages(const std::string& dir, std::int64_t id, const cv::Mat& rgb,
                      const cv::Mat& depth, int png_level = 1);
/// Writes frames.csv (17 significant digits: a round trip is exact). InputError naming the path
/// when it cannot be written or a value is not finite.
void writeFramesCsv(const std::string& path, const std::vector<FrameRecord>& records);
/// Writes a JSON object, pretty-printed.
void writeMetaJson(const std::string& path, const nlohmann::json& meta);
/// A record for a rendered frame: pose from T (poseFromWorldTransform), given intrinsics.
FrameRecord makeFrameRecord(std::int64_t id, int scene_id, const CameraIntrinsics& intrinsics,
                            const Eigen::Isometry3d& T_world_cam);

// ---- reading ---------------------------------------------------------------------------------------

/// Reads frames.csv. InputError "<path>: ..." for a missing file or a wrong header, and
/// "<path>:<line>: ..." for a row with the wrong number of fields, a value that is not a finite
/// number (or not an integer where one is needed), negative ids, invalid intrinsics, a non-rigid T,
/// pitch outside [0, pi] or roll outside [-pi, pi], or a duplicate id (naming the earlier line).
/// Empty lines and CRLF line ends are accepted.
std::vector<FrameRecord> readFramesCsv(const std::string& path);
/// Reads meta.json; InputError naming the path when missing, not JSON or not an object.
nlohmann::json readMetaJson(const std::string& path);

/// The recogniser of output_path.h for dataset folders: "" when `dir` holds a dataset folder the
/// package wrote (a meta.json with this format_version and, when `other_files_allowed` is false,
/// nothing but rgb/, depth/, splits/, frames.csv and meta.json), else what is there ("a folder holding
/// thesis.txt", "a folder whose meta.json is not of the dataset format").
std::string foreignToDatasetFolder(const std::string& dir, bool other_files_allowed = false);
/// The output request for a dataset folder (--out of synth, import, bag-to-dataset, ...).
/// `replaced_whole`: the run replaces the folder (so other files in it would be lost and are refused),
/// rather than writing into it.
OutputRequest datasetFolderOutput(const std::string& flag, const std::string& dir, bool replaced_whole = true);
/// Reads rgb/<id>.png and depth/<id>.png of a record and checks them against it: InputError naming
/// the image for a missing or undecodable file, a wrong type (rgb must be 8-bit 3-channel, depth
/// 16-bit 1-channel) or a size different from the record's width_px x height_px.
DatasetFrame readFrame(const std::string& dir, const FrameRecord& record);

/// A dataset folder opened for reading: frames.csv and meta.json are read (and checked) at once,
/// images on demand.
class DatasetReader {
 public:
  explicit DatasetReader(const std::string& dir);
  const std::string& dir() const { return dir_; }
  const std::vector<FrameRecord>& records() const { return records_; }
  const nlohmann::json& meta() const { return meta_; }
  std::size_t size() const { return records_.size(); }
  /// Row `index` of frames.csv with its images (readFrame). Thread-safe.
  DatasetFrame frame(std::size_t index) const;
  /// Index of the row with this frame id; InputError naming frames.csv when there is none.
  std::size_t indexOfId(std::int64_t id) const;

 private:
  std::string dir_;
  std::vector<FrameRecord> records_;
  nlohmann::json meta_;
};

// ---- frame lists (train / val / test) ---------------------------------------------------------------

/// Frame list file: UTF-8 text, one frame id (decimal integer >= 0) per line; lines that are empty
/// or start with '#' are ignored; surrounding spaces and CRLF are accepted. Order is kept.
void writeFrameList(const std::string& path, const std::vector<std::int64_t>& ids,
                    const std::string& comment = "");
/// InputError "<path>:<line>: ..." for a line that is not a non-negative integer or a duplicate id,
/// "<path>: ..." when missing.
std::vector<std::int64_t> readFrameList(const std::string& path);

/// Where a frame list named `list` lies: `list` itself when it is a file, else `list` relative to the
/// data folder `dir` (so "splits/test.txt" works from anywhere). InputError starting with `what`
/// (e.g. "--list" or "train frame list") when it names a folder ("is a folder, not a file") or
/// nothing ("does not exist", naming both places looked at); `example` is the split name of the
/// example in the fix (e.g. "test": DIR/splits/test.txt).
std::string resolveFrameListPath(const std::string& dir, const std::string& list, const std::string& what,
                                 const std::string& example);

/// Frame ids of the records whose scene is in `scenes`, in record order.
std::vector<std::int64_t> frameIdsInScenes(const std::vector<FrameRecord>& records,
                                           const std::vector<int>& scenes);

}  // namespace pose_aware_depth
