// The evaluation's input: the dataset folder, its frame lists checked before any work starts, and the
// average-depth-map baseline made from the training frames.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pose_aware_depth/core/base/error.h"
#include "dataset_evaluation_internal.h"

namespace pose_aware_depth {
namespace dataset_eval_internal {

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

}  // namespace dataset_eval_internal
}  // namespace pose_aware_depth
