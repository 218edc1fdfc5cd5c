// .npy / float TIFF / colour PNG files of float planes (array_io.h).
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/base/error.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;

namespace {

class ArrayIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("padepth_test_array_io_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Planes with distinct, non-round values (and a NaN, a -0, an inf) so a round trip is bit-exact or not.
  static std::vector<cv::Mat> makePlanes(int c, int h, int w) {
    std::vector<cv::Mat> planes;
    for (int i = 0; i < c; ++i) {
      cv::Mat p(h, w, CV_32FC1);
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) p.at<float>(v, u) = std::sin(1.0f + i * 100 + v * 7.3f + u * 0.37f) * 1e3f;
      }
      planes.push_back(p);
    }
    planes[0].at<float>(0, 1) = std::numeric_limits<float>::quiet_NaN();
    planes[0].at<float>(1, 0) = -0.0f;
    planes[0].at<float>(1, 1) = -std::numeric_limits<float>::infinity();
    return planes;
  }

  static void expectBitEqual(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(b[i].type(), CV_32FC1);
      ASSERT_EQ(a[i].size(), b[i].size());
      for (int r = 0; r < a[i].rows; ++r) {
        ASSERT_EQ(std::memcmp(a[i].ptr<float>(r), b[i].ptr<float>(r), a[i].cols * sizeof(float)), 0)
            << "plane " << i << " row " << r;
      }
    }
  }

  static std::string fileBytes(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }

  template <typename F>
  static void expectInputError(F&& f, const std::string& must_contain) {
    try {
      f();
      ADD_FAILURE() << "no InputError (expected one mentioning '" << must_contain << "')";
    } catch (const pad::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(must_contain), std::string::npos) << e.what();
    }
  }

  fs::path dir_;
};

}  // namespace

TEST_F(ArrayIo, NpyHeaderBytesAreValidNpy10) {
  const std::vector<cv::Mat> planes = makePlanes(3, 4, 5);
  const std::string p = path("m.npy");
  pad::writeNpy(p, planes);
  const std::string b = fileBytes(p);
  ASSERT_GE(b.size(), 10u);
  EXPECT_EQ(b.substr(0, 6), std::string("\x93NUMPY", 6));
  EXPECT_EQ(b[6], '\x01');  // version 1.0
  EXPECT_EQ(b[7], '\x00');
  const std::size_t header_len = static_cast<unsigned char>(b[8]) | (static_cast<unsigned char>(b[9]) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);  // data aligned to 64 bytes
  const std::string header = b.substr(10, header_len);
  EXPECT_EQ(header.back(), '\n');
  EXPECT_NE(header.find("'descr': '<f4'"), std::string::npos) << header;
  EXPECT_NE(header.find("'fortran_order': False"), std::string::npos) << header;
  EXPECT_NE(header.find("'shape': (3, 4, 5)"), std::string::npos) << header;
  EXPECT_EQ(header.find_first_not_of(" ", header.find('}') + 1), header.size() - 1);  // spaces, then \n
  ASSERT_EQ(b.size(), 10 + header_len + 3 * 4 * 5 * 4);
  // C order, little-endian: element (c=2, h=3, w=4) is the last float of the file.
  float last;
  std::memcpy(&last, b.data() + b.size() - 4, 4);
  EXPECT_EQ(last, planes[2].at<float>(3, 4));
  float second;  // (0, 0, 1)
  std::memcpy(&second, b.data() + 10 + header_len + 4, 4);
  EXPECT_TRUE(std::isnan(second));

  pad::writeNpy(path("one.npy"), {planes[1]});
  const std::string one = fileBytes(path("one.npy"));
  EXPECT_NE(one.find("'shape': (4, 5)"), std::string::npos);
}

TEST_F(ArrayIo, NpyRoundTripOneAndThreePlanes) {
  for (int c : {1, 3}) {
    const std::vector<cv::Mat> planes = makePlanes(c, 7, 11);
    const std::string p = path("rt" + std::to_string(c) + ".npy");
    pad::writeFloatPlanes(p, planes);
    expectBitEqual(planes, pad::readFloatPlanes(p));
    expectBitEqual(planes, pad::readNpy(p));
  }
}

TEST_F(ArrayIo, NonContiguousPlanesAreWrittenRowByRow) {
  const std::vector<cv::Mat> big = makePlanes(1, 20, 30);
  const cv::Mat roi = big[0](cv::Rect(3, 4, 10, 6));
  ASSERT_FALSE(roi.isContinuous());
  pad::writeFloatPlanes(path("roi.npy"), {roi});
  pad::writeFloatPlanes(path("roi.tif"), {roi});
  expectBitEqual({roi}, pad::readFloatPlanes(path("roi.npy")));
  expectBitEqual({roi}, pad::readFloatPlanes(path("roi.tif")));
}

TEST_F(ArrayIo, TiffRoundTripOneAndThreePlanes) {
  for (int c : {1, 3}) {
    const std::vector<cv::Mat> planes = makePlanes(c, 9, 13);
    const std::string p = path("rt" + std::to_string(c) + ".tiff");
    pad::writeFloatPlanes(p, planes);
    expectBitEqual(planes, pad::readFloatPlanes(p));
    // Single plane: an ordinary float TIFF that OpenCV reads as one CV_32FC1 image.
    if (c == 1) {
      const cv::Mat back = cv::imread(p, cv::IMREAD_UNCHANGED);
      ASSERT_EQ(back.type(), CV_32FC1);
      EXPECT_EQ(back.at<float>(5, 6), planes[0].at<float>(5, 6));
    }
  }
  // The extension is case-insensitive and .tif works as .tiff.
  const std::vector<cv::Mat> planes = makePlanes(1, 3, 3);
  pad::writeFloatPlanes(path("UPPER.TIF"), planes);
  expectBitEqual(planes, pad::readFloatPlanes(path("UPPER.TIF")));
  EXPECT_EQ(pad::arrayFileFormat("a/b.c/x.NPY"), pad::ArrayFileFormat::kNpy);
}

TEST_F(ArrayIo, ColourPngIsViridisWithClampAndBlackForNaN) {
  cv::Mat a(2, 4, CV_32FC1);
  a.at<float>(0, 0) = 0.0f;     // lo
  a.at<float>(0, 1) = 2.0f;     // hi
  a.at<float>(0, 2) = -5.0f;    // clamped to lo
  a.at<float>(0, 3) = 9.0f;     // clamped to hi
  a.at<float>(1, 0) = std::numeric_limits<float>::quiet_NaN();
  a.at<float>(1, 1) = 1.0f;     // middle
  a.at<float>(1, 2) = 0.0f;
  a.at<float>(1, 3) = 0.0f;
  cv::Mat b = cv::Mat::ones(2, 4, CV_32FC1) * 2.0f;
  pad::writeColourPng(path("c.png"), {a, b}, 0.0, 2.0);
  const cv::Mat png = cv::imread(path("c.png"), cv::IMREAD_COLOR);
  ASSERT_EQ(png.type(), CV_8UC3);
  ASSERT_EQ(png.cols, 8);  // two planes side by side
  ASSERT_EQ(png.rows, 2);
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<unsigned char>(0, i) = static_cast<unsigned char>(i);
  cv::Mat viridis;
  cv::applyColorMap(ramp, viridis, cv::COLORMAP_VIRIDIS);
  const auto px = [&](int v, int u) { return png.at<cv::Vec3b>(v, u); };
  EXPECT_EQ(px(0, 0), viridis.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(px(0, 1), viridis.at<cv::Vec3b>(0, 255));
  EXPECT_EQ(px(0, 2), viridis.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(px(0, 3), viridis.at<cv::Vec3b>(0, 255));
  EXPECT_EQ(px(1, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(px(1, 1), viridis.at<cv::Vec3b>(0, 128));  // 127.5 rounds to 128
  EXPECT_EQ(px(1, 6), viridis.at<cv::Vec3b>(0, 255));  // second plane
  EXPECT_NE(viridis.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));  // NaN black is distinguishable
}

TEST_F(ArrayIo, UnknownExtensionIsAnInputErrorNamingThePath) {
  const std::vector<cv::Mat> planes = makePlanes(1, 2, 2);
  expectInputError([&] { pad::writeFloatPlanes(path("map.png"), planes); }, "map.png");
  expectInputError([&] { pad::writeFloatPlanes(path("map.txt"), planes); }, ".npy");
  expectInputError([&] { pad::writeFloatPlanes(path("noextension"), planes); }, "noextension");
  expectInputError([&] { pad::readFloatPlanes(path("dir.npy/file")); }, "dir.npy/file");
  expectInputError([&] { pad::writeColourPng(path("v.jpg"), planes, 0, 1); }, ".png");
}

TEST_F(ArrayIo, UnwritablePathIsAnInputErrorNamingThePath) {
  const std::vector<cv::Mat> planes = makePlanes(3, 2, 2);
  for (const std::string name : {"missing_dir/x.npy", "missing_dir/x.tiff", "missing_dir/x.png"}) {
    const std::string p = path(name);
    if (name.find(".png") != std::string::npos) {
      expectInputError([&] { pad::writeColourPng(p, planes, 0, 1); }, p);
    } else {
      expectInputError([&] { pad::writeFloatPlanes(p, planes); }, p);
      expectInputError([&] { pad::writeFloatPlanes(p, {planes[0]}); }, p);
    }
  }
}

TEST_F(ArrayIo, BadPlanesAndRangesAreInputErrors) {
  const std::vector<cv::Mat> planes = makePlanes(2, 3, 4);
  expectInputError([&] { pad::writeFloatPlanes(path("e.npy"), {}); }, "no planes");
  expectInputError([&] { pad::writeFloatPlanes(path("e.npy"), {planes[0], cv::Mat(3, 5, CV_32FC1)}); }, "one size");
  expectInputError([&] { pad::writeFloatPlanes(path("e.tiff"), {cv::Mat(3, 4, CV_8UC1)}); }, "CV_32FC1");
  expectInputError([&] { pad::writeFloatPlanes(path("e.npy"), {cv::Mat(3, 4, CV_32FC3)}); }, "CV_32FC1");
  expectInputError([&] { pad::writeColourPng(path("e.png"), planes, 1.0, 1.0); }, "lo < hi");
  expectInputError(
      [&] { pad::writeColourPng(path("e.png"), planes, std::numeric_limits<double>::quiet_NaN(), 1.0); },
      "finite");
}

TEST_F(ArrayIo, BadFilesAreInputErrorsOnRead) {
  expectInputError([&] { pad::readNpy(path("missing.npy")); }, "missing.npy");
  expectInputError([&] { pad::readFloatTiff(path("missing.tiff")); }, "missing.tiff");
  {
    std::ofstream(path("notnpy.npy"), std::ios::binary) << "hello world, not an array";
  }
  expectInputError([&] { pad::readNpy(path("notnpy.npy")); }, "magic");
  // Truncated data: shape says 4x5 but only 10 floats follow.
  pad::writeNpy(path("full.npy"), makePlanes(1, 4, 5));
  std::string bytes = fileBytes(path("full.npy"));
  bytes.resize(bytes.size() - 40);
  {
    std::ofstream(path("short.npy"), std::ios::binary) << bytes;
  }
  expectInputError([&] { pad::readNpy(path("short.npy")); }, "shorter");
  // A float64 array (as numpy.save writes by default) is refused with the dtype named.
  std::string f8 = fileBytes(path("full.npy"));
  const std::size_t d = f8.find("<f4");
  ASSERT_NE(d, std::string::npos);
  f8.replace(d, 3, "<f8");
  {
    std::ofstream(path("f8.npy"), std::ios::binary) << f8;
  }
  expectInputError([&] { pad::readNpy(path("f8.npy")); }, "'<f8'");
  std::string fortran = fileBytes(path("full.npy"));
  fortran.replace(fortran.find("False"), 5, "True ");
  {
    std::ofstream(path("fortran.npy"), std::ios::binary) << fortran;
  }
  expectInputError([&] { pad::readNpy(path("fortran.npy")); }, "C-order");
  // An 8-bit TIFF is not a float map.
  cv::imwrite(path("u8.tiff"), cv::Mat(3, 3, CV_8UC1, cv::Scalar(7)));
  expectInputError([&] { pad::readFloatTiff(path("u8.tiff")); }, "32-bit float");
  // Found by fuzzing: OpenCV decodes by content, so another float format under a TIFF name (here a
  // PFM map) used to pass as a depth map, and other formats' decoders ran on ".tif" inputs.
  const cv::Mat pfm(4, 5, CV_32FC1, cv::Scalar(2.5f));
  ASSERT_TRUE(cv::imwrite(path("map.pfm"), pfm));
  std::filesystem::rename(path("map.pfm"), path("map.tif"));
  ASSERT_FALSE(cv::imread(path("map.tif"), cv::IMREAD_UNCHANGED).empty()) << "OpenCV itself still reads it";
  expectInputError([&] { pad::readFloatTiff(path("map.tif")); }, "not a TIFF file");
  expectInputError([&] { pad::readFloatPlanes(path("map.tif")); }, "map.tif");
}
