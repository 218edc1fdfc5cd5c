// `padepth encode` end to end: runs the built binary (PADEPTH_EXE) and checks exit codes, messages and
// the files it writes.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/geometry/cpp_encoder.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;

namespace {

class CmdEncode : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("padepth_test_cmd_encode_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Runs `padepth encode <args>`; returns the exit code, stdout + stderr in *output.
  int run(const std::string& args, std::string* output) const {
    const std::string log = path("log.txt");
    const std::string cmd = std::string("'") + PADEPTH_EXE + "' encode " + args + " > '" + log + "' 2>&1";
    const int status = std::system(cmd.c_str());
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    *output = ss.str();
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
};

const std::string kCamera = "--width 320 --height 240 --fx 300 --cx 160 --cy 120 ";

}  // namespace

TEST_F(CmdEncode, WritesTheReferenceMapAsNpyAndPng) {
  std::string out;
  const int rc = run(kCamera + "--pitch-deg 60 --roll-deg 10 --cam-height-m 1.2 --out '" + path("m.npy") +
                         "' --png '" + path("m.png") + "'",
                     &out);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("inside the room"), std::string::npos) << out;
  EXPECT_NE(out.find("min "), std::string::npos) << out;
  const std::vector<cv::Mat> planes = pad::readFloatPlanes(path("m.npy"));
  ASSERT_EQ(planes.size(), 1u);
  ASSERT_EQ(planes[0].rows, 240);
  ASSERT_EQ(planes[0].cols, 320);
  // CONVENTIONS.md reference values, pose 2.
  EXPECT_NEAR(planes[0].at<float>(0, 0), 1.505350, 1e-5);
  EXPECT_NEAR(planes[0].at<float>(120, 160), 1.176005, 1e-5);
  EXPECT_NEAR(planes[0].at<float>(239, 319), 0.917760, 1e-5);
  const cv::Mat png = cv::imread(path("m.png"), cv::IMREAD_COLOR);
  EXPECT_EQ(png.cols, 320);
  EXPECT_EQ(png.rows, 240);
}

TEST_F(CmdEncode, DefaultsAreCentredPrincipalPointAndSquarePixels) {
  std::string out;
  ASSERT_EQ(run("--width 64 --height 48 --fx 50 --pitch-deg 80 --roll-deg -7 --cam-height-m 1.4 --out '" +
                    path("d.tiff") + "'",
                &out),
            0)
      << out;
  EXPECT_NE(out.find("cx 31.5 cy 23.5"), std::string::npos) << out;
  const pad::CppEncoder enc(pad::CameraIntrinsics::centred(64, 48, 50.0));
  const pad::CppMap expected = enc.encode(pad::CameraPose{80 * M_PI / 180, -7 * M_PI / 180, 1.4});
  const std::vector<cv::Mat> got = pad::readFloatPlanes(path("d.tiff"));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_LE(cv::norm(got[0], expected.planes[0], cv::NORM_INF), 1e-6);
}

TEST_F(CmdEncode, NaiveClipAndOutsideTheRoom) {
  std::string out;
  ASSERT_EQ(run(kCamera + "--pitch-deg 90 --roll-deg 0 --cam-height-m 3.5 --variant naive --out '" +
                    path("n.npy") + "' --png '" + path("n.png") + "'",
                &out),
            0)
      << out;
  EXPECT_NE(out.find("OUTSIDE"), std::string::npos) << out;
  const std::vector<cv::Mat> n = pad::readFloatPlanes(path("n.npy"));
  ASSERT_EQ(n.size(), 3u);
  EXPECT_NEAR(n[2].at<float>(0, 0), 2.0 * 3.5 / 3.0 - 1.0, 1e-6);
  EXPECT_EQ(cv::imread(path("n.png")).cols, 3 * 320);

  ASSERT_EQ(run(kCamera + "--pitch-deg 90 --roll-deg 0 --cam-height-m -0.5 --variant clip --tau 10 --out '" +
                    path("c.npy") + "'",
                &out),
            0)
      << out;
  EXPECT_NE(out.find("OUTSIDE"), std::string::npos) << out;
  EXPECT_NE(out.find("pixels set to -1"), std::string::npos) << out;
  const std::vector<cv::Mat> c = pad::readFloatPlanes(path("c.npy"));
  EXPECT_EQ(c[0].at<float>(239, 0), -1.0f);  // floor ray from below the floor
  EXPECT_GT(c[0].at<float>(0, 0), -1.0f);    // ceiling ray: distance C - h = 3.5 m
}

TEST_F(CmdEncode, BadArgumentsExitTwoNamingTheFlag) {
  const std::string pose = "--pitch-deg 90 --roll-deg 0 --cam-height-m 1.5 ";
  const std::string out_file = "--out '" + path("x.npy") + "' ";
  struct Case {
    std::string args, must_mention;
  };
  const Case cases[] = {
      {kCamera + pose, "--out"},                                        // missing required flag
      {kCamera + "--roll-deg 0 --cam-height-m 1.5 " + out_file, "--pitch-deg"},
      {kCamera + pose + out_file + "--variant cpp", "--variant"},
      {kCamera + pose + out_file + "--tau 0", "--tau"},
      {kCamera + pose + out_file + "--ceiling -3", "--ceiling"},
      {"--width 0 --height 240 --fx 300 " + pose + out_file, "--width"},
      {"--width 320 --height 24x --fx 300 " + pose + out_file, "--height"},
      {"--width 320 --height 240 --fx -300 " + pose + out_file, "--fx"},
      {"--width 320 --height 240 --fx 300 --fy nan " + pose + out_file, "--fy"},
      {kCamera + "--pitch-deg 200 --roll-deg 0 --cam-height-m 1.5 " + out_file, "--pitch-deg"},
      {kCamera + "--pitch-deg 90 --roll-deg 0 --cam-height-m inf " + out_file, "--cam-height-m"},
      {kCamera + pose + "--out '" + path("x.txt") + "'", "--out"},
      {kCamera + pose + out_file + "--png '" + path("x.jpg") + "'", "--png"},
      {kCamera + pose + out_file + "--no-such-flag 1", "--no-such-flag"},
  };
  for (const Case& c : cases) {
    std::string out;
    EXPECT_EQ(run(c.args, &out), 2) << c.args << "\n" << out;
    EXPECT_NE(out.find(c.must_mention), std::string::npos) << c.args << "\n" << out;
  }
  EXPECT_FALSE(fs::exists(path("x.npy")));
}

TEST_F(CmdEncode, UnwritableOutputExitsOneNamingThePath) {
  std::string out;
  const std::string bad = path("no_such_dir/m.npy");
  EXPECT_EQ(run(kCamera + "--pitch-deg 90 --roll-deg 0 --cam-height-m 1.5 --out '" + bad + "'", &out), 1) << out;
  EXPECT_NE(out.find(bad), std::string::npos) << out;
}

TEST_F(CmdEncode, HelpDocumentsEveryFlag) {
  std::string out;
  ASSERT_EQ(run("--help", &out), 0);
  for (const char* flag : {"--width", "--height", "--fx", "--fy", "--cx", "--cy", "--pitch-deg", "--roll-deg",
                           "--cam-height-m", "--ceiling", "--variant", "--tau", "--out", "--png"}) {
    EXPECT_NE(out.find(flag), std::string::npos) << flag;
  }
}

// A PNG that cannot be written must not leave the map written before it (outputs are complete or
// absent), nor a temporary file.
TEST_F(CmdEncode, FailedPngLeavesNoMapBehind) {
  std::string out;
  const int rc = run(kCamera + "--pitch-deg 60 --roll-deg 0 --cam-height-m 1.2 --out '" + path("ok.npy") +
                         "' --png '" + path("no_such_folder/x.png") + "'",
                     &out);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find(path("no_such_folder/x.png")), std::string::npos) << out;
  EXPECT_EQ(out.find(".partial-"), std::string::npos) << "the message must name the user's path: " << out;
  EXPECT_FALSE(fs::exists(path("ok.npy")));
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  }
}

// 10^6 x 10^6 passes the per-side limit; the pixel count is refused before anything is allocated.
TEST_F(CmdEncode, RefusesAMapTooLargeToAllocate) {
  std::string out;
  const int rc = run("--width 1000000 --height 1000000 --fx 300 --pitch-deg 60 --roll-deg 0 --cam-height-m 1.2 "
                     "--out '" + path("big.npy") + "'",
                     &out);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("1000000x1000000 pixels is more than 67108864 pixels"), std::string::npos) << out;
  EXPECT_EQ(out.find("OpenCV"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(path("big.npy")));
}
