#pragma once
// Shared by the sequence-bag and bag-eval unit tests: one short generated bag (and its dataset folder)
// per test run, and a helper to run padepth and capture its output.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "../../common/scratch_dir.h"
#include "pose_aware_depth/ros/sequence_bag.h"

namespace pose_aware_depth {
namespace bagtest {

namespace fs = std::filesystem;

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

inline CommandResult runCommand(const std::string& cmd) {
  CommandResult r;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string padepth() { return std::string("PATH=/usr/bin:$PATH ") + PADEPTH_EXE; }
inline std::string testModel(const std::string& name) { return std::string(PADEPTH_TEST_MODEL_DIR) + "/" + name; }

/// The process's scratch folder, removed when the process ends (../../common/scratch_dir.h).
inline const std::string& scratchDir() {
  static const std::string dir = test_scratch::scratchDir("bag_tests");
  return dir;
}

/// The bag all tests read: 3 s of the hand-held (scannet) trajectory at 15 Hz, 160x120, seed 7, with
/// the same frames as a dataset folder. Generated once per process (about a second).
struct SharedBag {
  std::string bag;
  std::string dataset;
  SequenceBagParams params;
  SequenceBagSummary summary;
};

inline const SharedBag& sharedBag() {
  static const SharedBag b = [] {
    SharedBag s;
    s.bag = scratchDir() + "/seq.bag";
    s.dataset = scratchDir() + "/seq_ds";
    s.params.preset = "scannet";
    s.params.seconds = 3.0;
    s.params.rate_hz = 15.0;
    s.params.seed = 7;
    s.params.width = 160;
    s.params.height = 120;
    s.params.threads = 2;
    s.params.dataset_dir = s.dataset;
    s.summary = writeSequenceBag(s.params, s.bag);
    return s;
  }();
  return b;
}

}  // namespace bagtest
}  // namespace pose_aware_depth
