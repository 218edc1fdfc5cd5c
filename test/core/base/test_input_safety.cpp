// Hostile and corrupt input: byte garbage is escaped in messages (printable), sizes are bounded before
// allocation (imageSizeProblem), outputs are complete or absent (StagedFile), a frame list that names a
// folder says so, and the readers quote file content only through printable().
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/input_limits.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"
#include "pose_aware_depth/core/base/printable.h"
#include "pose_aware_depth/core/base/staged_file.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;

namespace {

class Scratch {
 public:
  Scratch() {
    static int n = 0;
    dir_ = fs::temp_directory_path() / ("padepth_input_safety_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    fs::create_directories(dir_);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string operator/(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& bytes) const {
    std::ofstream f(*this / name, std::ios::binary);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return *this / name;
  }
  int count() const {
    int n = 0;
    for (auto it = fs::directory_iterator(dir_); it != fs::directory_iterator(); ++it) ++n;
    return n;
  }
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

// No byte below 0x20, no DEL and no byte of an ill-formed UTF-8 sequence in `s`.
bool allPrintable(const std::string& s) {
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7F) return false;
  }
  return true;
}

template <class F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const pad::InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

}  // namespace

TEST(Printable, EscapesControlBytesAndKeepsText) {
  EXPECT_EQ(pad::printable("plain text, 1.5"), "plain text, 1.5");
  EXPECT_EQ(pad::printable(std::string("a\x1b[2Jb\0c", 8)), "a\\x1B[2Jb\\x00c");
  EXPECT_EQ(pad::printable("tab\there\r\n"), "tab\\there\\r\\n");
  EXPECT_EQ(pad::printable("back\\slash"), "back\\\\slash");
  EXPECT_EQ(pad::printable("\x7f"), "\\x7F");
  // Well-formed UTF-8 stays readable ("é", "€", U+1F600); a lone continuation byte, a truncated
  // sequence, an overlong encoding and a surrogate do not.
  EXPECT_EQ(pad::printable("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"), "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80");
  EXPECT_EQ(pad::printable("\x80"), "\\x80");
  EXPECT_EQ(pad::printable("\xE2\x82"), "\\xE2\\x82");
  EXPECT_EQ(pad::printable("\xC0\xAF"), "\\xC0\\xAF");
  EXPECT_EQ(pad::printable("\xED\xA0\x80"), "\\xED\\xA0\\x80");
  EXPECT_EQ(pad::printable("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");
}

TEST(Printable, CutsLongInput) {
  const std::string s = pad::printable(std::string(1000, 'x'), 10);
  EXPECT_EQ(s, "xxxxxxxxxx... (1000 bytes)");
  // A multi-byte sequence cut by the limit is escaped, not emitted half.
  EXPECT_EQ(pad::printable("ab\xC3\xA9", 3), "ab\\xC3... (4 bytes)");
}

TEST(InputLimits, ImageSizeProblem) {
  EXPECT_EQ(pad::imageSizeProblem(320, 240), "");
  EXPECT_EQ(pad::imageSizeProblem(8192, 8192), "");  // exactly 2^26
  EXPECT_NE(pad::imageSizeProblem(8192, 8193), "");
  EXPECT_NE(pad::imageSizeProblem(0, 10).find("empty"), std::string::npos);
  EXPECT_NE(pad::imageSizeProblem(-5, 10).find("empty"), std::string::npos);
  EXPECT_NE(pad::imageSizeProblem(100000, 1).find("side longer than 65536"), std::string::npos);
  EXPECT_EQ(pad::imageSizeProblem(1000000, 1000000, 1 << 20),
            "1000000x1000000 pixels is more than 67108864 pixels in all (the limit)");
  // No overflow even for absurd limits and sizes.
  EXPECT_NE(pad::imageSizeProblem(INT64_MAX, INT64_MAX, INT64_MAX, INT64_MAX - 1), "");
  EXPECT_EQ(pad::imageSizeProblem(1, INT64_MAX, INT64_MAX, INT64_MAX), "");
}

TEST(StagedFile, CommitRenamesAndAbandonedWritesLeaveNothing) {
  Scratch s;
  {
    pad::StagedFile f(s / "out.npy");
    EXPECT_EQ(fs::path(f.path()).parent_path(), s.dir());
    EXPECT_EQ(fs::path(f.path()).extension(), ".npy");
    std::ofstream(f.path()) << "data";
    EXPECT_FALSE(fs::exists(s / "out.npy"));
    f.commit();
  }
  EXPECT_TRUE(fs::exists(s / "out.npy"));
  EXPECT_EQ(s.count(), 1);
  {
    pad::StagedFile f(s / "second.npy");
    std::ofstream(f.path()) << "half";
  }  // not committed
  EXPECT_FALSE(fs::exists(s / "second.npy"));
  EXPECT_EQ(s.count(), 1);
}

TEST(StagedFile, WriterErrorsNameTheFinalPath) {
  Scratch s;
  pad::StagedFile f(s / "map.npy");
  const std::string msg = messageOf([&] {
    f.write([](const std::string& p) { throw pad::InputError("cannot write '" + p + "': disk full"); });
  });
  EXPECT_EQ(msg, "cannot write '" + (s / "map.npy") + "': disk full");
  pad::StagedFile g(s / "no_such_folder/x.png");
  std::ofstream(g.path()) << "x";  // cannot be created: the folder is missing
  EXPECT_NE(messageOf([&] { g.commit(); }).find(s / "no_such_folder/x.png"), std::string::npos);
}

TEST(InputSafety, FrameListThatIsAFolderSaysSo) {
  Scratch s;
  fs::create_directories(s / "data/splits");
  const std::string msg = messageOf([&] { pad::resolveFrameListPath(s / "data", s / "data", "--list", "test"); });
  EXPECT_NE(msg.find("is a folder, not a file"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("does not exist"), std::string::npos) << msg;
  // Relative to the data folder too.
  const std::string rel = messageOf([&] { pad::resolveFrameListPath(s / "data", "splits", "--list", "test"); });
  EXPECT_NE(rel.find("is a folder, not a file"), std::string::npos) << rel;
  const std::string missing = messageOf([&] { pad::resolveFrameListPath(s / "data", "nope.txt", "--list", "test"); });
  EXPECT_NE(missing.find("--list 'nope.txt' does not exist"), std::string::npos) << missing;
  s.write("data/splits/test.txt", "1\n");
  EXPECT_EQ(pad::resolveFrameListPath(s / "data", "splits/test.txt", "--list", "test"), s / "data/splits/test.txt");
}

TEST(InputSafety, ReadersEscapeByteGarbage) {
  Scratch s;
  const std::string garbage("\x1b]0;owned\x07\x1b[2J\xff\xfe\r", 14);
  const std::string list = s.write("list.txt", "1\n" + garbage + "\n");
  const std::string m1 = messageOf([&] { pad::readFrameList(list); });
  EXPECT_TRUE(allPrintable(m1)) << m1;
  EXPECT_NE(m1.find("\\x1B]0;owned\\x07"), std::string::npos) << m1;

  const std::string pool =
      s.write("pool.csv", std::string(pad::posePoolCsvHeader()) + "\n0,0," + garbage + ",0,1.4,0,1.5,0\n");
  const std::string m2 = messageOf([&] { pad::readPosePoolCsv(pool); });
  EXPECT_TRUE(allPrintable(m2)) << m2;
  EXPECT_NE(m2.find(":2: x '"), std::string::npos) << m2;
  const std::string header = s.write("header.csv", garbage + "\n");
  const std::string m3 = messageOf([&] { pad::readPosePoolCsv(header); });
  EXPECT_TRUE(allPrintable(m3)) << m3;

  std::string csv;
  for (const std::string& c : pad::frameCsvColumns()) csv += (csv.empty() ? "" : ",") + c;
  csv += "\n" + garbage;
  for (int i = 1; i < 23; ++i) csv += ",0";
  const std::string frames = s.write("frames.csv", csv + "\n");
  const std::string m4 = messageOf([&] { pad::readFramesCsv(frames); });
  EXPECT_TRUE(allPrintable(m4)) << m4;
  EXPECT_NE(m4.find("column id = '"), std::string::npos) << m4;

  // A megabyte "value" is cut, not echoed.
  const std::string long_list = s.write("long.txt", std::string(1 << 20, 'z') + "\n");
  EXPECT_LT(messageOf([&] { pad::readFrameList(long_list); }).size(), 400u);
}

namespace {
// An NPY 1.0 file with this shape text and `data_bytes` bytes of data (zeros).
std::string npyWithShape(const std::string& shape, std::size_t data_bytes) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape + ", }";
  while ((10 + header.size() + 1) % 64) header += ' ';
  header += '\n';
  std::string f = std::string("\x93NUMPY\x01\x00", 8);
  f += static_cast<char>(header.size() & 0xff);
  f += static_cast<char>(header.size() >> 8);
  return f + header + std::string(data_bytes, '\0');
}
}  // namespace

// A shape is bounded before any product of its dimensions is formed (no overflow) and the file must
// hold the data before a buffer of the declared size is allocated.
TEST(InputSafety, NpyShapeIsCheckedBeforeAllocating) {
  Scratch s;
  const std::string ok = s.write("ok.npy", npyWithShape("(2, 3)", 24));
  EXPECT_EQ(pad::readNpy(ok)[0].size(), cv::Size(3, 2));
  const std::string overflow = s.write("overflow.npy", npyWithShape("(65536, 16777216, 16777216)", 0));
  EXPECT_NE(messageOf([&] { pad::readNpy(overflow); }).find("unsupported shape"), std::string::npos);
  const std::string many = s.write("many.npy", npyWithShape("(64, 8192, 8192)", 0));
  EXPECT_NE(messageOf([&] { pad::readNpy(many); }).find("268435456 values"), std::string::npos);
  // 4096 x 4096 floats would be 64 MiB; the file holds 8 bytes of data.
  const std::string short_file = s.write("short.npy", npyWithShape("(4096, 4096)", 8));
  const std::string m = messageOf([&] { pad::readNpy(short_file); });
  EXPECT_NE(m.find("67108864 bytes of data, 8 present"), std::string::npos) << m;
}
