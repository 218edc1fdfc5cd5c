// bag-to-dataset: generated bags (raw and compressed) against the generator's own dataset of the same
// frames, frame selection, and bad bags (no roscore).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include <cv_bridge/cv_bridge.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <tf2_msgs/TFMessage.h>

#include "bag_test_support.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/ros/bag_to_dataset.h"
#include "pose_aware_depth/ros/compressed_image.h"
#include "pose_aware_depth/ros/conversions.h"

namespace pose_aware_depth {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

/// 5 s of the hand-held walk at 6 Hz, 96x72: long enough for the IMU filter to settle (the live_camera
/// rostest compares after 3 s too). One raw and one compressed bag with the generator's dataset.
struct Bags {
  std::string raw, compressed, dataset;
  SequenceBagParams params;
};

const Bags& bags() {
  static const Bags b = [] {
    Bags s;
    s.params.preset = "scannet";
    s.params.seconds = 5.0;
    s.params.rate_hz = 6.0;
    s.params.seed = 11;
    s.params.width = 96;
    s.params.height = 72;
    s.params.threads = 2;
    s.raw = bagtest::scratchDir() + "/b2d_raw.bag";
    s.compressed = bagtest::scratchDir() + "/b2d_compressed.bag";
    s.dataset = bagtest::scratchDir() + "/b2d_synth";
    SequenceBagParams p = s.params;
    p.dataset_dir = s.dataset;
    writeSequenceBag(p, s.raw);
    p.dataset_dir.clear();
    p.compressed = true;
    writeSequenceBag(p, s.compressed);
    return s;
  }();
  return b;
}

std::string freshOut(const std::string& name) {
  const std::string d = bagtest::scratchDir() + "/" + name;
  std::error_code ec;
  fs::remove_all(d, ec);
  return d;
}

BagToDatasetOptions optionsFor(const std::string& bag, const std::string& out) {
  BagToDatasetOptions o;
  o.bag_path = bag;
  o.out_dir = out;
  return o;  // defaults: bag-eval's topics, pose source imu, height from tf (odom / base_footprint)
}

double meanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  const cv::Scalar s = cv::mean(d);
  return (s[0] + s[1] + s[2]) / a.channels();
}

/// Compares a bag-to-dataset folder with the generator's; returns the worst pitch / roll error (rad)
/// over frames 3 s or more into the bag.
double compareWithSynth(const std::string& dir, bool compressed) {
  const DatasetReader got(dir), want(bags().dataset);
  EXPECT_EQ(got.size(), want.size());  // the IMU initialises on its first sample: no frame waits
  double worst = 0.0, worst_colour = 0.0;
  int settled = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const DatasetFrame g = got.frame(i);
    const DatasetFrame w = want.frame(want.indexOfId(g.record.id));
    EXPECT_EQ(g.record.intrinsics.width, w.record.intrinsics.width);
    EXPECT_DOUBLE_EQ(g.record.intrinsics.fx, w.record.intrinsics.fx);
    EXPECT_DOUBLE_EQ(g.record.intrinsics.cx, w.record.intrinsics.cx);
    EXPECT_DOUBLE_EQ(g.record.intrinsics.cy, w.record.intrinsics.cy);
    // Height from tf (odom -> base_footprint -> camera), written with 17 digits: exact up to float noise.
    EXPECT_NEAR(g.record.pose.height, w.record.pose.height, 1e-6);
    // T agrees with the row's pose (DATASET.md).
    const CameraPose fromT = poseFromWorldTransform(g.record.T_world_cam);
    EXPECT_NEAR(fromT.pitch, g.record.pose.pitch, 1e-9);
    EXPECT_NEAR(fromT.height, g.record.pose.height, 1e-9);
    // Depth: the bag's 32FC1 metres and compressedDepth's millimetres both become the same millimetre
    // PNG as the generator's (measured: identical), so NaN patterns and values agree exactly.
    cv::Mat gmm = depthToMillimetres(g.depth), wmm = depthToMillimetres(w.depth);
    EXPECT_EQ(cv::countNonZero(gmm != wmm), 0) << "frame " << g.record.id;
    if (compressed) {
      // JPEG at quality 90 on the noisy 96x72 renders: measured mean error 1.6 .. 4.7 grey levels per
      // frame (worst printed below); bound 8. A channel swap or a wrong frame is off by tens.
      const double e = meanAbsDiff(g.rgb, w.rgb);
      worst_colour = std::max(worst_colour, e);
      EXPECT_LT(e, 8.0) << "frame " << g.record.id;
    } else {
      EXPECT_EQ(meanAbsDiff(g.rgb, w.rgb), 0.0) << "frame " << g.record.id;
    }
    if (g.record.id / bags().params.rate_hz >= 3.0) {
      worst = std::max({worst, std::abs(g.record.pose.pitch - w.record.pose.pitch),
                        std::abs(std::remainder(g.record.pose.roll - w.record.pose.roll, 2 * M_PI))});
      ++settled;
    }
  }
  EXPECT_GE(settled, 10);
  if (compressed) std::printf("compressed colour: worst mean abs error per frame %.2f grey levels\n", worst_colour);
  return worst;
}

TEST(BagToDataset, RawBagGivesTheGeneratorsFramesWithTheImuPrior) {
  const std::string out = freshOut("b2d_raw_out");
  const BagToDatasetResult r = bagToDataset(optionsFor(bags().raw, out));
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.frames_written, 30);
  EXPECT_EQ(r.counts["skipped_stale_pose"], 0);
  const double worst = compareWithSynth(out, false);
  // The nodelet's IMU prior against the true pose: the live_camera rostest's bound, 5 deg (measured
  // 1.00 deg worst over the 12 frames after 3 s).
  RecordProperty("imu_vs_truth_max_deg", std::to_string(worst / kDeg));
  std::printf("raw bag: worst IMU prior error after 3 s %.2f deg\n", worst / kDeg);
  EXPECT_LT(worst, 5.0 * kDeg);
  // Splits: contiguous blocks in time, together every frame once.
  const auto train = readFrameList(out + "/splits/train.txt");
  const auto val = readFrameList(out + "/splits/val.txt");
  const auto test = readFrameList(out + "/splits/test.txt");
  EXPECT_EQ(train.size(), 24u);
  EXPECT_EQ(val.size(), 3u);
  EXPECT_EQ(test.size(), 3u);
  EXPECT_LT(train.back(), val.front());
  EXPECT_LT(val.back(), test.front());
  const nlohmann::json meta = readMetaJson(out + "/meta.json");
  EXPECT_EQ(meta["generator"], "padepth bag-to-dataset");
  EXPECT_EQ(meta["pose"]["source"], "imu");
  EXPECT_EQ(meta["bag"], "b2d_raw.bag");  // the file name, not a machine path
  EXPECT_FALSE(fs::exists(out + ".partial-" + std::to_string(::getpid())));
}

TEST(BagToDataset, CompressedBagGivesTheSameFrames) {
  const std::string out = freshOut("b2d_compressed_out");
  BagToDatasetOptions o = optionsFor(bags().compressed, out);
  o.topics.image = sequence_bag::kCompressedImageTopic;
  o.topics.gt = sequence_bag::kCompressedDepthTopic;
  const BagToDatasetResult r = bagToDataset(o);
  EXPECT_EQ(r.frames_written, 30);
  const double worst = compareWithSynth(out, true);
  EXPECT_LT(worst, 5.0 * kDeg);
  EXPECT_EQ(readMetaJson(out + "/meta.json")["topics"]["image_type"], "sensor_msgs/CompressedImage");
}

TEST(BagEvalCompressed, CompressedColourAndDepthAreScoredLikeRaw) {
  // bag-eval reads the same frames from the compressed bag as from the raw one.
  auto run = [](const std::string& bag, bool compressed) {
    BagEvalOptions o;
    o.bag_path = bag;
    o.model_paths = {bagtest::testModel("tiny_cpp.pt")};
    o.pipeline.pose.source = PoseSourceKind::kTf;
    o.pipeline.pose.height_source = HeightSourceKind::kTf;
    o.temp_dir = bagtest::scratchDir();
    if (compressed) {
      o.topics.image = sequence_bag::kCompressedImageTopic;
      o.topics.gt = sequence_bag::kCompressedDepthTopic;
    }
    return evaluateBag(o);
  };
  const BagEvalResult raw = run(bags().raw, false), comp = run(bags().compressed, true);
  EXPECT_EQ(raw.frames_scored, 30);
  EXPECT_EQ(comp.frames_scored, raw.frames_scored);
  EXPECT_EQ(comp.report.counts["bad_images"], 0);
  EXPECT_EQ(comp.report.counts["bad_ground_truth"], 0);
  EXPECT_EQ(comp.report.counts["undecodable_messages"], 0);
  EXPECT_EQ(comp.report.source["image_topic"], sequence_bag::kCompressedImageTopic);
}

TEST(BagToDataset, EveryAndMinimumMotionSelectFrames) {
  BagToDatasetOptions o = optionsFor(bags().raw, freshOut("b2d_every"));
  o.every = 4;
  BagToDatasetResult r = bagToDataset(o);
  EXPECT_EQ(r.frames_written, 8);  // ids 0, 4, ..., 28
  EXPECT_EQ(r.counts["skipped_every"], 22);
  // A named reader: records() is a reference into it, and a temporary's would dangle inside the loop.
  const DatasetReader written(o.out_dir);
  for (const FrameRecord& rec : written.records()) EXPECT_EQ(rec.id % 4, 0);

  // Motion is measured on tf (odom <- camera): a hand-held walk moves ~0.1 m per frame at 6 Hz, so
  // 1 km keeps only the first frame, and 0.3 m keeps fewer frames than all, each far enough apart.
  o = optionsFor(bags().raw, freshOut("b2d_motion_far"));
  o.min_motion_m = 1000.0;
  r = bagToDataset(o);
  EXPECT_EQ(r.frames_written, 1);
  EXPECT_EQ(r.counts["skipped_little_motion"], 29);
  o = optionsFor(bags().raw, freshOut("b2d_motion"));
  o.min_motion_m = 0.3;
  o.min_motion_deg = 30.0;
  r = bagToDataset(o);
  EXPECT_GT(r.frames_written, 1);
  EXPECT_LT(r.frames_written, 30);
  EXPECT_EQ(r.frames_written + r.counts["skipped_little_motion"].get<std::int64_t>(), 30);
}

/// Copies a bag, turning the camera_link -> imu_link mounting in /tf_static by `deg` about camera_link's
/// y axis (REP 103: left; the optical x axis points the other way): the IMU data stays that of the true
/// mounting, so the IMU prior's pitch is off by about `deg` (a wrong IMU mounting tf).
void copyWithTurnedImuMount(const std::string& in, const std::string& out, double deg) {
  rosbag::Bag src(in, rosbag::bagmode::Read), dst(out, rosbag::bagmode::Write);
  dst.setCompression(rosbag::compression::LZ4);
  rosbag::View view(src);
  int turned = 0;
  for (const rosbag::MessageInstance& m : view) {
    if (m.getTopic() == sequence_bag::kTfStaticTopic) {
      tf2_msgs::TFMessage msg = *m.instantiate<tf2_msgs::TFMessage>();
      for (geometry_msgs::TransformStamped& t : msg.transforms) {
        if (t.child_frame_id != sequence_bag::kImuFrame) continue;
        const geometry_msgs::Quaternion& q = t.transform.rotation;
        const Eigen::Quaterniond turned_q =
            Eigen::Quaterniond(Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitY())) *
            Eigen::Quaterniond(q.w, q.x, q.y, q.z);
        t.transform.rotation.w = turned_q.w();
        t.transform.rotation.x = turned_q.x();
        t.transform.rotation.y = turned_q.y();
        t.transform.rotation.z = turned_q.z();
        ++turned;
      }
      dst.write(m.getTopic(), m.getTime(), msg);
    } else {
      dst.write(m.getTopic(), m.getTime(), m, m.getConnectionHeader());
    }
  }
  ASSERT_EQ(turned, 1);
}

// ---- bad bags ------------------------------------------------------------------------------------

/// A hand-written bag: colour (raw or compressed) 64x48 then `small_from` on 32x24, camera_info,
/// 32FC1 depth, and tf odom -> cam only at the frames in `tf_frames`. Frames at t = 1 + 0.5 k s.
struct CustomBag {
  int frames = 6;
  int small_from = 1000;
  std::set<int> tf_frames;
  bool compressed = false;
  int corrupt_frame = -1;  // compressed colour with garbage data
  bool with_depth = true;
  std::string tf_child = "cam";  // another name: tf never reaches the camera's frame
  float depth_m = 2.5f;          // every depth pixel (32FC1): NaN for none valid, 2500 for millimetres as metres
  int passes = 1;                // > 1: the same stamps again, recorded later (a looped `rosbag play`)
};

void writeCustomBag(const std::string& path, const CustomBag& c) {
  rosbag::Bag bag;
  bag.open(path, rosbag::bagmode::Write);
  for (int i = 0; i < c.frames * c.passes; ++i) {
    const int k = i % c.frames;
    const ros::Time t(1.0 + 0.5 * k);
    const ros::Time bag_time(1.0 + 0.5 * i);
    const int w = k >= c.small_from ? 32 : 64, h = k >= c.small_from ? 24 : 48;
    std_msgs::Header hd;
    hd.stamp = t;
    hd.frame_id = "cam";
    if (c.tf_frames.count(k)) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = worldFromCameraRotation(0.0, 80 * kDeg, 0.0);
      T.translation() = Eigen::Vector3d(0.1 * k, 0, 1.2);
      tf2_msgs::TFMessage m;
      m.transforms.push_back(ros_conv::transformMsg(T, "odom", c.tf_child, t));
      bag.write("/tf", bag_time, m);  // before the image: a lookup at the image stamp finds it
    }
    cv::Mat rgb(h, w, CV_8UC3, cv::Scalar(20 * k, 100, 200));
    if (c.compressed) {
      sensor_msgs::CompressedImage m = *ros_conv::compressRgb(rgb, hd, ros_conv::ColourCodec::kPng);
      if (k == c.corrupt_frame) m.data.assign(50, 7);
      bag.write("/camera/color/image_raw/compressed", bag_time, m);
    } else {
      bag.write("/camera/color/image_raw", bag_time, *cv_bridge::CvImage(hd, "rgb8", rgb).toImageMsg());
    }
    CameraIntrinsics K;
    K.width = w;
    K.height = h;
    K.fx = K.fy = w;
    K.cx = (w - 1) / 2.0;
    K.cy = (h - 1) / 2.0;
    bag.write("/camera/color/camera_info", bag_time, *ros_conv::cameraInfoFor(K, hd));
    if (c.with_depth) {
      bag.write("/camera/depth_gt/image", bag_time, *ros_conv::depthToMsg(cv::Mat(h, w, CV_32FC1, cv::Scalar(c.depth_m)), hd));
    }
  }
  bag.close();
}

BagToDatasetOptions customOptions(const std::string& bag, const std::string& out) {
  BagToDatasetOptions o = optionsFor(bag, out);
  o.pose.source = PoseSourceKind::kTf;
  o.pose.height_source = HeightSourceKind::kTf;
  o.pose.gravity_frame = "odom";
  o.pose.floor_frame = "odom";
  // Frames are taken at the end (the window is longer than the bag), so every tf, camera_info and
  // depth message is in: the pose outcome depends only on which stamps tf holds.
  o.reorder_window_s = 10.0;
  return o;
}

std::string errorOf(const BagToDatasetOptions& o) {
  try {
    bagToDataset(o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BagToDataset, MissingAndStalePosesAreSkippedAndCounted) {
  // tf at frames 2 and 3 only: frames 0, 1, 4, 5 get tf's nearest pose, 0.5 .. 1.5 s away from their
  // stamp > max_pose_age 0.2 s: stale.
  CustomBag c;
  c.tf_frames = {2, 3};
  const std::string bag = bagtest::scratchDir() + "/b2d_stale.bag";
  writeCustomBag(bag, c);
  const BagToDatasetOptions o = customOptions(bag, freshOut("b2d_stale_out"));
  const BagToDatasetResult r = bagToDataset(o);
  EXPECT_EQ(r.counts["skipped_waiting_for_pose"], 0);
  EXPECT_EQ(r.counts["skipped_stale_pose"], 4);
  EXPECT_EQ(r.frames_written, 2);
  const auto recs = DatasetReader(o.out_dir).records();
  ASSERT_EQ(recs.size(), 2u);
  EXPECT_EQ(recs[0].id, 2);
  EXPECT_EQ(recs[1].id, 3);
  EXPECT_NEAR(recs[0].pose.pitch, 80 * kDeg, 1e-9);
  EXPECT_NEAR(recs[0].pose.height, 1.2, 1e-9);
  // Missing: tf never reaches the camera's frame, so the pose source keeps waiting: nothing written.
  CustomBag wrong;
  wrong.tf_frames = {0, 1, 2, 3, 4, 5};
  wrong.tf_child = "other_frame";
  const std::string bag2 = bagtest::scratchDir() + "/b2d_missing.bag";
  writeCustomBag(bag2, wrong);
  const BagToDatasetOptions o2 = customOptions(bag2, freshOut("b2d_missing_out"));
  const std::string e = errorOf(o2);
  EXPECT_NE(e.find("no frame could be converted"), std::string::npos) << e;
  EXPECT_NE(e.find("no pose yet"), std::string::npos) << e;
  EXPECT_NE(e.find("[6 times]"), std::string::npos) << e;  // each frame counted
  EXPECT_FALSE(fs::exists(o2.out_dir));
}

TEST(BagToDataset, ChangingImageSizeAndUndecodableImagesAreCounted) {
  CustomBag c;
  c.tf_frames = {0, 1, 2, 3, 4, 5};
  c.small_from = 4;
  c.compressed = true;
  c.corrupt_frame = 1;
  const std::string bag = bagtest::scratchDir() + "/b2d_sizes.bag";
  writeCustomBag(bag, c);
  BagToDatasetOptions o = customOptions(bag, freshOut("b2d_sizes_out"));
  o.topics.image = "/camera/color/image_raw/compressed";
  const BagToDatasetResult r = bagToDataset(o);
  EXPECT_EQ(r.counts["skipped_bad_image"], 1);
  EXPECT_EQ(r.counts["skipped_size_changed"], 2);
  EXPECT_EQ(r.frames_written, 3);
  bool named = false;
  for (const std::string& w : r.warnings) named = named || w.find("image size changed from 64x48 to 32x24") != std::string::npos;
  EXPECT_TRUE(named);
}

TEST(BagToDataset, BadBagsAreClearErrorsAndWriteNothing) {
  CustomBag c;
  c.tf_frames = {0, 1, 2};
  c.with_depth = false;
  const std::string bag = bagtest::scratchDir() + "/b2d_nodepth.bag";
  writeCustomBag(bag, c);
  const std::string out = freshOut("b2d_bad_out");
  BagToDatasetOptions o = customOptions(bag, out);
  std::string e = errorOf(o);
  EXPECT_NE(e.find("has no messages on /camera/depth_gt/image"), std::string::npos) << e;
  EXPECT_NE(e.find("--gt-topic"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out));
  o.topics.info = "/camera/info";
  o.topics.gt = "/camera/color/image_raw";
  e = errorOf(o);
  EXPECT_NE(e.find("has no messages on /camera/info"), std::string::npos) << e;
  EXPECT_NE(e.find("--info-topic"), std::string::npos) << e;
  // Depth topic of the wrong type.
  o = customOptions(bag, out);
  o.topics.gt = "/camera/color/camera_info";
  e = errorOf(o);
  EXPECT_NE(e.find("expected sensor_msgs/Image or sensor_msgs/CompressedImage"), std::string::npos) << e;
  // No pose for any frame: nothing written, the reason listed.
  CustomBag none;
  none.tf_frames = {};
  const std::string bag2 = bagtest::scratchDir() + "/b2d_notf.bag";
  writeCustomBag(bag2, none);
  o = customOptions(bag2, out);
  e = errorOf(o);
  EXPECT_NE(e.find("has no tf"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out));
  // Not a bag; missing bag; existing output without --overwrite; predicted pose.
  o = customOptions(bagtest::scratchDir() + "/missing.bag", out);
  EXPECT_NE(errorOf(o).find("does not exist"), std::string::npos);
  o = customOptions(bags().dataset + "/frames.csv", out);
  EXPECT_NE(errorOf(o).find("is not a ROS bag"), std::string::npos);
  o = customOptions(bag, bags().dataset);
  e = errorOf(o);
  EXPECT_NE(e.find("exists already"), std::string::npos) << e;
  EXPECT_NE(e.find("--overwrite"), std::string::npos) << e;
  o = customOptions(bag, out);
  o.pose.source = PoseSourceKind::kPredicted;
  EXPECT_NE(errorOf(o).find("predicted"), std::string::npos);
}

TEST(BagToDataset, OverwriteReplacesOnlyWhenTheNewFolderIsComplete) {
  CustomBag c;
  c.tf_frames = {0, 1, 2, 3, 4, 5};
  const std::string bag = bagtest::scratchDir() + "/b2d_ok.bag";
  writeCustomBag(bag, c);
  const std::string out = freshOut("b2d_overwrite");
  BagToDatasetOptions o = customOptions(bag, out);
  EXPECT_EQ(bagToDataset(o).frames_written, 6);
  // A failing run (tf never reaches the camera frame: no frame has a pose) leaves the old folder as it was.
  o.overwrite = true;
  CustomBag wrong;
  wrong.tf_frames = {0, 1, 2, 3, 4, 5};
  wrong.tf_child = "other_frame";
  const std::string bag2 = bagtest::scratchDir() + "/b2d_wrong_tf.bag";
  writeCustomBag(bag2, wrong);
  o.bag_path = bag2;
  const std::string e = errorOf(o);
  EXPECT_NE(e.find("no frame could be converted"), std::string::npos) << e;
  EXPECT_EQ(DatasetReader(out).size(), 6u);
  // A successful one replaces it.
  EXPECT_NE(e.find("waiting"), std::string::npos) << e;  // the reason is listed
  o.bag_path = bag;
  o.every = 2;
  EXPECT_EQ(bagToDataset(o).frames_written, 3);
  EXPECT_EQ(DatasetReader(out).size(), 3u);
}

std::string bytesOf(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

std::vector<std::string> entriesOf(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// Issue 32, item 1: `--bag victim.bag --out victim.bag --overwrite` exited 0 and the recording was gone;
// --out onto a plain file or a folder holding other files was replaced the same way. Now each exits 2
// naming what is there, and everything is left as it was. A dataset folder padepth wrote is still
// replaced (with --overwrite).
TEST(BagToDataset, OverwriteNeverReplacesTheBagAPlainFileOrAFolderWithOtherFiles) {
  CustomBag c;
  c.tf_frames = {0, 1, 2, 3, 4, 5};
  const std::string dir = freshOut("b2d_victims");
  fs::create_directories(dir + "/notes");
  const std::string bag = dir + "/victim.bag", thesis = dir + "/thesis.txt";
  writeCustomBag(bag, c);
  std::ofstream(thesis) << "four years of work";
  std::ofstream(dir + "/notes/thesis.txt") << "four years of work";
  const std::string recording = bytesOf(bag);
  const std::string cli = bagtest::padepth() + " bag-to-dataset --quiet --pose-source fixed --bag " + bag;
  bagtest::CommandResult r = bagtest::runCommand(cli + " --out " + bag + " --overwrite");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is this run's input --bag"), std::string::npos) << r.output;
  r = bagtest::runCommand(cli + " --out " + dir + " --overwrite");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("holds this run's input --bag"), std::string::npos) << r.output;
  r = bagtest::runCommand(cli + " --out " + thesis + " --overwrite");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("is a file of 18 bytes, not a dataset folder"), std::string::npos) << r.output;
  r = bagtest::runCommand(cli + " --out " + dir + "/notes --overwrite");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("a folder holding thesis.txt"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("which padepth did not write"), std::string::npos) << r.output;
  EXPECT_EQ(bytesOf(bag), recording);
  EXPECT_EQ(bytesOf(thesis), "four years of work");
  EXPECT_EQ(bytesOf(dir + "/notes/thesis.txt"), "four years of work");
  EXPECT_EQ(entriesOf(dir), (std::vector<std::string>{"notes", "thesis.txt", "victim.bag"}));
  // A dataset folder it wrote: replaced with --overwrite, refused without.
  const std::string ds = freshOut("b2d_victims_ds");
  r = bagtest::runCommand(cli + " --out " + ds);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = bagtest::runCommand(cli + " --out " + ds + " --every 2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("pass --overwrite to replace it"), std::string::npos) << r.output;
  r = bagtest::runCommand(cli + " --out " + ds + " --every 2 --overwrite");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(DatasetReader(ds).size(), 3u);
}

// Issue 32, item 9: `--out DIR/` failed with a misleading message and left an empty folder. The slash
// names the same folder: the dataset is written there and nothing else is left beside it.
TEST(BagToDataset, TrailingSlashOnOutNamesTheSameFolder) {
  CustomBag c;
  c.tf_frames = {0, 1, 2, 3, 4, 5};
  const std::string bag = bagtest::scratchDir() + "/b2d_slash.bag";
  writeCustomBag(bag, c);
  const std::string parent = freshOut("b2d_slash_parent");
  fs::create_directories(parent);
  const std::string cli = bagtest::padepth() + " bag-to-dataset --quiet --pose-source fixed --bag " + bag;
  bagtest::CommandResult r = bagtest::runCommand(cli + " --out " + parent + "/ds/");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(DatasetReader(parent + "/ds").size(), 6u);
  EXPECT_EQ(entriesOf(parent), std::vector<std::string>{"ds"});
  r = bagtest::runCommand(cli + " --out " + parent + "/ds/ --overwrite --every 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(DatasetReader(parent + "/ds").size(), 2u);
  EXPECT_EQ(entriesOf(parent), std::vector<std::string>{"ds"});
}

// Issue 32, item 8: an interrupted bag-to-dataset left its staging folder (X.partial-PID) behind, one
// more per run. SIGINT now stops it between messages with exit 130 and nothing left; a staging folder of
// a run that was killed outright (SIGKILL: nothing can clean up) is removed by the next run.
TEST(BagToDataset, InterruptedRunLeavesNoStagingFolder) {
  SequenceBagParams p;
  p.preset = "scannet";
  p.seconds = 30.0;
  p.rate_hz = 10.0;
  p.seed = 3;
  p.width = 96;
  p.height = 72;
  p.threads = 2;
  const std::string bag = bagtest::scratchDir() + "/b2d_long.bag";
  writeSequenceBag(p, bag);
  const std::string parent = freshOut("b2d_interrupted");
  fs::create_directories(parent);
  const std::string out = parent + "/ds";
  // Started in the background; SIGINT as soon as its staging folder exists (300 frames to write after).
  const std::string script = parent + "/../b2d_interrupt.sh";
  std::ofstream(script) << bagtest::padepth() << " bag-to-dataset --quiet --bag " << bag << " --out " << out
                        << " > " << parent << "/../b2d_interrupt.log 2>&1 & pid=$!\n"
                        << "for i in $(seq 2000); do ls -a " << parent << " | grep -q partial && break; sleep 0.005; "
                        << "done\nkill -INT $pid\nwait $pid\nexit $?\n";
  const int rc = std::system(("/bin/sh " + script).c_str());
  const std::string log = bytesOf(parent + "/../b2d_interrupt.log");
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 130) << log;
  EXPECT_NE(log.find("stopped by SIGINT"), std::string::npos) << log;
  EXPECT_EQ(entriesOf(parent), std::vector<std::string>{});
  // The same run killed outright leaves its staging folder; the next run removes it.
  std::ofstream(script) << bagtest::padepth() << " bag-to-dataset --quiet --bag " << bag << " --out " << out
                        << " > /dev/null 2>&1 & pid=$!\n"
                        << "for i in $(seq 2000); do ls -a " << parent << " | grep -q partial && break; sleep 0.005; "
                        << "done\nkill -KILL $pid\nwait $pid\nexit 0\n";
  ASSERT_EQ(std::system(("/bin/sh " + script).c_str()), 0);
  ASSERT_EQ(entriesOf(parent).size(), 1u);
  EXPECT_EQ(entriesOf(parent)[0].rfind(".ds.partial-", 0), 0u);
  const bagtest::CommandResult again =
      bagtest::runCommand(bagtest::padepth() + " bag-to-dataset --quiet --every 50 --bag " + bag + " --out " + out);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(entriesOf(parent), std::vector<std::string>{"ds"});
}

// Issue 32, item 4: a bag whose depth is all NaN, or millimetres sent as 32FC1 metres, gave a dataset with
// exit 0 and no warning (training on it ran with loss NaN). Now it is refused with exit 1, naming the
// topic and the likely cause, and nothing is written.
TEST(BagToDataset, DepthThatCannotBeRightIsRefused) {
  CustomBag c;
  c.tf_frames = {0, 1, 2, 3, 4, 5};
  c.depth_m = std::numeric_limits<float>::quiet_NaN();
  const std::string nan_bag = bagtest::scratchDir() + "/b2d_nan_depth.bag";
  writeCustomBag(nan_bag, c);
  const std::string out = freshOut("b2d_bad_depth");
  std::string e = errorOf(customOptions(nan_bag, out));
  EXPECT_NE(e.find("depth on /camera/depth_gt/image: no valid depth pixel in any of its 6 frames"), std::string::npos)
      << e;
  EXPECT_NE(e.find("nothing was written"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out));
  c.depth_m = 2500.0f;  // 2.5 m in millimetres, in a 32FC1 (metres) image
  const std::string mm_bag = bagtest::scratchDir() + "/b2d_mm_depth.bag";
  writeCustomBag(mm_bag, c);
  e = errorOf(customOptions(mm_bag, out));
  EXPECT_NE(e.find("the typical depth is 2.5e+03 m"), std::string::npos) << e;
  EXPECT_NE(e.find("millimetres sent as metres"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out));
  const bagtest::CommandResult r = bagtest::runCommand(bagtest::padepth() + " bag-to-dataset --quiet --pose-source "
                                                       "fixed --bag " + mm_bag + " --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("/camera/depth_gt/image"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

// Issue 32, item 4: `--floor-check` said "the pose prior agrees with the depth's floor" with no frame
// showing a floor (or one, under its 5-frame minimum). Now it says there were not enough to judge.
TEST(BagToDataset, FloorCheckWithoutEnoughFloorFramesClaimsNoAgreement) {
  CustomBag c;  // depth 2.5 m everywhere: a wall, no floor in any frame
  c.tf_frames = {0, 1, 2, 3, 4, 5};
  const std::string bag = bagtest::scratchDir() + "/b2d_wall.bag";
  writeCustomBag(bag, c);
  BagToDatasetOptions o = customOptions(bag, freshOut("b2d_wall_out"));
  o.floor_check_every = 1;
  const BagToDatasetResult r = bagToDataset(o);
  EXPECT_EQ(r.floor_check["frames_without_floor"].get<int>(), 6);
  EXPECT_EQ(r.floor_check["verdict"], "not enough frames with a floor");
  EXPECT_NE(r.floor_check_not_judged.find("not enough frames with a floor to judge (0 of 6"), std::string::npos)
      << r.floor_check_not_judged;
  const bagtest::CommandResult cli = bagtest::runCommand(bagtest::padepth() + " bag-to-dataset --quiet --pose-source "
                                                         "fixed --floor-check --bag " + bag + " --out " +
                                                         freshOut("b2d_wall_cli"));
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_EQ(cli.output.find("agrees"), std::string::npos) << cli.output;
  EXPECT_NE(cli.output.find("floor check: not enough frames with a floor to judge"), std::string::npos) << cli.output;
}

// Issue 32, item 5: `--pose-source fixed` without --config wrote camera height 0 m on every row (the
// nodelet's default is 1.5 m), and a bag without tf was told to use --height-source / --fixed-height,
// which do not exist. Now the offline default is the nodelet's (one constant; config/default.yaml says
// the same) and the advice names flags and parameters that exist (test_advice_names.cpp checks all).
TEST(BagToDataset, FixedPoseSourceHasTheNodeletsDefaultHeight) {
  EXPECT_EQ(PosePolicy().fixed.height, kDefaultFixedHeightM);
  EXPECT_EQ(kDefaultFixedHeightM, 1.5);
  const std::string yaml = bytesOf(std::string(PADEPTH_SOURCE_DIR) + "/config/default.yaml");
  EXPECT_NE(yaml.find("fixed_height_m: 1.5 "), std::string::npos);
  CustomBag c;
  c.tf_frames = {};
  const std::string bag = bagtest::scratchDir() + "/b2d_fixed.bag";
  writeCustomBag(bag, c);
  const std::string out = freshOut("b2d_fixed_out");
  const bagtest::CommandResult r =
      bagtest::runCommand(bagtest::padepth() + " bag-to-dataset --quiet --pose-source fixed --bag " + bag + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const DatasetReader d(out);
  ASSERT_EQ(d.size(), 6u);
  for (const FrameRecord& rec : d.records()) {
    EXPECT_EQ(rec.pose.height, 1.5);
    EXPECT_NEAR(rec.pose.pitch, M_PI / 2, 1e-12);
  }
  const bagtest::CommandResult no_tf =
      bagtest::runCommand(bagtest::padepth() + " bag-to-dataset --quiet --pose-source tf --bag " + bag + " --out " + out + "2");
  EXPECT_EQ(no_tf.exit_code, 1) << no_tf.output;
  EXPECT_NE(no_tf.output.find("has no tf"), std::string::npos) << no_tf.output;
  EXPECT_NE(no_tf.output.find("--pose-source fixed"), std::string::npos) << no_tf.output;
  EXPECT_EQ(no_tf.output.find("--height-source"), std::string::npos) << no_tf.output;
  EXPECT_EQ(no_tf.output.find("--fixed-height"), std::string::npos) << no_tf.output;
}

// Issue 32, item 12: a looped bag (the same stamps again, recorded later) printed 242 TF_REPEATED_DATA
// lines even with --quiet, blamed "NaN, unnormalised quaternion or empty frame ids", and its second pass
// counted as "no camera_info". Now the jump back starts a new pass (tf and IMU state cleared, its own
// clock): every frame of both passes is converted, one warning names the jump, tf2 prints nothing.
TEST(BagToDataset, LoopedBagIsConvertedPassByPassWithOneReport) {
  CustomBag c;
  c.frames = 12;  // 5.5 s of stamps: the loop jumps back by more than the 3 s a late message may lag
  c.tf_frames = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  c.passes = 2;
  const std::string bag = bagtest::scratchDir() + "/b2d_looped.bag";
  writeCustomBag(bag, c);
  BagToDatasetOptions o = customOptions(bag, freshOut("b2d_looped_out"));
  o.reorder_window_s = 0.5;
  const BagToDatasetResult r = bagToDataset(o);
  EXPECT_EQ(r.frames_written, 24) << r.counts.dump();
  EXPECT_EQ(r.counts["time_jumps"], 1);
  EXPECT_EQ(r.counts["skipped_no_camera_info"], 0);
  EXPECT_EQ(r.counts["tf_rejected"], 0);
  int jump_lines = 0;
  for (const std::string& w : r.warnings) jump_lines += w.find("jump back by 5.5 s") != std::string::npos;
  EXPECT_EQ(jump_lines, 1);
  std::ofstream(bagtest::scratchDir() + "/b2d_odom.yaml") << "gravity_frame: odom\nfloor_frame: odom\n";
  const bagtest::CommandResult cli = bagtest::runCommand(bagtest::padepth() + " bag-to-dataset --quiet --pose-source tf "
                                                         "--config " + bagtest::scratchDir() + "/b2d_odom.yaml --bag " +
                                                         bag + " --out " + freshOut("b2d_looped_cli"));
  EXPECT_EQ(cli.exit_code, 0) << cli.output;
  EXPECT_EQ(cli.output.find("TF_REPEATED_DATA"), std::string::npos) << cli.output;
  EXPECT_EQ(cli.output.find("warning"), std::string::npos) << cli.output;
}

// The floor check compares the prior with the floor each frame's depth shows: the nodelet's IMU prior
// on the generated bag agrees; a mounting tf turned by 10 deg and a fixed height 0.5 m too high are
// named, each with its likely cause.
TEST(BagToDataset, FloorCheckAgreesWithTheRightPriorAndNamesAWrongOne) {
  BagToDatasetOptions o = optionsFor(bags().raw, freshOut("b2d_floor_ok"));
  o.floor_check_every = 1;
  const BagToDatasetResult ok = bagToDataset(o);
  const nlohmann::json& f = ok.floor_check;
  ASSERT_FALSE(f.is_null());
  std::printf("floor check, right prior: %s\n", f.dump().c_str());
  EXPECT_EQ(f["frames_checked"].get<int>(), 30);
  EXPECT_TRUE(ok.floor_check_warning.empty()) << ok.floor_check_warning;
  EXPECT_TRUE(f["warning"].is_null());
  EXPECT_EQ(readMetaJson(o.out_dir + "/meta.json")["floor_check"], f);
  // Measured: 20 of 30 frames show a floor (96x72 hand-held views, often of walls and furniture);
  // pitch prior - floor median +0.97 deg, p90 1.11 deg (the IMU filter's lag on the walk, as in the
  // test above), roll median -0.13 deg, height 1e-9 m (tf height, exact depth). Bounds: 15 frames,
  // pitch median 1.5 deg signed / 2 deg absolute (the warning's 3 deg lies above), height 3 cm.
  const int with_floor = 30 - f["frames_without_floor"].get<int>();
  EXPECT_GE(with_floor, 15);
  EXPECT_LT(std::abs(f["pitch_deg"]["median_signed"].get<double>()), 1.5);
  EXPECT_LT(f["pitch_deg"]["median_abs"].get<double>(), 2.0);
  EXPECT_LT(std::abs(f["height_m"]["median_signed"].get<double>()), 0.03);

  // Every 3rd written frame only.
  o = optionsFor(bags().raw, freshOut("b2d_floor_every"));
  o.floor_check_every = 3;
  EXPECT_EQ(bagToDataset(o).floor_check["frames_checked"].get<int>(), 10);

  // A wrong IMU mounting tf: the prior's pitch is off by about 10 deg.
  const std::string turned = bagtest::scratchDir() + "/b2d_turned_imu.bag";
  copyWithTurnedImuMount(bags().raw, turned, 10.0);
  o = optionsFor(turned, freshOut("b2d_floor_turned"));
  o.floor_check_every = 1;
  const BagToDatasetResult bad_mount = bagToDataset(o);
  std::printf("floor check, IMU mount turned 10 deg: %s\n", bad_mount.floor_check.dump().c_str());
  // Measured 10.95 deg (the turn plus the IMU's 0.97 deg of the right prior). Bound 10 +- 2 deg.
  EXPECT_NEAR(std::abs(bad_mount.floor_check["pitch_deg"]["median_signed"].get<double>()), 10.0, 2.0);
  EXPECT_NE(bad_mount.floor_check_warning.find("pitch is off by"), std::string::npos) << bad_mount.floor_check_warning;
  EXPECT_NE(bad_mount.floor_check_warning.find("IMU mounting"), std::string::npos) << bad_mount.floor_check_warning;
  EXPECT_EQ(bad_mount.floor_check_warning.find("camera height"), std::string::npos) << bad_mount.floor_check_warning;
  bool listed = false;
  for (const std::string& w : bad_mount.warnings) listed = listed || w.rfind("floor check: ", 0) == 0;
  EXPECT_TRUE(listed);
  // The command line says it on stdout, also under --quiet.
  const std::string cli = bagtest::padepth() + " bag-to-dataset --quiet --bag " + turned + " --out ";
  const bagtest::CommandResult run = bagtest::runCommand(cli + freshOut("b2d_floor_cli") + " --floor-check");
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("floor check: WARNING: the prior's pitch is off by"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("frames checked"), std::string::npos) << run.output;
  EXPECT_EQ(bagtest::runCommand(cli + freshOut("b2d_floor_cli2") + " --floor-check-every 2").exit_code, 2);

  // A wrong camera height (height source fixed, 0.5 m above the walk's mean height).
  double mean_height = 0.0;
  const DatasetReader truth(bags().dataset);
  for (const FrameRecord& rec : truth.records()) mean_height += rec.pose.height / truth.size();
  o = optionsFor(bags().raw, freshOut("b2d_floor_height"));
  o.floor_check_every = 1;
  o.pose.height_source = HeightSourceKind::kFixed;
  o.pose.fixed.height = mean_height + 0.5;
  const BagToDatasetResult bad_height = bagToDataset(o);
  std::printf("floor check, fixed height %.2f m: %s\n", o.pose.fixed.height, bad_height.floor_check.dump().c_str());
  EXPECT_NE(bad_height.floor_check_warning.find("camera height"), std::string::npos) << bad_height.floor_check_warning;
  EXPECT_EQ(bad_height.floor_check_warning.find("pitch is off"), std::string::npos) << bad_height.floor_check_warning;
  // Measured 0.487 m (the fixed height against each frame's true height). Bound 0.5 +- 0.1 m.
  EXPECT_NEAR(bad_height.floor_check["height_m"]["median_signed"].get<double>(), 0.5, 0.1);

  // Bad value.
  o.floor_check_every = -1;
  EXPECT_NE(errorOf(o).find("--floor-check-every"), std::string::npos);
}

}  // namespace
}  // namespace pose_aware_depth
