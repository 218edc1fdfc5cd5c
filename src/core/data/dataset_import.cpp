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
#include "pose_aware_depth/core/data/depth_plausibility.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/base/staging_folder.h"
#include "pose_aware_depth/core/base/stop_signals.h"
#include "pose_aware_depth/core/training/subset_sampler.h"
#include "import_source.h"

namespace pose_aware_depth {

namespace fs = std::filesystem;
using namespace import_detail;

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
  OutputRequest out_request = datasetFolderOutput("--out", o.out);
  out_request.overwrite_flag = true;
  out_request.overwrite = o.overwrite;
  out_request.inputs = {{"--src", o.src}};
  // First, what a killed earlier run left (an output moved aside goes back): then the check sees it.
  removeStaleStaging(o.out);
  const std::string out = checkOutputPath(out_request);
  ImportReport report;
  std::vector<SourceScene> scenes =
      o.format == ImportFormat::kSevenScenes ? scanSevenScenes(o, &report) : scanTum(o, &report);

  // --every per sequence.
  for (SourceScene& s : scenes) {
    std::vector<SourceFrame> kept;
    for (std::size_t i = 0; i < s.frames.size(); i += static_cast<std::size_t>(o.every)) kept.push_back(s.frames[i]);
    s.frames.swap(kept);
  }

  StagingFolder staging(out);  // removed on any error and on SIGINT / SIGTERM (stop_signals.h)
  const std::string tmp = staging.path();
  {
    createDatasetFolder(tmp);
    std::vector<FrameRecord> records;
    DepthPlausibility plausibility;  // depth that cannot be right is not written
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
        info.floor = floorOfPosedScene(ff, fo, s.source);
        info.estimated = true;
        up = info.floor.up;
        D = info.floor.floor_offset;
      }
      if (posed) checkCamerasAboveFloor(s, up, D, o.manual_floor);
      const Eigen::Isometry3d A = floorWorldFromWorld(up, D);
      for (const SourceFrame& f : s.frames) {
        throwIfStopRequested();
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
        plausibility.add(depth);
        writeFrameImages(tmp, next_id, rgb, depth, o.png_level);
        records.push_back(makeFrameRecord(next_id, s.scene_id, s.k, T));
        ++next_id;
        ++info.frames;
      }
      report.scenes.push_back(info);
    }
    if (records.empty()) throw InputError(o.src + ": no frames to import");
    const std::string depth_problem = plausibility.problem("the depth images of " + o.src);
    if (!depth_problem.empty()) throw InputError(depth_problem + "; nothing was written");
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
                    {"skipped_unmatched", report.skipped_unmatched},
                    {"duplicate_stamps", report.duplicate_stamps}}},
        {"notes", report.notes},
        {"scenes_imported", scenes_json},
        {"frames", records.size()},
        {"scenes", scenes.size()},
        {"splits", split_json},
        {"depth", o.format == ImportFormat::kSevenScenes
                      ? "z-depth, uint16 millimetres, 0 = invalid (from 7-Scenes millimetres; 65535 -> invalid; "
                        "not registered to colour in 7-Scenes, imported as it is)"
                      : "z-depth, uint16 millimetres, 0 = invalid (from TUM's 1/5000 m)"}};
    writeMetaJson((fs::path(tmp) / "meta.json").string(), meta);
    staging.publish();
  }
  return report;
}

}  // namespace pose_aware_depth
