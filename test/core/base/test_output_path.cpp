// Outputs that replace only what the package wrote (output_path.h) and staging folders that never
// outlive their run (staging_folder.h, stop_signals.h), on real files in a scratch folder.
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../../common/scratch_dir.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/output_path.h"
#include "pose_aware_depth/core/base/staging_folder.h"
#include "pose_aware_depth/core/base/stop_signals.h"
#include "pose_aware_depth/core/data/array_io.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"

namespace pad = pose_aware_depth;
namespace fs = std::filesystem;

namespace {

std::string scratch(const std::string& tag) {
  return pad::test_scratch::scratchDir("output_" + tag);
}

void writeText(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string readText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

/// The message of the OutputRefusedError that checkOutputPath throws, "" when it accepts.
std::string refusal(const pad::OutputRequest& r) {
  try {
    pad::checkOutputPath(r);
  } catch (const pad::OutputRefusedError& e) {
    return e.what();
  }
  return "";
}

/// A minimal dataset folder as the package writes it.
void makeDataset(const std::string& dir) {
  pad::createDatasetFolder(dir, /*overwrite=*/true);
  pad::writeMetaJson(dir + "/meta.json", {{"format_version", pad::kDatasetFormatVersion}, {"generator", "test"}});
  writeText(dir + "/frames.csv", "id\n");
}

/// The pid of a process that has ended (a child that exited at once).
pid_t deadPid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

}  // namespace

// A dataset folder padepth wrote is replaced only with --overwrite; the run's own input (or a folder
// holding it), a plain file, a folder with other files, and a folder without the format's meta.json
// never are. Each refusal names the flag, what is there and what to do.
TEST(OutputPath, ReplacesOnlyAnOutputOfItsOwnKind) {
  const std::string root = scratch("kinds");
  const std::string bag = root + "/victim.bag";
  writeText(bag, "#ROSBAG V2.0\nrecording");
  auto request = [&](const std::string& out) {
    pad::OutputRequest r = pad::datasetFolderOutput("--out", out);
    r.overwrite_flag = true;
    r.overwrite = true;
    r.inputs = {{"--bag", bag}};
    return r;
  };
  // The input itself, and the folder that holds it.
  std::string e = refusal(request(bag));
  EXPECT_NE(e.find("--out '" + bag + "' is this run's input --bag"), std::string::npos) << e;
  e = refusal(request(root));
  EXPECT_NE(e.find("holds this run's input --bag"), std::string::npos) << e;
  // A plain file where the folder goes.
  const std::string thesis = root + "/thesis.txt";
  writeText(thesis, "four years");
  e = refusal(request(thesis));
  EXPECT_NE(e.find("is a file of 10 bytes, not a dataset folder"), std::string::npos) << e;
  // A folder with other content, and a dataset folder with an extra file.
  const std::string notes = root + "/notes";
  fs::create_directories(notes);
  writeText(notes + "/thesis.txt", "four years");
  e = refusal(request(notes));
  EXPECT_NE(e.find("a folder holding thesis.txt, without a dataset's meta.json, which padepth did not write"),
            std::string::npos) << e;
  EXPECT_NE(e.find("--overwrite replaces only a dataset folder written by padepth"), std::string::npos) << e;
  const std::string ds = root + "/ds";
  makeDataset(ds);
  EXPECT_EQ(refusal(request(ds)), "");
  writeText(ds + "/thesis.txt", "four years");
  e = refusal(request(ds));
  EXPECT_NE(e.find("a dataset folder that also holds other files (thesis.txt)"), std::string::npos) << e;
  // A verb that writes into the folder (synth) keeps other files, so it accepts them.
  pad::OutputRequest into = pad::datasetFolderOutput("--out", ds, /*replaced_whole=*/false);
  into.overwrite_flag = into.overwrite = true;
  EXPECT_EQ(refusal(into), "");
  fs::remove(ds + "/thesis.txt");
  // A meta.json of another format.
  pad::writeMetaJson(ds + "/meta.json", {{"format_version", 99}});
  e = refusal(request(ds));
  EXPECT_NE(e.find("meta.json is not of the dataset format"), std::string::npos) << e;
  makeDataset(ds);
  // Without --overwrite an existing dataset is refused, with the flag to give.
  pad::OutputRequest no_flag = request(ds);
  no_flag.overwrite = false;
  e = refusal(no_flag);
  EXPECT_NE(e.find("exists already (a dataset folder written by padepth)"), std::string::npos) << e;
  EXPECT_NE(e.find("pass --overwrite to replace it"), std::string::npos) << e;
  // Nothing was touched by any of it.
  EXPECT_EQ(readText(bag), "#ROSBAG V2.0\nrecording");
  EXPECT_EQ(readText(thesis), "four years");
  EXPECT_EQ(readText(notes + "/thesis.txt"), "four years");
  // Refusals are OutputRefusedError, an InputError the tools map to exit 2.
  EXPECT_THROW(pad::checkOutputPath(request(bag)), pad::InputError);
  fs::remove_all(root);
}

// "out/" is "out": the trailing slash is dropped (the staging folder is then "<parent>/.out.partial-<pid>",
// not a nameless one inside it), and an empty folder counts as absent.
TEST(OutputPath, TrailingSlashNamesTheSameFolderAndEmptyFoldersAreFree) {
  const std::string root = scratch("slash");
  EXPECT_EQ(pad::withoutTrailingSlash(root + "/out/"), root + "/out");
  EXPECT_EQ(pad::withoutTrailingSlash(root + "/out//"), root + "/out");
  EXPECT_EQ(pad::withoutTrailingSlash("/"), "/");
  pad::OutputRequest r = pad::datasetFolderOutput("--out", root + "/out/");
  r.overwrite_flag = true;
  EXPECT_EQ(pad::checkOutputPath(r), root + "/out");
  fs::create_directories(root + "/out");
  EXPECT_EQ(pad::checkOutputPath(r), root + "/out");  // empty: as if absent, without --overwrite
  {
    pad::StagingFolder s(root + "/out/");
    EXPECT_EQ(fs::path(s.path()).parent_path(), fs::path(root));
    EXPECT_EQ(fs::path(s.path()).filename().string(), ".out.partial-" + std::to_string(::getpid()));
    makeDataset(s.path());
    s.publish();
  }
  EXPECT_EQ(pad::foreignToDatasetFolder(root + "/out"), "");  // the marker does not stay behind
  EXPECT_EQ(pad::unexpectedEntries(root, {"out/"}), std::vector<std::string>{});
  fs::remove_all(root);
}

// File outputs: a figure replaces a figure, a pose CSV a pose CSV; a document never, nor a folder.
TEST(OutputPath, FileOutputsReplaceOnlyFilesOfTheirFormat) {
  const std::string root = scratch("files");
  const std::string doc = root + "/paper.png";
  writeText(doc, "%PDF-1.5 not a png");
  std::string e = refusal(pad::arrayFileOutput("--plot", doc));
  EXPECT_NE(e.find("not a PNG image"), std::string::npos) << e;
  const std::string png = root + "/plot.png";
  pad::writeColourPng(png, {cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5))}, 0.0, 1.0);
  EXPECT_EQ(refusal(pad::arrayFileOutput("--plot", png)), "");
  const std::string npy = root + "/map.npy";
  pad::writeFloatPlanes(npy, {cv::Mat(4, 4, CV_32FC1, cv::Scalar(0.5))});
  EXPECT_EQ(refusal(pad::arrayFileOutput("--out", npy)), "");
  e = refusal(pad::arrayFileOutput("--out", root));
  EXPECT_NE(e.find("is a folder"), std::string::npos) << e;
  const std::string csv = root + "/pool.csv";
  pad::writePosePoolCsv(csv, {}, {});
  EXPECT_EQ(refusal(pad::posePoolCsvOutput("--out", csv)), "");
  pad::OutputRequest same = pad::posePoolCsvOutput("--out", csv);
  same.inputs = {{"--pool", csv}};
  e = refusal(same);
  EXPECT_NE(e.find("is this run's input --pool"), std::string::npos) << e;
  e = refusal(pad::posePoolCsvOutput("--out", doc));
  EXPECT_NE(e.find("not a pose CSV"), std::string::npos) << e;
  EXPECT_EQ(readText(doc), "%PDF-1.5 not a png");
  fs::remove_all(root);
}

// A staging folder goes when its run fails (the guard) or is stopped (SIGTERM becomes StopRequested
// between frames); one of a process that has ended is removed by the next run for the same output,
// one of a live process is left alone.
TEST(StagingFolder, RemovedOnFailureOnStopAndWhenStale) {
  const std::string root = scratch("staging");
  const std::string out = root + "/ds";
  try {
    pad::StagingFolder s(out);
    ASSERT_TRUE(fs::is_directory(s.path()));
    throw pad::InputError("a frame failed");
  } catch (const pad::InputError&) {
  }
  EXPECT_EQ(pad::unexpectedEntries(root, {}), std::vector<std::string>{});

  pad::catchStopSignals();
  std::string staged;
  int stopped_by = 0;
  try {
    pad::StagingFolder s(out);
    staged = s.path();
    std::raise(SIGTERM);  // recorded, not fatal: the loop sees it at its next check
    for (int frame = 0; frame < 3; ++frame) pad::throwIfStopRequested();
  } catch (const pad::StopRequested& e) {
    stopped_by = e.signal();
  }
  pad::releaseStopSignals();
  EXPECT_EQ(stopped_by, SIGTERM);
  EXPECT_FALSE(fs::exists(staged));

  // Left behind by processes that were killed outright: a staging folder, a staged file, an aside folder.
  const pid_t dead = deadPid();
  const std::string d = std::to_string(dead);
  fs::create_directories(root + "/.ds.partial-" + d + "/rgb");
  writeText(root + "/.ds.partial-" + d + "/.padepth-staging", d + " 123\n");
  writeText(root + "/.ds.partial-" + d + "-0.json", "{");
  fs::create_directories(root + "/.ds.old-" + d);
  writeText(root + "/.ds.old-" + d + "/meta.json", "{}");
  // A live process's (this one's parent: alive) and another output's are kept.
  const std::string live = root + "/.ds.partial-" + std::to_string(::getppid());
  fs::create_directories(live);
  fs::create_directories(root + "/.other.partial-" + d);
  EXPECT_EQ(pad::removeStaleStaging(out), 3u);
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(root + "/.other.partial-" + d));
  // The aside folder was the earlier output of a run killed between moving it aside and putting the new
  // one in place, and nothing is at --out: it is put back, not removed (it is the only copy).
  EXPECT_TRUE(fs::exists(out + "/meta.json"));
  EXPECT_EQ(pad::unexpectedEntries(root, {}),
            (std::vector<std::string>{".ds.partial-" + std::to_string(::getppid()) + "/", ".other.partial-" + d + "/",
                                      "ds/"}));
  // With an output in place, a stale aside folder is an old copy and goes.
  fs::create_directories(root + "/.ds.old-" + d);
  EXPECT_EQ(pad::removeStaleStaging(out), 1u);
  EXPECT_FALSE(fs::exists(root + "/.ds.old-" + d));
  EXPECT_TRUE(fs::exists(out + "/meta.json"));
  // The next staging folder for the output sweeps too.
  fs::create_directories(root + "/.ds.partial-" + d);
  { pad::StagingFolder s(out); }
  EXPECT_FALSE(fs::exists(root + "/.ds.partial-" + d));
  fs::remove_all(root);
}
