// Importers (dataset_import.h) and the import / floor verbs on folders written here in each foreign
// format from generated frames whose pose is known, in an arbitrary rotated and shifted world frame.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../../common/shell_command.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_import.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/base/stop_signals.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"
#include "../support/synthetic_floor.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;

namespace {

using pad::test_support::kDeg;
using pad::test_support::unit;

struct TruthFrame {
  cv::Mat rgb, depth;             // R, G, B; metres, NaN invalid
  Eigen::Isometry3d T_src;        // source world <- camera
  pad::CameraPose pose;           // truth
};

pad::CameraIntrinsics smallK() { return pad::CameraIntrinsics::centred(160, 120, 146.25); }

/// The source world: W' = Q * (generator world), rotated about a skew axis and shifted.
Eigen::Isometry3d sourceWorld() {
  Eigen::Isometry3d Q = Eigen::Isometry3d::Identity();
  Q.linear() = (Eigen::AngleAxisd(2.1, Eigen::Vector3d(0.3, -1, 0.5).normalized()) *
                Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY())).toRotationMatrix();
  Q.translation() = Eigen::Vector3d(-4.0, 7.5, 2.25);
  return Q;
}

/// A hand-held-like sequence in one room: frames with the floor in view (>= 10 % of the pixels).
std::vector<TruthFrame> makeSequence(int scene_id, int count, std::uint64_t seed) {
  pad::SceneParams params;
  params.furniture_per_10m2 = 2.5;
  const pad::Scene scene = pad::makeScene(314, scene_id, params);
  const pad::CameraIntrinsics k = smallK();
  const Eigen::AlignedBox3d b = pad::sceneFreeBounds(scene);
  const Eigen::Isometry3d Q = sourceWorld();
  std::mt19937_64 rng(seed);
  std::vector<TruthFrame> out;
  while (static_cast<int>(out.size()) < count) {
    const Eigen::Vector3d p(b.min().x() + unit(rng) * b.sizes().x(), b.min().y() + unit(rng) * b.sizes().y(),
                            1.1 + unit(rng) * 0.6);
    if (!pad::isCameraPositionFree(scene, p, 0.3)) continue;
    const double pitch = (65 + unit(rng) * 35) * kDeg, roll = (unit(rng) * 16 - 8) * kDeg;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = pad::worldFromCameraRotation(unit(rng) * 6.28, pitch, roll);
    T.translation() = p;
    const pad::RenderedFrame f = pad::renderFrame(scene, k, T);
    int floor_px = 0;
    for (int v = 0; v < f.depth.rows; ++v)
      for (int u = 0; u < f.depth.cols; ++u) {
        const double z = f.depth.at<float>(v, u);
        floor_px += std::abs((T * Eigen::Vector3d(z * (u - k.cx) / k.fx, z * (v - k.cy) / k.fy, z)).z()) < 1e-3;
      }
    if (floor_px < 0.1 * k.width * k.height) continue;
    out.push_back({f.rgb, f.depth, Q * T, {pitch, roll, p.z()}});
  }
  return out;
}

std::string tempDir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("padepth_import_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

void writeMatrix(const std::string& path, const Eigen::Matrix4d& M) {
  std::ofstream f(path);
  f << std::setprecision(12);
  for (int i = 0; i < 4; ++i) f << M(i, 0) << " " << M(i, 1) << " " << M(i, 2) << " " << M(i, 3) << "\n";
}

cv::Mat depthUnits(const cv::Mat& depth_m, double units_per_m, std::uint16_t invalid) {
  cv::Mat out(depth_m.size(), CV_16UC1);
  for (int v = 0; v < depth_m.rows; ++v)
    for (int u = 0; u < depth_m.cols; ++u) {
      const float z = depth_m.at<float>(v, u);
      out.at<std::uint16_t>(v, u) = std::isfinite(z) ? static_cast<std::uint16_t>(std::lround(z * units_per_m)) : invalid;
    }
  return out;
}

/// A 7-Scenes folder; the rotation part is scaled by (1 + 1e-4) as real files are only nearly rigid,
/// and pixel (0, 0) of each depth is 65535 (invalid).
void writeSevenScenes(const std::string& dir, const std::vector<TruthFrame>& frames, bool intrinsics_file = true) {
  fs::create_directories(dir);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    char stem[32];
    std::snprintf(stem, sizeof(stem), "frame-%06zu", i);
    const std::string base = (fs::path(dir) / stem).string();
    cv::Mat bgr;
    cv::cvtColor(frames[i].rgb, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite(base + ".color.png", bgr);
    cv::Mat d = depthUnits(frames[i].depth, 1000.0, 65535);
    d.at<std::uint16_t>(0, 0) = 65535;
    cv::imwrite(base + ".depth.png", d);
    Eigen::Matrix4d M = frames[i].T_src.matrix();
    M.topLeftCorner<3, 3>() *= 1.0 + 1e-4;
    writeMatrix(base + ".pose.txt", M);
  }
  if (intrinsics_file) {
    const pad::CameraIntrinsics k = smallK();
    std::ofstream f((fs::path(dir) / "camera-intrinsics.txt").string());
    f << std::setprecision(12) << k.fx << " 0 " << k.cx << "\n0 " << k.fy << " " << k.cy << "\n0 0 1\n";
  }
}

/// A TUM folder: stamps 30 Hz, depth 5 ms after colour, ground truth 3 ms before.
void writeTum(const std::string& dir, const std::vector<TruthFrame>& frames, bool with_gt = true) {
  fs::create_directories(fs::path(dir) / "rgb");
  fs::create_directories(fs::path(dir) / "depth");
  std::ofstream rgb((fs::path(dir) / "rgb.txt").string()), depth((fs::path(dir) / "depth.txt").string());
  rgb << "# color images\n# timestamp filename\n";
  depth << "# depth maps\n# timestamp filename\n";
  std::ofstream gt;
  if (with_gt) {
    gt.open((fs::path(dir) / "groundtruth.txt").string());
    gt << "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  }
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const double t = 1305031102.0 + i / 30.0;
    char name[64];
    std::snprintf(name, sizeof(name), "%.6f.png", t);
    cv::Mat bgr;
    cv::cvtColor(frames[i].rgb, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite((fs::path(dir) / "rgb" / name).string(), bgr);
    std::snprintf(name, sizeof(name), "%.6f.png", t + 0.005);
    cv::imwrite((fs::path(dir) / "depth" / name).string(), depthUnits(frames[i].depth, 5000.0, 0));
    rgb << std::fixed << std::setprecision(6) << t << " rgb/" << std::setprecision(6) << t << ".png\n";
    depth << std::fixed << std::setprecision(6) << t + 0.005 << " depth/" << t + 0.005 << ".png\n";
    if (with_gt) {
      const Eigen::Quaterniond q(frames[i].T_src.rotation());
      const Eigen::Vector3d p = frames[i].T_src.translation();
      gt << std::fixed << std::setprecision(4) << t - 0.003 << std::setprecision(9) << " " << p.x() << " " << p.y()
         << " " << p.z() << " " << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
    }
  }
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// Largest |pitch|, |roll| (rad) and |height| (m) errors of an imported folder against the truth
/// frames it came from (row r <- truth[truth_index[r]]), and the largest depth difference (m).
struct Worst {
  double pitch = 0, roll = 0, height = 0, depth = 0;
};
Worst compare(const std::string& dir, const std::vector<TruthFrame>& truth, const std::vector<std::size_t>& index) {
  const pad::DatasetReader reader(dir);
  EXPECT_EQ(reader.size(), index.size());
  Worst w;
  for (std::size_t r = 0; r < std::min(reader.size(), index.size()); ++r) {
    const pad::DatasetFrame f = reader.frame(r);
    const TruthFrame& t = truth[index[r]];
    EXPECT_EQ(f.record.id, static_cast<std::int64_t>(r));
    // T and the pose columns agree (floor world: z up, floor z = 0).
    const pad::CameraPose fromT = pad::poseFromWorldTransform(f.record.T_world_cam);
    EXPECT_NEAR(fromT.pitch, f.record.pose.pitch, 1e-9);
    EXPECT_NEAR(fromT.height, f.record.pose.height, 1e-9);
    w.pitch = std::max(w.pitch, std::abs(f.record.pose.pitch - t.pose.pitch));
    w.roll = std::max(w.roll, std::abs(wrap(f.record.pose.roll - t.pose.roll)));
    w.height = std::max(w.height, std::abs(f.record.pose.height - t.pose.height));
    EXPECT_EQ(f.rgb.size(), t.rgb.size());
    for (int v = 0; v < t.depth.rows; ++v)
      for (int u = 0; u < t.depth.cols; ++u) {
        const float a = f.depth.at<float>(v, u), b = t.depth.at<float>(v, u);
        if (u == 0 && v == 0) continue;
        EXPECT_EQ(std::isfinite(a), std::isfinite(b));
        if (std::isfinite(a) && std::isfinite(b)) w.depth = std::max(w.depth, std::abs(static_cast<double>(a - b)));
      }
  }
  return w;
}

/// Options for a 7-Scenes folder ROOT/src into ROOT/out with the source world's true floor given by hand.
pad::ImportOptions givenFloorOptions(const std::string& root) {
  pad::ImportOptions o;
  o.src = root + "/src";
  o.out = root + "/out";
  o.manual_floor = true;
  const Eigen::Isometry3d Q = sourceWorld();
  o.up = Q.linear() * Eigen::Vector3d::UnitZ();
  o.floor_offset = o.up.dot(Q.translation());
  return o;
}

std::string errorOf(const pad::ImportOptions& o) {
  try {
    pad::importDataset(o);
  } catch (const pad::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// A flat 7-Scenes folder, --every 2, the floor estimated over the sequence: pose and depth match;
// 65535 becomes invalid; the split is by contiguous time blocks.
TEST(DatasetImport, SevenScenesFlatFolderEstimatesTheFloor) {
  const std::vector<TruthFrame> truth = makeSequence(1, 8, 7);
  const std::string root = tempDir("7s_flat");
  writeSevenScenes(root + "/src", truth);
  pad::ImportOptions o;
  o.format = pad::ImportFormat::kSevenScenes;
  o.src = root + "/src";
  o.out = root + "/out";
  o.every = 2;
  const pad::ImportReport r = pad::importDataset(o);
  ASSERT_EQ(r.frames, 4u);
  ASSERT_EQ(r.scenes.size(), 1u);
  EXPECT_TRUE(r.scenes[0].estimated);
  EXPECT_EQ(r.split_kind, "by contiguous time blocks");
  const Worst w = compare(o.out, truth, {0, 2, 4, 6});
  std::cout << "7-Scenes flat: worst pitch " << w.pitch / kDeg << " deg, roll " << w.roll / kDeg << " deg, height "
            << w.height << " m, depth " << w.depth << " m\n";
  // Measured: pitch, roll 4e-5 deg, height 4e-6 m (millimetre depth); depth equal to the source's
  // millimetres (0.5 mm from the float truth). Bounds 0.2 deg, 5 mm, 0.5 mm.
  EXPECT_LT(w.pitch, 0.2 * kDeg);
  EXPECT_LT(w.roll, 0.2 * kDeg);
  EXPECT_LT(w.height, 0.005);
  EXPECT_LE(w.depth, 0.0005 + 1e-6);
  const pad::DatasetFrame f0 = pad::DatasetReader(o.out).frame(0);
  EXPECT_TRUE(std::isnan(f0.depth.at<float>(0, 0)));  // 65535 -> invalid
  // Splits: contiguous, train first, test last.
  const auto train = pad::readFrameList(o.out + "/splits/train.txt");
  const auto test = pad::readFrameList(o.out + "/splits/test.txt");
  ASSERT_FALSE(train.empty());
  ASSERT_FALSE(test.empty());
  EXPECT_EQ(train.front(), 0);
  EXPECT_EQ(test.back(), 3);
  EXPECT_LT(train.back(), test.front());
  fs::remove_all(root);
}

// seq-NN sub-folders are scenes (ids NN, split by scene); the floor given by hand (--up, --floor-offset
// in the source's world) gives the same poses; the default intrinsics apply without a file.
TEST(DatasetImport, SevenScenesSequencesAndManualFloor) {
  const std::vector<TruthFrame> a = makeSequence(2, 3, 11), b = makeSequence(2, 3, 12);
  const std::string root = tempDir("7s_seq");
  writeSevenScenes(root + "/src/seq-01", a);
  writeSevenScenes(root + "/src/seq-04", b);
  pad::ImportOptions o;
  o.src = root + "/src";
  o.out = root + "/out";
  o.manual_floor = true;
  const Eigen::Isometry3d Q = sourceWorld();
  o.up = 3.0 * (Q.linear() * Eigen::Vector3d::UnitZ());  // any length
  o.floor_offset = (Q.linear() * Eigen::Vector3d::UnitZ()).dot(Q.translation());
  const pad::ImportReport r = pad::importDataset(o);
  ASSERT_EQ(r.scenes.size(), 2u);
  EXPECT_EQ(r.scenes[0].scene_id, 1);
  EXPECT_EQ(r.scenes[1].scene_id, 4);
  EXPECT_EQ(r.split_kind, "by scene");
  EXPECT_EQ(r.train_scenes.size() + r.test_scenes.size() + r.val_scenes.size(), 2u);
  std::vector<TruthFrame> all = a;
  all.insert(all.end(), b.begin(), b.end());
  const Worst w = compare(o.out, all, {0, 1, 2, 3, 4, 5});
  // A given floor is exact up to the 1e-4 non-rigidity removed by the SVD: measured < 1e-4 rad, 1e-4 m.
  EXPECT_LT(w.pitch, 1e-3);
  EXPECT_LT(w.roll, 1e-3);
  EXPECT_LT(w.height, 1e-3);
  const pad::DatasetReader reader(o.out);
  EXPECT_EQ(reader.records()[3].scene_id, 4);
  fs::remove_all(root + "/out");

  // Without camera-intrinsics.txt: the 7-Scenes default.
  fs::remove(root + "/src/seq-01/camera-intrinsics.txt");
  fs::remove(root + "/src/seq-04/camera-intrinsics.txt");
  pad::importDataset(o);
  const pad::FrameRecord rec = pad::DatasetReader(o.out).records()[0];
  EXPECT_EQ(rec.intrinsics.fx, 585.0);
  EXPECT_EQ(rec.intrinsics.cx, 320.0);
  EXPECT_EQ(rec.intrinsics.cy, 240.0);
  fs::remove_all(root);
}

// TUM with ground truth: association by nearest stamp, depth scale 5000, the floor estimated.
TEST(DatasetImport, TumWithGroundTruth) {
  const std::vector<TruthFrame> truth = makeSequence(3, 6, 21);
  const std::string root = tempDir("tum");
  const std::string src = root + "/rgbd_dataset_freiburg3_generated";
  writeTum(src, truth);
  pad::ImportOptions o;
  o.format = pad::ImportFormat::kTum;
  o.src = src;
  o.out = root + "/out";
  o.manual_intrinsics = true;
  const pad::CameraIntrinsics k = smallK();
  o.fx = k.fx;
  o.fy = k.fy;
  o.cx = k.cx;
  o.cy = k.cy;
  const pad::ImportReport r = pad::importDataset(o);
  ASSERT_EQ(r.frames, 6u);
  const Worst w = compare(o.out, truth, {0, 1, 2, 3, 4, 5});
  std::cout << "TUM: worst pitch " << w.pitch / kDeg << " deg, roll " << w.roll / kDeg << " deg, height " << w.height
            << " m, depth " << w.depth << " m\n";
  // Measured: pitch, roll 5e-5 deg, height 2e-6 m; depth 0.5 mm (1/5000 m source steps rounded to
  // millimetres). Bounds 0.2 deg, 5 mm, 0.6 mm.
  EXPECT_LT(w.pitch, 0.2 * kDeg);
  EXPECT_LT(w.roll, 0.2 * kDeg);
  EXPECT_LT(w.height, 0.005);
  EXPECT_LE(w.depth, 0.0006);
  fs::remove_all(o.out);

  // Unmatched stamps: a max gap below the 5 ms depth offset fails naming rgb.txt; skipping counts.
  o.max_gap_s = 0.001;
  const std::string e = errorOf(o);
  EXPECT_NE(e.find("rgb.txt:3"), std::string::npos) << e;
  EXPECT_NE(e.find("--max-gap"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(o.out));
  o.skip_unmatched = true;
  EXPECT_NE(errorOf(o).find("no colour frame has a matching"), std::string::npos);
  fs::remove_all(root);
}

// TUM without ground truth: each frame gets its own floor estimate, the accelerometer (specific force,
// pointing up, in the optical frame) as the up hint.
TEST(DatasetImport, TumWithoutGroundTruthUsesEachFramesFloor) {
  const std::vector<TruthFrame> truth = makeSequence(3, 3, 23);
  const std::string root = tempDir("tum_nogt");
  const std::string src = root + "/rgbd_dataset_freiburg3_generated";
  writeTum(src, truth, false);
  {
    std::ofstream acc(src + "/accelerometer.txt");
    acc << "# accelerometer data\n# timestamp ax ay az\n";
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const Eigen::Vector3d a = -9.81 * pad::gravityFromPitchRoll(truth[i].pose.pitch, truth[i].pose.roll);
      acc << std::fixed << std::setprecision(6) << 1305031102.0 + i / 30.0 + 0.001 << " " << a.x() << " " << a.y()
          << " " << a.z() << "\n";
    }
  }
  pad::ImportOptions o;
  o.format = pad::ImportFormat::kTum;
  o.src = src;
  o.out = root + "/out";
  o.manual_intrinsics = true;
  const pad::CameraIntrinsics k = smallK();
  o.fx = k.fx;
  o.fy = k.fy;
  o.cx = k.cx;
  o.cy = k.cy;
  const pad::ImportReport r = pad::importDataset(o);
  ASSERT_EQ(r.frames, 3u);
  EXPECT_FALSE(r.scenes[0].estimated);
  const Worst w = compare(o.out, truth, {0, 1, 2});
  std::cout << "TUM without ground truth: worst pitch " << w.pitch / kDeg << " deg, roll " << w.roll / kDeg
            << " deg, height " << w.height << " m\n";
  // Single-frame estimates on depth in 1/5000 m: measured worst 0.16 deg pitch, 0.15 deg roll, 1.1 cm
  // height (a low surface next to the floor); bounds as the single-frame sweep: 0.5 deg, 3 cm.
  EXPECT_LT(w.pitch, 0.5 * kDeg);
  EXPECT_LT(w.roll, 0.5 * kDeg);
  EXPECT_LT(w.height, 0.03);
  fs::remove_all(root);
}

// fr1 / fr2 colour is distorted: refused without --distortion, undistorted with it.
TEST(DatasetImport, TumDistortedCameraNeedsDistortionFlag) {
  const std::vector<TruthFrame> truth = makeSequence(3, 2, 22);
  const std::string root = tempDir("tum_fr1");
  const std::string src = root + "/rgbd_dataset_freiburg1_generated";
  writeTum(src, truth);
  pad::ImportOptions o;
  o.format = pad::ImportFormat::kTum;
  o.src = src;
  o.out = root + "/out";
  o.manual_floor = true;
  const std::string e = errorOf(o);
  EXPECT_NE(e.find("--distortion published"), std::string::npos) << e;
  o.distortion = "published";
  const pad::ImportReport r = pad::importDataset(o);
  EXPECT_EQ(r.intrinsics.fx, 517.3);
  const pad::DatasetFrame f = pad::DatasetReader(o.out).frame(0);
  // Undistortion moved pixels: the depth differs from the source somewhere.
  const cv::Mat src_depth = truth[0].depth;
  int differ = 0;
  for (int v = 0; v < src_depth.rows; ++v)
    for (int u = 0; u < src_depth.cols; ++u) {
      const float a = f.depth.at<float>(v, u), b = src_depth.at<float>(v, u);
      differ += !(std::abs(a - b) < 0.002f);
    }
  EXPECT_GT(differ, 100);
  fs::remove_all(o.out);
  o.distortion = "1,2,3";
  EXPECT_NE(errorOf(o).find("5 coefficients"), std::string::npos);
  fs::remove_all(root);
}

// Bad folders: each error names the file; nothing is left at the output.
TEST(DatasetImport, BadFoldersNameTheFile) {
  const std::vector<TruthFrame> truth = makeSequence(4, 3, 31);
  const std::string root = tempDir("bad");
  pad::ImportOptions o = givenFloorOptions(root);
  auto fresh = [&]() {
    fs::remove_all(o.src);
    writeSevenScenes(o.src, truth);
  };
  // Missing depth.
  fresh();
  fs::remove(o.src + "/frame-000001.depth.png");
  std::string e = errorOf(o);
  EXPECT_NE(e.find("frame-000001.depth.png"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(o.out));
  // Wrong size.
  fresh();
  cv::imwrite(o.src + "/frame-000002.depth.png", cv::Mat(60, 80, CV_16UC1, cv::Scalar(1000)));
  e = errorOf(o);
  EXPECT_NE(e.find("frame-000002.depth.png"), std::string::npos) << e;
  EXPECT_NE(e.find("80x60"), std::string::npos) << e;
  // Non-rigid pose (5 % scale).
  fresh();
  Eigen::Matrix4d M = truth[1].T_src.matrix();
  M.topLeftCorner<3, 3>() *= 1.05;
  writeMatrix(o.src + "/frame-000001.pose.txt", M);
  e = errorOf(o);
  EXPECT_NE(e.find("frame-000001.pose.txt"), std::string::npos) << e;
  EXPECT_NE(e.find("not rigid"), std::string::npos) << e;
  // A pose file with 15 numbers.
  fresh();
  { std::ofstream f(o.src + "/frame-000000.pose.txt"); f << "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0\n"; }
  e = errorOf(o);
  EXPECT_NE(e.find("frame-000000.pose.txt"), std::string::npos) << e;
  // An undecodable colour image.
  fresh();
  { std::ofstream f(o.src + "/frame-000002.color.png"); f << "not a png"; }
  e = errorOf(o);
  EXPECT_NE(e.find("frame-000002.color.png"), std::string::npos) << e;
  // Missing TUM depth.txt.
  pad::ImportOptions t = o;
  t.format = pad::ImportFormat::kTum;
  t.src = root + "/tum";
  t.tum_camera = "fr3";
  writeTum(t.src, truth);
  fs::remove(t.src + "/depth.txt");
  e = errorOf(t);
  EXPECT_NE(e.find("depth.txt"), std::string::npos) << e;
  // A bad ground-truth line.
  writeTum(t.src, truth);
  { std::ofstream f(t.src + "/groundtruth.txt", std::ios::app); f << "1305031102.5 1 2 3 0 0 0\n"; }
  e = errorOf(t);
  EXPECT_NE(e.find("groundtruth.txt:"), std::string::npos) << e;
  // The output exists already and is not a dataset padepth wrote (an empty folder counts as absent).
  fresh();
  fs::create_directories(o.out);
  std::ofstream(o.out + "/notes.txt") << "mine";
  e = errorOf(o);
  EXPECT_NE(e.find("which padepth did not write"), std::string::npos) << e;
  EXPECT_TRUE(fs::exists(o.out + "/notes.txt"));
  fs::remove_all(o.out);
  // No staging folder is left behind by the failures.
  for (const auto& entry : fs::directory_iterator(root))
    EXPECT_EQ(entry.path().filename().string().find(".out.partial"), std::string::npos) << entry.path();
  fs::remove_all(root);
}

// Issue 32, item 7: world-to-camera pose files were imported silently (rolls of -116 to +108 deg, the only
// hint 83 floor inliers against 19,127), and --up 1,0,0 --floor-offset 0 wrote negative camera heights.
// Now both are refused, naming the likely cause.
TEST(DatasetImport, WorldToCameraPoseFilesAndCamerasBelowTheFloorAreRefused) {
  const std::vector<TruthFrame> truth = makeSequence(6, 8, 51);
  const std::string root = tempDir("w2c");
  std::vector<TruthFrame> inverted = truth;
  for (TruthFrame& f : inverted) f.T_src = f.T_src.inverse();
  writeSevenScenes(root + "/src", inverted);
  pad::ImportOptions o;
  o.src = root + "/src";
  o.out = root + "/out";
  std::string e = errorOf(o);
  EXPECT_NE(e.find("the pose files look like world-to-camera matrices"), std::string::npos) << e;
  EXPECT_NE(e.find("invert the matrices"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(o.out));
  // The same frames with camera-to-world files import (the right reading wins by far).
  fs::remove_all(root + "/src");
  writeSevenScenes(root + "/src", truth);
  const pad::ImportReport ok = pad::importDataset(o);
  EXPECT_EQ(ok.frames, 8u);
  std::printf("floor inliers of the right files: %d\n", ok.scenes[0].floor.inliers);
  fs::remove_all(o.out);
  // The floor given by hand with up pointing down: every camera below the floor.
  pad::ImportOptions given = givenFloorOptions(root);
  EXPECT_EQ(pad::importDataset(given).frames, 8u);
  fs::remove_all(given.out);
  given.up = -given.up;
  given.floor_offset = -given.floor_offset;
  e = errorOf(given);
  EXPECT_NE(e.find("8 of 8 cameras lie below the floor"), std::string::npos) << e;
  EXPECT_NE(e.find("try the opposite direction"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(given.out));
  fs::remove_all(root);
}

// Issue 32, item 15: fx 0 in camera-intrinsics.txt said "expected 9 numbers" (there were 9); a
// self-symlinked depth file was a raw filesystem error; one empty seq-NN folder aborted the whole
// import; duplicate stamps in rgb.txt were imported twice without a note.
TEST(DatasetImport, IntrinsicsLinksEmptySequencesAndDuplicateStampsAreNamed) {
  const std::vector<TruthFrame> truth = makeSequence(7, 3, 61);
  const std::string root = tempDir("names");
  pad::ImportOptions o = givenFloorOptions(root);
  writeSevenScenes(o.src + "/seq-01", truth);
  { std::ofstream f(o.src + "/seq-01/camera-intrinsics.txt"); f << "0 0 80\n0 146 60\n0 0 1\n"; }
  std::string e = errorOf(o);
  EXPECT_NE(e.find("the focal lengths must be positive pixels, got fx 0 and fy 146"), std::string::npos) << e;
  EXPECT_EQ(e.find("(9 numbers)"), std::string::npos) << e;
  writeSevenScenes(o.src + "/seq-01", truth);
  const std::string depth = o.src + "/seq-01/frame-000001.depth.png";
  fs::remove(depth);
  fs::create_symlink("frame-000001.depth.png", depth);
  e = errorOf(o);
  EXPECT_NE(e.find(depth + ": a symbolic link that points to itself"), std::string::npos) << e;
  fs::remove(depth);
  writeSevenScenes(o.src + "/seq-01", truth);
  fs::create_directories(o.src + "/seq-02");
  const pad::ImportReport r = pad::importDataset(o);
  EXPECT_EQ(r.scenes.size(), 1u);
  EXPECT_EQ(r.frames, 3u);
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_NE(r.notes[0].find("seq-02: no frame files, skipped"), std::string::npos) << r.notes[0];
  EXPECT_EQ(pad::readMetaJson(o.out + "/meta.json")["notes"], nlohmann::json(r.notes));
  // TUM: a stamp listed twice is one frame, with a note.
  pad::ImportOptions t;
  t.format = pad::ImportFormat::kTum;
  t.src = root + "/tum";
  t.out = root + "/tum_out";
  t.tum_camera = "fr3";
  writeTum(t.src, truth);
  std::string first;
  {
    std::ifstream in(t.src + "/rgb.txt");
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line[0] != '#') {
        first = line;
        break;
      }
    }
  }
  std::ofstream(t.src + "/rgb.txt", std::ios::app) << first << "\n";
  const pad::ImportReport tr = pad::importDataset(t);
  EXPECT_EQ(tr.frames, 3u);
  EXPECT_EQ(tr.duplicate_stamps, 1u);
  ASSERT_EQ(tr.notes.size(), 1u);
  EXPECT_NE(tr.notes[0].find("repeats line"), std::string::npos) << tr.notes[0];
  fs::remove_all(root);
}

// Issue 32, item 8: an interrupted import left its staging folder (.X.importing-N) behind. A stop signal
// now ends it between frames (StopRequested, exit 130 / 143 in the verb) with nothing left; a staging
// folder of a process that was killed outright is removed by the next import into the same folder.
TEST(DatasetImport, StoppedImportLeavesNoStagingFolder) {
  const std::vector<TruthFrame> truth = makeSequence(8, 3, 71);
  const std::string root = tempDir("stopped");
  writeSevenScenes(root + "/src", truth);
  const pad::ImportOptions o = givenFloorOptions(root);
  pad::catchStopSignals();
  std::raise(SIGINT);  // recorded: the import stops at its first frame
  int stopped_by = 0;
  try {
    pad::importDataset(o);
  } catch (const pad::StopRequested& e) {
    stopped_by = e.signal();
  }
  pad::releaseStopSignals();
  EXPECT_EQ(stopped_by, SIGINT);
  EXPECT_EQ(pad::unexpectedEntries(root, {"src/"}), std::vector<std::string>{});
  // Left by a killed import (its pid has ended): removed by the next one.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);
  fs::create_directories(root + "/.out.partial-" + std::to_string(child) + "/rgb");
  EXPECT_EQ(pad::importDataset(o).frames, 3u);
  EXPECT_EQ(pad::unexpectedEntries(root, {"src/", "out/"}), std::vector<std::string>{});
  // Killed between moving the old output aside and putting the new one in place: the next run puts the
  // old one back first, so this run (without --overwrite) finds it and is refused; nothing is lost.
  fs::rename(root + "/out", root + "/.out.old-" + std::to_string(child));
  const std::string e = errorOf(o);
  EXPECT_NE(e.find("exists already (a dataset folder written by padepth)"), std::string::npos) << e;
  EXPECT_EQ(pad::unexpectedEntries(root, {"src/", "out/"}), std::vector<std::string>{});
  EXPECT_EQ(pad::DatasetReader(root + "/out").size(), 3u);
  fs::remove_all(root);
}

// Issue 32, item 4, for import as for bag-to-dataset: depth that cannot be right (no valid pixel; metres
// stored where millimetres belong) was written as a dataset that trains to NaN. Now the import is refused
// naming the source and the likely cause, and nothing is left at --out.
TEST(DatasetImport, DepthThatCannotBeRightIsRefused) {
  const std::vector<TruthFrame> truth = makeSequence(9, 3, 81);
  const std::string root = tempDir("implausible");
  writeSevenScenes(root + "/src", truth);
  const pad::ImportOptions o = givenFloorOptions(root);
  auto everyDepth = [&](const cv::Mat& d) {
    for (std::size_t i = 0; i < truth.size(); ++i) {
      char name[48];
      std::snprintf(name, sizeof(name), "/src/frame-%06zu.depth.png", i);
      ASSERT_TRUE(cv::imwrite(root + name, d));
    }
  };
  everyDepth(cv::Mat(truth[0].depth.size(), CV_16UC1, cv::Scalar(65535)));  // 7-Scenes' "invalid" everywhere
  std::string e = errorOf(o);
  EXPECT_NE(e.find("the depth images of " + o.src + ": no valid depth pixel in any of its 3 frames"), std::string::npos)
      << e;
  EXPECT_NE(e.find("nothing was written"), std::string::npos) << e;
  EXPECT_EQ(pad::unexpectedEntries(root, {"src/"}), std::vector<std::string>{});
  everyDepth(cv::Mat(truth[0].depth.size(), CV_16UC1, cv::Scalar(2)));  // 2 "mm": 2 m stored as metres
  e = errorOf(o);
  EXPECT_NE(e.find("the typical depth is 0.002 m"), std::string::npos) << e;
  EXPECT_NE(e.find("metres stored where millimetres are expected"), std::string::npos) << e;
  EXPECT_EQ(pad::unexpectedEntries(root, {"src/"}), std::vector<std::string>{});
  fs::remove_all(root);
}

TEST(DatasetImport, OrthonormalisePose) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  M(0, 1) += 5e-3;
  const Eigen::Isometry3d T = pad::orthonormalisePose(M, 1e-2, "p");
  EXPECT_LT((T.rotation().transpose() * T.rotation() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  M(0, 1) += 2e-2;
  EXPECT_THROW(pad::orthonormalisePose(M, 1e-2, "p"), pad::InputError);
  Eigen::Matrix4d mirror = Eigen::Matrix4d::Identity();
  mirror(2, 2) = -1;
  EXPECT_THROW(pad::orthonormalisePose(mirror, 1e-2, "p"), pad::InputError);
  EXPECT_THROW(pad::parseImportFormat("scannet"), pad::InputError);
}

// The verbs: import end to end, and floor on one frame; bad use exits 2, bad data 1.
TEST(DatasetImport, ImportAndFloorVerbs) {
  const std::vector<TruthFrame> truth = makeSequence(5, 4, 41);
  const std::string root = tempDir("cli");
  writeSevenScenes(root + "/src", truth);
  using pad::test_shell::quote;
  const std::string exe = PADEPTH_EXE;
  pad::test_shell::CommandResult r = pad::test_shell::runCommand(
      exe + " import --format 7scenes --src " + quote(root + "/src") + " --out " + quote(root + "/out"), root + "/log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("floor estimated"), std::string::npos) << r.output;
  EXPECT_EQ(pad::DatasetReader(root + "/out").size(), 4u);
  r = pad::test_shell::runCommand(exe + " import --format scannet --src x --out y", root + "/log");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = pad::test_shell::runCommand(exe + " import --format 7scenes --src " + quote(root + "/nothing") + " --out " +
                                      quote(root + "/out2"), root + "/log");
  EXPECT_EQ(r.exit_code, 1) << r.output;

  const pad::CameraIntrinsics k = smallK();
  std::ostringstream args;
  args << " floor --depth " << quote(root + "/src/frame-000000.depth.png") << " --fx " << k.fx << " --cx " << k.cx
       << " --cy " << k.cy;
  r = pad::test_shell::runCommand(exe + args.str(), root + "/log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  double pitch = 0, sp = 0, roll = 0, sr = 0, h = 0, sh = 0;
  ASSERT_EQ(std::sscanf(r.output.c_str(), "pitch %lf +- %lf deg\nroll %lf +- %lf deg\nheight %lf +- %lf m", &pitch, &sp,
                        &roll, &sr, &h, &sh), 6) << r.output;
  // Printed with 2 decimals (deg) and 3 (m); one frame of millimetre depth: bounds 0.3 deg, 1 cm.
  EXPECT_NEAR(pitch, truth[0].pose.pitch / kDeg, 0.3);
  EXPECT_NEAR(roll, truth[0].pose.roll / kDeg, 0.3);
  EXPECT_NEAR(h, truth[0].pose.height, 0.01);
  r = pad::test_shell::runCommand(exe + " floor --depth " + quote(root + "/src/frame-000000.pose.txt") + " --fx 100",
                                  root + "/log");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  r = pad::test_shell::runCommand(exe + " floor --fx 100", root + "/log");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  fs::remove_all(root);
}

// Issue 32, item 16: `padepth floor` on an upside-down depth image returned a confident wrong pose (a
// plane of the other side taken for the floor), and --cx 1e9 was accepted. Now the upside-down view is
// refused naming the rotation, and a principal point far outside the image is a usage error.
TEST(DatasetImport, FloorVerbRefusesUpsideDownViewsAndFarPrincipalPoints) {
  const std::vector<TruthFrame> truth = makeSequence(9, 1, 81);
  const std::string root = tempDir("floor_flip");
  const std::string upright = root + "/upright.png", flipped = root + "/flipped.png";
  cv::imwrite(upright, depthUnits(truth[0].depth, 1000.0, 0));
  cv::Mat rotated;
  cv::rotate(depthUnits(truth[0].depth, 1000.0, 0), rotated, cv::ROTATE_180);
  cv::imwrite(flipped, rotated);
  using pad::test_shell::quote;
  const pad::CameraIntrinsics k = smallK();
  std::ostringstream intr;
  intr << " --fx " << k.fx << " --cx " << k.cx << " --cy " << k.cy;
  const std::string exe = std::string(PADEPTH_EXE) + " floor --depth ";
  pad::test_shell::CommandResult r = pad::test_shell::runCommand(exe + quote(upright) + intr.str(), root + "/log");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = pad::test_shell::runCommand(exe + quote(flipped) + intr.str(), root + "/log");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("the image looks upside down"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rotate the image by 180 deg"), std::string::npos) << r.output;
  r = pad::test_shell::runCommand(exe + quote(upright) + " --fx 146 --cx 1e9", root + "/log");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--cx 1000000000"), std::string::npos) << r.output;
  r = pad::test_shell::runCommand(exe + quote(upright) + " --fx 146 --cy -500", root + "/log");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  fs::remove_all(root);
}

