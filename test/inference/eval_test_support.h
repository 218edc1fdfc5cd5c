#pragma once
// Fixtures shared by test_predictor.cpp and test_eval.cpp (header-only, no Torch headers):
//  - tiny untrained TorchScript models made once per process by ONE /usr/bin/python3 run that imports
//    scripts/make_models.py (plus the broken models the load-error tests need);
//  - a tiny rendered dataset folder (core renderer + dataset_io), with test / train lists;
//  - running `padepth` and capturing its exit code and output.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "../common/scratch_dir.h"
#include "../common/shell_command.h"
#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pose_aware_depth {
namespace eval_test {

namespace fs = std::filesystem;

/// The process's scratch folder under the system temp dir, removed when the process ends unless
/// PADEPTH_KEEP_TEST_FILES is set (to look at the models, dataset, JSON, reports and figures of a failed
/// run; ../common/scratch_dir.h).
inline const std::string& scratchDir() {
  static const std::string dir = test_scratch::scratchDir("eval_test");
  return dir;
}

inline std::string scratch(const std::string& name) { return (fs::path(scratchDir()) / name).string(); }

inline void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path);
}

using test_shell::CommandResult;
using test_shell::quote;
using test_shell::readText;

/// Runs a shell command line, capturing stdout + stderr (into a numbered log in the scratch folder).
inline CommandResult runCommand(const std::string& command) {
  static int counter = 0;
  return test_shell::runCommand(command, scratch("cmd_" + std::to_string(counter++) + ".log"));
}

/// `padepth <args>` (args already quoted where needed).
inline CommandResult runPadepth(const std::string& args) { return runCommand(quote(PADEPTH_EXE) + " " + args); }

// ---- models ----------------------------------------------------------------------------------------

/// Model input size of every fixture model: 4:3, divisible by 2^2.
constexpr int kModelWidth = 32;
constexpr int kModelHeight = 24;

struct Models {
  std::string cpp, clip, none, blind, pose;  ///< valid models (make_models.py, UNet base 4, 2 poolings)
  /// Encoding cpp, no weights: predicts the CPP room's depth M = tan(CPP) (clamped to [1, 10] m) from
  /// the pose channel alone, so its output reacts strongly to the pose it is given.
  std::string room;
  /// The room model with a training record that names the fixture dataset and its TEST list as the
  /// training list (for the train/test overlap warning).
  std::string room_trained_on_test;        ///< legacy record: absolute train_list_path
  std::string room_trained_on_test_named;  ///< record: list named inside the dataset folder
  std::string room_trained_on_other_list;  ///< record: same list name, another list's digest
  std::string no_contract;     ///< TorchScript module saved without the contract extra file
  std::string inconsistent;    ///< contract says 3 channels for pose encoding cpp
  std::string wrong_shape;     ///< returns N x 2 x H x W
  std::string not_torchscript; ///< a text file
  std::string raises;          ///< works on zeros (load), raises on any other input
  std::string shape_shift;     ///< 1x1xHxW on zeros, 1x1x2x2 on any other input
  std::string huge_input;      ///< contract asks for a 100000 x 24 input
  std::string python_log;      ///< what the python run printed
};

/// Makes the models once per process (about 5 s: one interpreter start, one torch import).
inline const Models& models() {
  static const Models m = [] {
    Models r;
    const std::string dir = scratch("models");
    fs::create_directories(dir);
    r.cpp = dir + "/cpp.pt";
    r.clip = dir + "/clip.pt";
    r.none = dir + "/none.pt";
    r.blind = dir + "/blind.pt";
    r.pose = dir + "/pose.pt";
    r.room = dir + "/room.pt";
    r.room_trained_on_test = dir + "/room_trained_on_test.pt";
    r.room_trained_on_test_named = dir + "/room_trained_on_test_named.pt";
    r.room_trained_on_other_list = dir + "/room_trained_on_other_list.pt";
    r.no_contract = dir + "/no_contract.pt";
    r.inconsistent = dir + "/inconsistent.pt";
    r.wrong_shape = dir + "/wrong_shape.pt";
    r.not_torchscript = dir + "/not_torchscript.pt";
    r.raises = dir + "/raises.pt";
    r.shape_shift = dir + "/shape_shift.pt";
    r.huge_input = dir + "/huge_input.pt";
    writeText(r.not_torchscript, "this is not a TorchScript archive\n");
    std::ostringstream py;
    py << "import argparse, json, sys\n"
       << "sys.path.insert(0, " << quote(std::string(PADEPTH_SOURCE_DIR) + "/scripts") << ")\n"
       << "import torch\n"
       << "import make_models as mm\n"
       << "def make(arch, enc, out, seed):\n"
       << "    mm.build(argparse.Namespace(arch=arch, encoding=enc, width=" << kModelWidth << ", height=" << kModelHeight
       << ", base=4, poolings=2, ceiling=3.0, tau=20.0, seed=seed, out=out))\n"
       << "d = " << quote(dir) << "\n"
       << "make('unet', 'cpp', d + '/cpp.pt', 1)\n"
       << "make('unet', 'clip', d + '/clip.pt', 2)\n"
       << "make('unet', 'none', d + '/none.pt', 3)\n"
       << "make('unet', 'blind', d + '/blind.pt', 4)\n"
       << "make('posenet', 'none', d + '/pose.pt', 5)\n"
       << "class Two(torch.nn.Module):\n"
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        return torch.tanh(x[:, 0:2])\n"
       << "torch.jit.script(Two()).save(d + '/no_contract.pt')\n"
       << "good = {'format': mm.CONTRACT_FORMAT, 'kind': 'depth', 'architecture': {'name': 'two'},\n"
       << "        'input': {'width': " << kModelWidth << ", 'height': " << kModelHeight << ", 'channels': 3},\n"
       << "        'pose_encoding': 'none'}\n"
       << "torch.jit.script(Two()).save(d + '/wrong_shape.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(good)})\n"
       << "bad = dict(good, pose_encoding='cpp')\n"
       << "class Room(torch.nn.Module):\n"
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        m = torch.tan(torch.clamp(x[:, 3:4], 0.0, 1.5))\n"
       << "        return torch.clamp((m - 1.0) / 4.5 - 1.0, -1.0, 1.0)\n"
       << "room = dict(good, pose_encoding='cpp', architecture={'name': 'empty_room'})\n"
       << "room['input'] = dict(good['input'], channels=4)\n"
       << "torch.jit.script(Room()).save(d + '/room.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(room)})\n"
       << "room['training'] = {'mode': 'cpp', 'dataset': {'id': 'eval-test-fixture', 'train_list_path': "
       << quote(scratch("dataset") + "/splits/test.txt") << "}}\n"
       << "torch.jit.script(Room()).save(d + '/room_trained_on_test.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(room)})\n"
       << "room['training'] = {'mode': 'cpp', 'dataset': {'id': 'eval-test-fixture', 'train_list': 'test.txt'}}\n"
       << "torch.jit.script(Room()).save(d + '/room_trained_on_test_named.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(room)})\n"
       << "room['training']['dataset']['train_list_digest'] = 'fnv1a64:0000000000000000'\n"
       << "torch.jit.script(Room()).save(d + '/room_trained_on_other_list.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(room)})\n"
       << "torch.jit.script(Two()).save(d + '/inconsistent.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(bad)})\n"
       << "class Raises(torch.nn.Module):\n"
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        if bool(x.abs().sum() > 0):\n"
       << "            raise RuntimeError('boom: this model refuses real images')\n"
       << "        return torch.tanh(x[:, 0:1])\n"
       << "torch.jit.script(Raises()).save(d + '/raises.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(good)})\n"
       << "class Shift(torch.nn.Module):\n"
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        if bool(x.abs().sum() > 0):\n"
       << "            return torch.tanh(x[:, 0:1, 0:2, 0:2])\n"
       << "        return torch.tanh(x[:, 0:1])\n"
       << "torch.jit.script(Shift()).save(d + '/shape_shift.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(good)})\n"
       << "huge = dict(good, input=dict(good['input'], width=100000))\n"
       << "torch.jit.script(Two()).save(d + '/huge_input.pt', _extra_files={mm.CONTRACT_FILE: json.dumps(huge)})\n";
    const std::string script = dir + "/make_fixture_models.py";
    writeText(script, py.str());
    const CommandResult res = runCommand("/usr/bin/python3 " + quote(script));
    r.python_log = res.output;
    if (res.exit_code != 0) throw std::runtime_error("making the fixture models failed:\n" + res.output);
    return r;
  }();
  return m;
}

// ---- dataset ---------------------------------------------------------------------------------------

struct FixtureFrame {
  int scene_id;
  int width, height;
  double pitch_deg, roll_deg, height_m, yaw_deg;
  bool all_invalid;  ///< depth written as all invalid (a frame eval must skip)
};

struct Dataset {
  std::string dir;
  std::string test_list;   ///< splits/test.txt (scene 2)
  std::string train_list;  ///< splits/train.txt (scenes 0, 1)
  std::vector<std::int64_t> test_ids, train_ids;
  std::vector<FrameRecord> records;
};

inline Eigen::Vector3d freePosition(const Scene& scene, double height_m) {
  const Eigen::AlignedBox3d b = sceneFreeBounds(scene);
  const Eigen::Vector3d c = b.center();
  // Spiral out from the centre of the room until the point is free with 0.3 m clearance.
  for (int k = 0; k < 400; ++k) {
    const double r = 0.05 * k, a = 0.7 * k;
    const Eigen::Vector3d p(c.x() + r * std::cos(a), c.y() + r * std::sin(a), height_m);
    if (isCameraPositionFree(scene, p, 0.3)) return p;
  }
  throw std::runtime_error("no free camera position in fixture scene " + std::to_string(scene.scene_id));
}

/// Test frames: scene 2, ids 100.. (pitch 55..125 deg over several bins, two 16:9 frames that the 4:3
/// models centre-crop, one frame without any valid depth). Training frames: scenes 0 and 1, ids 0...
inline const Dataset& dataset() {
  static const Dataset d = [] {
    Dataset r;
    r.dir = scratch("dataset");
    createDatasetFolder(r.dir, true);
    const std::vector<FixtureFrame> test = {
        {2, 64, 48, 92, 0, 1.50, 0, false},    {2, 64, 48, 85, 4, 1.30, 40, false},
        {2, 64, 48, 105, -6, 1.70, 80, false}, {2, 64, 48, 72, 2, 1.10, 120, false},
        {2, 64, 48, 118, 9, 1.60, 160, false}, {2, 64, 48, 58, -3, 1.45, 200, false},
        {2, 64, 36, 95, 0, 1.55, 240, false},  {2, 64, 36, 88, -12, 1.25, 280, false},
        {2, 64, 48, 90, 0, 1.50, 320, true},
    };
    const std::vector<FixtureFrame> train = {
        {0, 64, 48, 90, 0, 1.50, 0, false},   {0, 64, 48, 80, 3, 1.30, 90, false},
        {1, 64, 48, 100, -4, 1.60, 30, false}, {1, 64, 36, 95, 2, 1.40, 150, false},
    };
    auto renderAll = [&](const std::vector<FixtureFrame>& frames, std::int64_t first_id, std::vector<std::int64_t>* ids) {
      std::int64_t id = first_id;
      for (const FixtureFrame& f : frames) {
        const Scene scene = makeScene(7, f.scene_id);
        const CameraIntrinsics k = CameraIntrinsics::centred(f.width, f.height, 0.8 * f.width);
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = worldFromCameraRotation(f.yaw_deg * M_PI / 180.0, f.pitch_deg * M_PI / 180.0,
                                             f.roll_deg * M_PI / 180.0);
        T.translation() = freePosition(scene, f.height_m);
        RenderOptions opt;
        opt.frame_id = static_cast<std::uint64_t>(id);
        RenderedFrame frame = renderFrame(scene, k, T, opt);
        if (f.all_invalid) frame.depth.setTo(std::numeric_limits<float>::quiet_NaN());
        writeFrameImages(r.dir, id, frame.rgb, frame.depth);
        r.records.push_back(makeFrameRecord(id, f.scene_id, k, T));
        ids->push_back(id);
        ++id;
      }
    };
    renderAll(test, 100, &r.test_ids);
    renderAll(train, 0, &r.train_ids);
    writeFramesCsv(r.dir + "/frames.csv", r.records);
    writeMetaJson(r.dir + "/meta.json", {{"dataset_id", "eval-test-fixture"}, {"generator", "eval_test_support.h"}});
    fs::create_directories(r.dir + "/splits");
    r.test_list = r.dir + "/splits/test.txt";
    r.train_list = r.dir + "/splits/train.txt";
    writeFrameList(r.test_list, r.test_ids, "test: scene 2");
    writeFrameList(r.train_list, r.train_ids, "train: scenes 0, 1");
    return r;
  }();
  return d;
}

inline nlohmann::json readJson(const std::string& path) { return nlohmann::json::parse(readText(path)); }

}  // namespace eval_test
}  // namespace pose_aware_depth
