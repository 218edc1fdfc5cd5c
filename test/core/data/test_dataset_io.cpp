// Dataset folder I/O: round trip of rendered frames, depth encoding, frame lists, and every
// corrupt / missing file giving an InputError that names the file.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;

namespace {

/// A fresh folder under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    path_ = (fs::temp_directory_path() /
             ("padepth_dsio_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
                .string();
    fs::remove_all(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return (fs::path(path_) / rel).string(); }

 private:
  std::string path_;
};

void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

std::string readText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

/// Expects an InputError whose message contains every one of `parts`.
template <typename F>
void expectInputError(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const pad::InputError& e) {
    const std::string what = e.what();
    for (const std::string& p : parts) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
  }
}

struct Written {
  std::vector<pad::FrameRecord> records;
  std::vector<pad::RenderedFrame> frames;
};

/// Renders and writes a 3-frame dataset (ids 0, 7, 1234567) into dir.
Written writeSmallDataset(const std::string& dir) {
  Written w;
  const pad::CameraIntrinsics k = pad::CameraIntrinsics::centred(64, 48, 60.0);
  const std::vector<std::int64_t> ids = {0, 7, 1234567};
  pad::createDatasetFolder(dir);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const int scene_id = static_cast<int>(i);
    const pad::Scene s = pad::makeScene(3, scene_id);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = pad::worldFromCameraRotation(0.4 + i, 1.4 + 0.1 * i, 0.05 * i);
    T.translation() = Eigen::Vector3d(0.1 * i, -0.2, 1.3 + 0.1 * i);
    pad::RenderOptions opt;
    opt.noise_sigma = 2.0;
    opt.frame_id = static_cast<std::uint64_t>(ids[i]);
    w.frames.push_back(pad::renderFrame(s, k, T, opt));
    w.records.push_back(pad::makeFrameRecord(ids[i], scene_id, k, T));
    pad::writeFrameImages(dir, ids[i], w.frames.back().rgb, w.frames.back().depth);
  }
  // One frame with invalid and out-of-range depth, to check the encoding of those.
  w.frames[1].depth.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
  w.frames[1].depth.at<float>(0, 1) = 70.0f;
  w.frames[1].depth.at<float>(0, 2) = -1.0f;
  pad::writeFrameImages(dir, ids[1], w.frames[1].rgb, w.frames[1].depth);
  pad::writeFramesCsv((fs::path(dir) / "frames.csv").string(), w.records);
  pad::writeMetaJson((fs::path(dir) / "meta.json").string(), {{"generator_version", "test"}, {"seed", 3}});
  return w;
}

}  // namespace

// Write then read: identical RGB, depth within 0.5 mm (measured max 0.5 mm = the rounding), NaN
// where written invalid, CSV values bit-exact (17 significant digits), meta.json equal.
TEST(DatasetIo, RoundTrip) {
  TempDir tmp("roundtrip");
  const Written w = writeSmallDataset(tmp.path());
  EXPECT_TRUE(fs::exists(tmp / "rgb/000000.png"));
  EXPECT_TRUE(fs::exists(tmp / "depth/000007.png"));
  EXPECT_TRUE(fs::exists(tmp / "rgb/1234567.png"));

  const pad::DatasetReader reader(tmp.path());
  ASSERT_EQ(reader.size(), 3u);
  EXPECT_EQ(reader.meta()["seed"], 3);
  double max_err = 0.0;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const pad::FrameRecord& a = w.records[i];
    const pad::FrameRecord& b = reader.records()[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.scene_id, b.scene_id);
    EXPECT_EQ(a.pose.pitch, b.pose.pitch);
    EXPECT_EQ(a.pose.roll, b.pose.roll);
    EXPECT_EQ(a.pose.height, b.pose.height);
    EXPECT_EQ(a.intrinsics.fx, b.intrinsics.fx);
    EXPECT_EQ(a.intrinsics.cx, b.intrinsics.cx);
    EXPECT_EQ(a.intrinsics.cy, b.intrinsics.cy);
    EXPECT_EQ(a.intrinsics.width, b.intrinsics.width);
    EXPECT_EQ(a.intrinsics.height, b.intrinsics.height);
    EXPECT_TRUE(a.T_world_cam.matrix() == b.T_world_cam.matrix());
    // The pose columns agree with T.
    const pad::CameraPose p = pad::poseFromWorldTransform(b.T_world_cam);
    EXPECT_NEAR(p.pitch, b.pose.pitch, 1e-12);

    const pad::DatasetFrame f = reader.frame(i);
    ASSERT_EQ(f.rgb.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(f.rgb, w.frames[i].rgb, cv::NORM_INF), 0.0);
    ASSERT_EQ(f.depth.type(), CV_32FC1);
    for (int v = 0; v < f.depth.rows; ++v) {
      for (int u = 0; u < f.depth.cols; ++u) {
        const float src = w.frames[i].depth.at<float>(v, u), got = f.depth.at<float>(v, u);
        if (!(src > 0.0f) || src > 65.535f) {
          EXPECT_TRUE(std::isnan(got)) << "frame " << i << " u=" << u << " v=" << v;
          continue;
        }
        max_err = std::max(max_err, static_cast<double>(std::abs(src - got)));
      }
    }
  }
  EXPECT_LE(max_err, 0.0005 + 1e-6);
  EXPECT_EQ(reader.indexOfId(1234567), 2u);
  expectInputError([&] { reader.indexOfId(5); }, {"frames.csv", "no frame with id 5"});
  // RGB on disk is in PNG's RGB order: OpenCV reads it back as BGR.
  const cv::Mat bgr = cv::imread(tmp / "rgb/000000.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(bgr.at<cv::Vec3b>(5, 5)[2], w.frames[0].rgb.at<cv::Vec3b>(5, 5)[0]);
  // Overwrite protection.
  expectInputError([&] { pad::createDatasetFolder(tmp.path()); }, {tmp.path(), "already holds a dataset"});
  EXPECT_NO_THROW(pad::createDatasetFolder(tmp.path(), true));
}

TEST(DatasetIo, DepthEncoding) {
  cv::Mat d(1, 8, CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float values[8] = {nan, -1.0f, 0.0f, 0.0004f, 1.2344f, 1.2346f, 65.535f, 65.6f};
  for (int i = 0; i < 8; ++i) d.at<float>(0, i) = values[i];
  const cv::Mat mm = pad::depthToMillimetres(d);
  const std::uint16_t expected[8] = {0, 0, 0, 0, 1234, 1235, 65535, 0};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(mm.at<std::uint16_t>(0, i), expected[i]) << i;
  const cv::Mat back = pad::depthFromMillimetres(mm);
  EXPECT_TRUE(std::isnan(back.at<float>(0, 0)));
  EXPECT_FLOAT_EQ(back.at<float>(0, 4), 1.234f);
  EXPECT_THROW(pad::depthToMillimetres(cv::Mat(2, 2, CV_64FC1)), pad::InputError);
  EXPECT_THROW(pad::depthFromMillimetres(cv::Mat(2, 2, CV_8UC1)), pad::InputError);
  EXPECT_EQ(pad::frameFileStem(42), "000042");
  EXPECT_EQ(pad::frameFileStem(12345678), "12345678");
  EXPECT_THROW(pad::frameFileStem(-1), pad::InputError);
}

TEST(DatasetIo, FrameListsRoundTripAndErrors) {
  TempDir tmp("lists");
  fs::create_directories(tmp.path());
  const std::string p = tmp / "train.txt";
  pad::writeFrameList(p, {5, 3, 100000000}, "train frames\nscenes 1, 2");
  EXPECT_EQ(readText(p).substr(0, 2), "# ");
  EXPECT_EQ(pad::readFrameList(p), (std::vector<std::int64_t>{5, 3, 100000000}));
  writeText(p, "# c\n\n 4 \r\n9\n");
  EXPECT_EQ(pad::readFrameList(p), (std::vector<std::int64_t>{4, 9}));
  writeText(p, "1\n2\nabc\n");
  expectInputError([&] { pad::readFrameList(p); }, {p + ":3", "abc"});
  writeText(p, "1\n2\n1\n");
  expectInputError([&] { pad::readFrameList(p); }, {p + ":3", "duplicate", "line 1"});
  writeText(p, "-4\n");
  expectInputError([&] { pad::readFrameList(p); }, {p + ":1"});
  expectInputError([&] { pad::readFrameList(tmp / "missing.txt"); }, {"missing.txt"});

  std::vector<pad::FrameRecord> recs(4);
  for (int i = 0; i < 4; ++i) {
    recs[i].id = 10 + i;
    recs[i].scene_id = i % 2;
  }
  EXPECT_EQ(pad::frameIdsInScenes(recs, {1}), (std::vector<std::int64_t>{11, 13}));
}

// Every broken piece of a dataset folder gives an InputError that names the file (and the line for
// frames.csv) and says what is wrong.
TEST(DatasetIo, CorruptOrMissingFilesNameTheFile) {
  TempDir tmp("corrupt");
  writeSmallDataset(tmp.path());
  const std::string csv = tmp / "frames.csv";
  const std::string good_csv = readText(csv);
  const std::string header = good_csv.substr(0, good_csv.find('\n') + 1);
  const std::string row1 = good_csv.substr(header.size(), good_csv.find('\n', header.size()) + 1 - header.size());

  // Missing / empty / wrong header.
  expectInputError([&] { pad::DatasetReader r(tmp / "nope"); }, {"nope", "not a folder"});
  fs::rename(csv, csv + ".bak");
  expectInputError([&] { pad::DatasetReader r(tmp.path()); }, {csv, "missing"});
  fs::rename(csv + ".bak", csv);
  writeText(csv, "");
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv, "empty"});
  writeText(csv, "id,scene_id,pitch\n");
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":1", "header", "T23"});

  // Bad rows, with line numbers.
  auto withRow = [&](const std::string& row) { writeText(csv, header + row1 + row); };
  withRow("1,0,1.5\n");
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":3", "expected 23", "got 3"});
  std::string bad = row1;
  bad.replace(bad.find(','), 1, ",x");  // scene_id "x0"
  withRow(bad);
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":3", "scene_id"});
  withRow(row1);
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":3", "duplicate id 0", "line 2"});
  auto fields = [&](const std::string& row) {
    std::vector<std::string> f;
    std::stringstream ss(row.substr(0, row.find('\n')));
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    return f;
  };
  auto join = [](const std::vector<std::string>& f) {
    std::string s;
    for (std::size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
    return s + "\n";
  };
  std::vector<std::string> f = fields(row1);
  f[0] = "99";
  f[5] = "-300";  // fx
  withRow(join(f));
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":3", "fx"});
  f = fields(row1);
  f[0] = "99";
  f[11] = "2.0";  // T00: not a rotation any more
  withRow(join(f));
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":3", "rotation"});
  f = fields(row1);
  f[0] = "99";
  f[2] = "4.0";  // pitch > pi
  withRow(join(f));
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":3", "pitch_rad"});
  f = fields(row1);
  f[0] = "99";
  f[4] = "nan";
  withRow(join(f));
  expectInputError([&] { pad::readFramesCsv(csv); }, {csv + ":3", "cam_height_m"});
  // CRLF and blank lines are fine.
  auto crlfLine = [](const std::string& l) { return l.substr(0, l.size() - 1) + "\r\n"; };
  writeText(csv, crlfLine(header) + "\r\n" + crlfLine(row1) + "\n");
  EXPECT_EQ(pad::readFramesCsv(csv).size(), 1u);
  writeText(csv, good_csv);

  // meta.json.
  const std::string meta = tmp / "meta.json";
  const std::string good_meta = readText(meta);
  writeText(meta, "{ not json");
  expectInputError([&] { pad::DatasetReader r(tmp.path()); }, {meta, "JSON"});
  writeText(meta, "[1, 2]");
  expectInputError([&] { pad::DatasetReader r(tmp.path()); }, {meta, "object"});
  fs::remove(meta);
  expectInputError([&] { pad::DatasetReader r(tmp.path()); }, {meta, "missing"});
  writeText(meta, good_meta);

  const pad::DatasetReader reader(tmp.path());
  // Missing PNG.
  const std::string rgb7 = tmp / "rgb/000007.png";
  fs::rename(rgb7, rgb7 + ".bak");
  expectInputError([&] { reader.frame(1); }, {rgb7, "missing"});
  fs::rename(rgb7 + ".bak", rgb7);
  // Corrupt PNG (truncated).
  const std::string depth7 = tmp / "depth/000007.png";
  const std::string good_depth = readText(depth7);
  writeText(depth7, good_depth.substr(0, 40));
  expectInputError([&] { reader.frame(1); }, {depth7, "decode"});
  // Wrong bit depth: an 8-bit depth PNG.
  cv::imwrite(depth7, cv::Mat(48, 64, CV_8UC1, cv::Scalar(3)));
  expectInputError([&] { reader.frame(1); }, {depth7, "16-bit", "CV_8UC1"});
  // Wrong size.
  cv::imwrite(depth7, cv::Mat(40, 64, CV_16UC1, cv::Scalar(1000)));
  expectInputError([&] { reader.frame(1); }, {depth7, "64x40", "64x48"});
  writeText(depth7, good_depth);
  // Grey RGB image.
  cv::imwrite(rgb7, cv::Mat(48, 64, CV_8UC1, cv::Scalar(3)));
  expectInputError([&] { reader.frame(1); }, {rgb7, "3-channel"});
  // A 16-bit colour image is not 8-bit RGB.
  cv::imwrite(rgb7, cv::Mat(48, 64, CV_16UC3, cv::Scalar(3, 3, 3)));
  expectInputError([&] { reader.frame(1); }, {rgb7, "8-bit"});
  expectInputError([&] { reader.frame(3); }, {"out of range"});
}

TEST(DatasetIo, WriterRejectsBadInput) {
  TempDir tmp("writer");
  pad::createDatasetFolder(tmp.path());
  cv::Mat rgb(4, 4, CV_8UC3), depth(4, 4, CV_32FC1, cv::Scalar(1.0));
  EXPECT_THROW(pad::writeFrameImages(tmp.path(), 0, cv::Mat(4, 4, CV_8UC1), depth), pad::InputError);
  EXPECT_THROW(pad::writeFrameImages(tmp.path(), 0, rgb, cv::Mat(4, 5, CV_32FC1)), pad::InputError);
  expectInputError([&] { pad::writeFrameImages(tmp / "no/such", 0, rgb, depth); }, {"no/such"});
  std::vector<pad::FrameRecord> recs(1);
  recs[0].intrinsics = pad::CameraIntrinsics::centred(4, 4, 3.0);
  recs[0].pose.height = std::nan("");
  expectInputError([&] { pad::writeFramesCsv(tmp / "frames.csv", recs); }, {"frames.csv", "non-finite"});
  expectInputError([&] { pad::writeFramesCsv(tmp / "no/such/frames.csv", {}); }, {"no/such/frames.csv"});
}
