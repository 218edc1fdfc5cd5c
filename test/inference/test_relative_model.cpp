// Model output kinds end to end: contracts with output.kind, mean/std normalisation and a size
// multiple (their bad-input errors), scripts/wrap_model.py, and a stand-in relative model built here
// from the shipped RGB-only model: it outputs a * (1 / depth) + b (random a > 0 and b per run),
// normalised per frame to [0, 1] like MiDaS, takes ImageNet-normalised input, and is wrapped as
// relative_inverse_depth. On a generated uniform test set, `padepth eval --align floor` brings it
// below the metric model's AbsRel on the frames that show a floor; without alignment it is useless.
#include <cmath>
#include <iostream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval_test_support.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/inference/dataset_evaluation.h"
#include "pose_aware_depth/inference/depth_predictor.h"

namespace pose_aware_depth {
namespace {

using eval_test::quote;
using eval_test::readJson;
using eval_test::runCommand;
using eval_test::runPadepth;
using eval_test::scratch;
using nlohmann::json;

const std::string kSource = PADEPTH_SOURCE_DIR;
const std::string kWrap = "/usr/bin/python3 " + quote(kSource + "/scripts/wrap_model.py");

struct RelativeFixture {
  double a = 0, b = 0;
  std::string standin_raw;   ///< the stand-in without a contract
  std::string standin;       ///< wrapped: relative_inverse_depth, ImageNet mean/std
  std::string bad_kind, bad_mean, bad_multiple, relative_cpp, negative, any_size, mean_std_probe;
  std::string two_channel, channels_last;  ///< raw networks of a wrong output shape (no contract)
  std::string log;
};

// One python run makes every module: the stand-in and small probes with hand-written contracts.
const RelativeFixture& fixture() {
  static const RelativeFixture f = [] {
    RelativeFixture r;
    std::random_device rd;
    std::mt19937_64 rng((static_cast<std::uint64_t>(rd()) << 32) ^ rd());
    r.a = 0.2 + 4.8 * std::uniform_real_distribution<double>(0, 1)(rng);
    r.b = -0.5 + 1.5 * std::uniform_real_distribution<double>(0, 1)(rng);
    const std::string d = scratch("relative");
    eval_test::fs::create_directories(d);
    r.standin_raw = d + "/standin_raw.pt";
    r.standin = d + "/standin.pt";
    r.bad_kind = d + "/bad_kind.pt";
    r.bad_mean = d + "/bad_mean.pt";
    r.bad_multiple = d + "/bad_multiple.pt";
    r.relative_cpp = d + "/relative_cpp.pt";
    r.negative = d + "/negative.pt";
    r.any_size = d + "/any_size.pt";
    r.mean_std_probe = d + "/mean_std_probe.pt";
    r.two_channel = d + "/two_channel.pt";
    r.channels_last = d + "/channels_last.pt";
    std::ostringstream py;
    py.precision(17);
    py << "import json, torch\n"
       << "F = 'pose_aware_depth_contract.json'\n"
       << "inner_extra = {F: ''}\n"
       << "inner = torch.jit.load(" << quote(kSource + "/models/default_vanilla.pt") << ", _extra_files=inner_extra)\n"
       // Decode the inner model's output with its own contract's depth range and normalisation.
       << "dr = json.loads(inner_extra[F]).get('depth', {})\n"
       << "LO, HI = float(dr.get('min_m', 1.0)), float(dr.get('max_m', 10.0))\n"
       << "LOG = dr.get('normalisation', 'linear_to_tanh_range') == 'log_to_tanh_range'\n"
       << "class StandIn(torch.nn.Module):\n"
       << "    def __init__(self, inner, a: float, b: float):\n"
       << "        super().__init__()\n"
       << "        self.inner = inner\n"
       << "        self.a = a\n"
       << "        self.b = b\n"
       << "        self.lo = LO\n"
       << "        self.hi = HI\n"
       << "        self.log = LOG\n"
       << "        self.register_buffer('mean', torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1))\n"
       << "        self.register_buffer('std', torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1))\n"
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        rgb = (x * self.std + self.mean) * 2.0 - 1.0\n"
       << "        t = self.inner(rgb) * 0.5 + 0.5\n"
       << "        if self.log:\n"
       << "            depth = self.lo * torch.pow(torch.full_like(t, self.hi / self.lo), t)\n"
       << "        else:\n"
       << "            depth = self.lo + (self.hi - self.lo) * t\n"
       << "        disp = self.a / depth + self.b\n"
       << "        lo = disp.amin(dim=[1, 2, 3], keepdim=True)\n"
       << "        hi = disp.amax(dim=[1, 2, 3], keepdim=True)\n"
       << "        return (disp - lo) / (hi - lo)\n"
       << "torch.jit.script(StandIn(inner, " << r.a << ", " << r.b << ")).save(" << quote(r.standin_raw) << ")\n"
       << "class Red(torch.nn.Module):\n"  // any size; returns the normalised red channel (+ 3)
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        return x[:, 0:1] + 3.0\n"
       << "class Neg(torch.nn.Module):\n"
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        return -torch.ones_like(x[:, 0:1])\n"
       << "base = {'format': 'pose_aware_depth.model/1', 'kind': 'depth', 'architecture': {'name': 'probe'},\n"
       << "        'input': {'width': 32, 'height': 24, 'channels': 3}, 'pose_encoding': 'none',\n"
       << "        'output': {'kind': 'relative_depth'}}\n"
       << "def save(m, path, **changes):\n"
       << "    c = json.loads(json.dumps(base))\n"
       << "    for k, v in changes.items():\n"
       << "        if k == 'input': c['input'].update(v)\n"
       << "        else: c[k] = v\n"
       << "    torch.jit.script(m).save(path, _extra_files={F: json.dumps(c)})\n"
       << "save(Red(), " << quote(r.bad_kind) << ", output={'kind': 'disparity'})\n"
       << "save(Red(), " << quote(r.bad_mean) << ", input={'mean': [0.5, 0.5], 'std': [0.2, 0.2, 0.2]})\n"
       << "save(Red(), " << quote(r.bad_multiple) << ", input={'size_multiple': 7})\n"
       << "save(Red(), " << quote(r.relative_cpp) << ", pose_encoding='cpp', input={'channels': 4})\n"
       << "save(Neg(), " << quote(r.negative) << ")\n"
       << "save(Red(), " << quote(r.any_size) << ", input={'size_multiple': 8})\n"
       << "save(Red(), " << quote(r.mean_std_probe) << ", input={'mean': [0.5, 0.4, 0.3], 'std': [0.25, 0.2, 0.1]})\n"
       << "class TwoChannels(torch.nn.Module):\n"  // N x 2 x H x W
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        return x[:, 0:2]\n"
       << "class ChannelsLast(torch.nn.Module):\n"  // N x H x W x 1
       << "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
       << "        return x[:, 0:1].permute(0, 2, 3, 1)\n"
       << "torch.jit.script(TwoChannels()).save(" << quote(r.two_channel) << ")\n"
       << "torch.jit.script(ChannelsLast()).save(" << quote(r.channels_last) << ")\n";
    const std::string script = d + "/make_relative_models.py";
    eval_test::writeText(script, py.str());
    eval_test::CommandResult res = runCommand("/usr/bin/python3 " + quote(script));
    r.log = res.output;
    if (res.exit_code != 0) throw std::runtime_error("making the relative models failed:\n" + res.output);
    res = runCommand(kWrap + " --model " + quote(r.standin_raw) + " --out " + quote(r.standin) +
                     " --output relative_inverse_depth --width 160 --height 120 --mean 0.485,0.456,0.406"
                     " --std 0.229,0.224,0.225 --name standin");
    r.log += res.output;
    if (res.exit_code != 0) throw std::runtime_error("wrap_model.py failed:\n" + res.output);
    return r;
  }();
  return f;
}

std::string loadError(const std::string& path) {
  try {
    DepthPredictor p(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelOutputKinds, BadContractsAreClearErrors) {
  const RelativeFixture& f = fixture();
  std::string e = loadError(f.bad_kind);
  EXPECT_NE(e.find("output.kind"), std::string::npos) << e;
  EXPECT_NE(e.find("relative_inverse_depth"), std::string::npos) << e;
  e = loadError(f.bad_mean);
  EXPECT_NE(e.find("3 values each"), std::string::npos) << e;
  e = loadError(f.bad_multiple);
  EXPECT_NE(e.find("does not divide by input.size_multiple 7"), std::string::npos) << e;
  e = loadError(f.relative_cpp);
  EXPECT_NE(e.find("RGB-only"), std::string::npos) << e;
}

TEST(ModelOutputKinds, MeanStdSizeMultipleAndNonPositiveOutputs) {
  const RelativeFixture& f = fixture();
  // Mean / std: the probe returns the normalised red channel + 3.
  DepthPredictor probe(f.mean_std_probe);
  EXPECT_TRUE(probe.contract().mean_std);
  const CameraIntrinsics k = CameraIntrinsics::centred(64, 48, 60.0);
  const cv::Mat rgb(48, 64, CV_8UC3, cv::Scalar(102, 0, 0));
  DepthPrediction p = probe.predict(rgb, k, nullptr);
  EXPECT_NEAR(p.model_raw.at<float>(5, 5), (102.0 / 255.0 - 0.5) / 0.25 + 3.0, 1e-5);
  EXPECT_EQ(p.output_kind, DepthOutputKind::kRelativeDepth);
  // Size multiple 8, largest 32x24: a 2:1 image runs at 32x16 (aspect kept), output back at 64x32.
  DepthPredictor any(f.any_size);
  const CameraIntrinsics wide = CameraIntrinsics::centred(64, 32, 60.0);
  p = any.predict(cv::Mat(32, 64, CV_8UC3, cv::Scalar(0, 0, 0)), wide, nullptr);
  EXPECT_EQ(p.model_raw.cols, 32);
  EXPECT_EQ(p.model_raw.rows, 16);
  EXPECT_EQ(p.depth.cols, 64);
  EXPECT_EQ(p.depth.rows, 32);
  EXPECT_EQ(p.invalid_output_pixels, 0u);
  // Non-positive relative output: NaN (never 0) and counted.
  DepthPredictor neg(f.negative);
  p = neg.predict(cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)), k, nullptr);
  EXPECT_EQ(p.invalid_output_pixels, 32u * 24u);
  EXPECT_EQ(cv::countNonZero(p.depth == p.depth), 0);
}

TEST(ModelOutputKinds, WrapModelWritesTheContractAndRefusesBadFlags) {
  const RelativeFixture& f = fixture();
  DepthPredictor s(f.standin);
  EXPECT_EQ(s.contract().output_kind, DepthOutputKind::kRelativeInverseDepth);
  EXPECT_TRUE(s.contract().mean_std);
  EXPECT_NEAR(s.contract().stddev[2], 0.225, 1e-12);
  EXPECT_EQ(s.contract().architecture, "standin");
  EXPECT_DOUBLE_EQ(s.contract().depth_min_m, 1.0);
  const std::string base = kWrap + " --model " + quote(f.standin_raw) + " --out " + quote(scratch("w.pt")) + " ";
  auto expectRefusal = [&](const std::string& args, const std::string& part) {
    const eval_test::CommandResult r = runCommand(base + args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find(part), std::string::npos) << args << "\n" << r.output;
  };
  expectRefusal("--output disparity --width 160 --height 120", "invalid choice");
  expectRefusal("--output relative_depth --width 160 --height 120 --mean 0.5,0.5 --std 1,1,1", "needs 3 values");
  expectRefusal("--output relative_depth --width 160 --height 120 --mean 0.5,0.5,0.5", "together");
  expectRefusal("--output relative_depth --width 160 --height 120 --multiple 14", "must divide by --multiple 14");
  // Flag errors are found before torch is imported; one file error needs the import.
  eval_test::writeText(scratch("not_torchscript.pt"), "text\n");
  const eval_test::CommandResult nts = runCommand(kWrap + " --model " + quote(scratch("not_torchscript.pt")) +
                                                  " --out " + quote(scratch("w.pt")) +
                                                  " --output relative_depth --width 160 --height 120");
  EXPECT_NE(nts.exit_code, 0);
  EXPECT_NE(nts.output.find("is not a TorchScript file"), std::string::npos) << nts.output;
}

/// A `static constexpr <type> <name> = <value>;` of model_contract.h, or a `NAME = value` line of
/// wrap_model.py, as a number ("1LL << 23" and "1 << 23" evaluated).
double constantIn(const std::string& text, const std::string& name) {
  const std::regex re(name + R"(\s*=\s*([0-9.e+-]+)(?:LL)?(?:\s*<<\s*([0-9]+))?)");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return std::nan("");
  const double v = std::stod(m[1].str());
  return m[2].matched ? v * std::pow(2.0, std::stod(m[2].str())) : v;
}

// Issue 32, items 6 and 14: wrap_model.py crashed with a TypeError traceback on the wrong output shapes it
// exists to refuse (N x 2 x H x W, N x H x W x 1); it accepted --width 5000, --max-depth-m 1e9 and
// --mean 1e300 --std 1e-300, which padepth then refused at load; a missing output folder was a raw
// traceback; `--std -0.2,...` was taken for a flag; wrapped_from recorded the absolute input path. Now
// each is a one-line refusal (exit 1, no traceback), the bounds are the contract loader's (checked here
// against model_contract.h), and the wrapped file is recorded by name and digest.
TEST(ModelOutputKinds, WrapModelRefusesEveryBadShapeAndBoundWithAMessage) {
  const RelativeFixture& f = fixture();
  const std::string out = scratch("wrapped_probe.pt");
  auto refusal = [&](const std::string& model, const std::string& args, const std::string& part) {
    const eval_test::CommandResult r =
        runCommand(kWrap + " --model " + quote(model) + " --out " + quote(out) + " " + args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(part), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << args << "\n" << r.output;
  };
  const std::string ok = "--output relative_depth --width 32 --height 24 ";
  refusal(f.two_channel, ok, "has shape 1 x 2 x 24 x 32, not N x 1 x H x W or N x H x W depth (2 channels");
  refusal(f.channels_last, ok, "has shape 1 x 24 x 32 x 1, not N x 1 x H x W or N x H x W depth (channels last");
  refusal(f.standin_raw, "--output relative_depth --width 5000 --height 120", "must be in 1..4096 pixels");
  refusal(f.standin_raw, ok + "--max-depth-m 1e9", "--max-depth-m <= 1000 m");
  refusal(f.standin_raw, ok + "--mean 1e300,0,0 --std 1e-300,1,1", "--mean values must lie in [-10, 10]");
  refusal(f.standin_raw, ok + "--mean 0.5,0.5,0.5 --std 1e-300,1,1", "--std values must lie in [0.0001, 10000]");
  refusal(f.standin_raw, ok + "--mean 0.5,0.5,0.5 --std -0.2,0.2,0.2", "--std values must lie in");
  {
    const eval_test::CommandResult r = runCommand(kWrap + " --model " + quote(f.standin_raw) + " --out " +
                                                  quote(scratch("no_such_folder") + "/w.pt") + " " + ok);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("does not exist; create it first"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("Traceback"), std::string::npos) << r.output;
  }
  refusal(f.standin_raw, ok.substr(0, ok.size() - 1) + " --out " + quote(f.standin_raw), "is the input --model");
  // The same bounds as the contract loader.
  const std::string header = eval_test::readText(kSource + "/include/pose_aware_depth/inference/model_contract.h");
  const std::string script = eval_test::readText(kSource + "/scripts/wrap_model.py");
  for (const auto& pair : std::vector<std::pair<std::string, std::string>>{{"kMaxInputSide", "MAX_INPUT_SIDE"},
                                                                          {"kMaxInputPixels", "MAX_INPUT_PIXELS"},
                                                                          {"kMaxLengthM", "MAX_LENGTH_M"},
                                                                          {"kMaxAbsMean", "MAX_ABS_MEAN"},
                                                                          {"kMinStd", "MIN_STD"},
                                                                          {"kMaxStd", "MAX_STD"}}) {
    const double c = constantIn(header, pair.first), py = constantIn(script, pair.second);
    EXPECT_TRUE(std::isfinite(c)) << pair.first;
    EXPECT_EQ(c, py) << pair.first << " / " << pair.second;
  }
  // wrapped_from: the file's name and digest, never its folder.
  const nlohmann::json from = DepthPredictor(f.standin).contract().document["wrapped_from"];
  EXPECT_EQ(from["name"], "standin_raw.pt") << from.dump();
  EXPECT_EQ(from["digest"].get<std::string>().rfind("sha256:", 0), 0u) << from.dump();
  EXPECT_EQ(from["digest"].get<std::string>().size(), 7u + 64u) << from.dump();
  EXPECT_EQ(from.dump().find(eval_test::fs::path(f.standin_raw).parent_path().string()), std::string::npos);
}

// The generated uniform test set of the floor tests (36 frames, 160x120) and its frame list.
struct UniformSet {
  std::string data, list;
};
const UniformSet& uniformSet() {
  static const UniformSet u = [] {
    UniformSet s;
    s.data = scratch("uniform_set");
    const eval_test::CommandResult r = runPadepth("synth --preset uniform --count 36 --seed 16 --width 160 --height 120 "
                                                  "--fx 150 --threads 1 --quiet --out " + quote(s.data));
    if (r.exit_code != 0) throw std::runtime_error(r.output);
    std::vector<std::int64_t> ids;
    const DatasetReader reader(s.data);
    for (const FrameRecord& rec : reader.records()) ids.push_back(rec.id);
    s.list = scratch("uniform_all.txt");
    writeFrameList(s.list, ids);
    return s;
  }();
  return u;
}

json evalOn(const std::string& model, const std::string& name, const std::string& extra) {
  const UniformSet& u = uniformSet();
  const std::string out = scratch(name);
  const eval_test::CommandResult e = runPadepth("eval --model " + quote(model) + " --data " + quote(u.data) +
                                                " --list " + quote(u.list) + " --json " + quote(out) +
                                                " --threads 1 --quiet --report " + quote(out + ".md") + " " + extra);
  if (e.exit_code != 0) throw std::runtime_error(e.output);
  return readJson(out);
}

// The acceptance test of the output kinds: a relative inverse-depth model made metric by the floor prior.
TEST(ModelOutputKinds, FloorAlignmentMakesTheStandInMetric) {
  const RelativeFixture& f = fixture();
  const UniformSet& u = uniformSet();
  const json metric = evalOn(kSource + "/models/default_vanilla.pt", "metric.json", "");
  const json floor = evalOn(f.standin, "floor.json", "--align floor");
  const double m = metric["metrics"]["pooled"]["abs_rel"].get<double>();
  const double a = floor["metrics"]["pooled"]["abs_rel"].get<double>();
  const double un = floor["unaligned"]["metrics"]["pooled"]["abs_rel"].get<double>();
  const double coverage = floor["metrics"]["coverage"].get<double>();
  const json lsq = evalOn(f.standin, "lsq.json", "--align lsq");
  const double l = lsq["metrics"]["pooled"]["abs_rel"].get<double>();
  std::cout << "stand-in a = " << f.a << ", b = " << f.b << ": metric model AbsRel " << m << ", stand-in floor-aligned "
            << a << " (coverage " << coverage << ", " << floor["alignment"]["frames_refused"] << " frames refused), "
            << "lsq oracle " << l << ", unaligned " << un << "\n";
  // Measured with the robot-recipe default_vanilla.pt trained on procedural and furnished rooms (0.25-10
  // m, log) on these 36 frames: metric model 0.357, stand-in floor-aligned 0.256 at coverage 0.315 (25
  // frames refused), lsq oracle 0.156 (1.64x), unaligned 0.97. (The model trained on procedural rooms
  // alone: 0.354, 0.232 at 0.387, 0.152, 1.05.) With that model the fit before the plane test and the
  // 8 % band gave 0.413 at coverage 0.58: it also "fitted" frames that show no floor (the set's pitch
  // reaches 150 deg; walls the network bends into a floor-like gradient passed the band), which the
  // plane test now refuses by design. So the error fell by 44 % and the coverage with it
  // (docs/FLOOR_ALIGNMENT.md). The per-frame [0, 1] normalisation removes a and b up to float
  // rounding; margins 0.02 (AbsRel) and 0.04 (coverage: about one frame's share) leave room for it and
  // for thread-count rounding.
  EXPECT_NEAR(a, 0.256, 0.02);
  EXPECT_NEAR(coverage, 0.315, 0.04);
  // The improvement itself: now better than the metric model it wraps, and within 1.7x the oracle.
  EXPECT_LT(a, 0.75 * m);
  EXPECT_LT(a, 1.7 * l);
  EXPECT_EQ(floor["alignment"]["mode"], "floor");
  // Without alignment the same output is useless: far worse than the metric model (measured 2.7x).
  EXPECT_GT(un, 1.5 * m);
  // Refused frames are uncovered, not scored.
  EXPECT_LT(coverage, metric["metrics"]["coverage"].get<double>() + 1e-9);
  const std::string report = eval_test::readText(scratch("floor.json.md"));
  EXPECT_NE(report.find("a deployment figure"), std::string::npos) << report;
  EXPECT_NE(report.find("model without alignment, pooled"), std::string::npos) << report;
  // The floor diagnostics against the ground truth: per frame and summed up.
  const json& dg = floor["alignment"]["diagnostics"];
  EXPECT_EQ(dg["fits"].value("ok", 0), 36 - floor["alignment"]["frames_refused"].get<int>()) << dg.dump();
  ASSERT_EQ(lsq["frames"].size(), floor["frames"].size());
  for (std::size_t i = 0; i < floor["frames"].size(); ++i) {
    const json& fr = floor["frames"][i];
    const json& d = fr["alignment"]["diagnostics"];
    ASSERT_TRUE(d.contains("floor_mask")) << d.dump();
    EXPECT_GE(d["floor_mask"]["floor_fraction"].get<double>(), 0.0);
    if (d["fit"] == "ok") {
      // The scale against the oracle's, wherever the oracle itself has one (an inverse-depth lsq fit
      // with a non-positive scale is refused).
      const json& oracle = lsq["frames"][i];
      ASSERT_EQ(oracle["id"], fr["id"]);
      if (!oracle["alignment"]["refused"].get<bool>()) EXPECT_TRUE(d.contains("log_ratio_to_lsq")) << d.dump();
      EXPECT_GT(d["support"].get<int>(), 0);
    } else {
      EXPECT_TRUE(d.contains("reason")) << d.dump();
    }
  }
  // The oracle alignment measures structure only, and says so.
  EXPECT_LT(l, un);
  EXPECT_NE(lsq["alignment"]["description"].get<std::string>().find("structure only"), std::string::npos);
  EXPECT_NE(eval_test::readText(scratch("lsq.json.md")).find("oracle alignment from the ground truth"),
            std::string::npos);
  // Issue 32, item 13: every refused frame says why, and frames without ground truth are counted apart
  // from failed fits (they were mixed, and refusals recorded only {"refused": true}).
  for (const json* run : {&floor, &lsq}) {
    std::int64_t failed = 0, without_gt = 0;
    for (const json& fr : (*run)["frames"]) {
      const json& al = fr["alignment"];
      if (!al["refused"].get<bool>()) continue;
      EXPECT_FALSE(al.value("reason", std::string()).empty()) << al.dump();
      (al.value("no_ground_truth", false) ? without_gt : failed) += 1;
    }
    EXPECT_EQ(failed, (*run)["alignment"]["frames_refused"].get<std::int64_t>());
    EXPECT_EQ(without_gt, (*run)["alignment"]["frames_without_ground_truth"].get<std::int64_t>());
    std::int64_t by_reason = 0;
    for (const auto& kv : (*run)["alignment"]["refusal_reasons"].items()) by_reason += kv.value().get<std::int64_t>();
    EXPECT_EQ(by_reason, failed);
  }
  EXPECT_GT(floor["alignment"]["frames_refused"].get<std::int64_t>(), 0);  // the steep views (see above)
  // Its unaligned copy is the floor run's: the same frames and output without alignment.
  ASSERT_TRUE(lsq.contains("unaligned"));
  EXPECT_DOUBLE_EQ(lsq["unaligned"]["metrics"]["pooled"]["abs_rel"].get<double>(), un);
  // Issue 32, item 17: a model whose output is never positive scored nothing yet eval exited 0 (with a
  // warning). Now it exits 1 saying so; the JSON is still written, with coverage 0.
  {
    const std::string out = scratch("negative.json");
    const eval_test::CommandResult e = runPadepth("eval --model " + quote(f.negative) + " --data " + quote(u.data) +
                                                  " --list " + quote(u.list) + " --json " + quote(out) +
                                                  " --threads 1 --quiet --align none");
    EXPECT_EQ(e.exit_code, 1) << e.output;
    EXPECT_NE(e.output.find("nothing was scored"), std::string::npos) << e.output;
    EXPECT_NE(e.output.find("coverage 0"), std::string::npos) << e.output;
    EXPECT_EQ(readJson(out)["metrics"]["coverage"].get<double>(), 0.0);
  }
  // A bad --align value is a usage error.
  eval_test::CommandResult r = runPadepth("eval --model " + quote(f.standin) + " --data " + quote(u.data) + " --list " +
                                          quote(u.list) + " --json " + quote(scratch("x.json")) + " --align guess");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("none, median, lsq, floor, floor_scale"), std::string::npos) << r.output;
}

// floor_scale: metric models only (a usage error naming the kinds for a relative one); on a metric
// model it never uncovers a frame and stays near the model's own figure on its own kind of data.
TEST(ModelOutputKinds, FloorScaleIsForMetricModels) {
  const RelativeFixture& f = fixture();
  const UniformSet& u = uniformSet();
  eval_test::CommandResult r = runPadepth("eval --model " + quote(f.standin) + " --data " + quote(u.data) + " --list " +
                                          quote(u.list) + " --json " + quote(scratch("fs_rel.json")) +
                                          " --align floor_scale --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("metric_depth models only"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("relative_depth, relative_inverse_depth"), std::string::npos) << r.output;
  r = runPadepth("eval --model " + quote(kSource + "/models/default_vanilla.pt") + " --data " + quote(u.data) +
                 " --list " + quote(u.list) + " --json " + quote(scratch("fs_band.json")) + " --floor-band 0.1");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("tune --align floor"), std::string::npos) << r.output;
  const json fs = evalOn(kSource + "/models/default_vanilla.pt", "fs.json", "--align floor_scale");
  const double a = fs["metrics"]["pooled"]["abs_rel"].get<double>();
  const double un = fs["unaligned"]["metrics"]["pooled"]["abs_rel"].get<double>();
  const json& verdicts = fs["alignment"]["diagnostics"]["floor_scale"];
  std::cout << "default_vanilla with floor_scale: AbsRel " << a << ", unaligned " << un << ", " << verdicts.dump() << "\n";
  EXPECT_EQ(fs["alignment"]["frames_refused"], 0);
  EXPECT_DOUBLE_EQ(fs["metrics"]["coverage"].get<double>(), fs["unaligned"]["metrics"]["coverage"].get<double>());
  int applied = verdicts.value("applied", 0), total = 0;
  for (const auto& kv : verdicts.items()) total += kv.value().get<int>();
  EXPECT_EQ(total, 36);
  // Measured on these 36 frames (the model is deterministic): AbsRel 0.3468 against 0.3566 unaligned
  // (-2.8 %), the correction applied on 3 frames (25 fits refused, 8 weak). The target: not worse than
  // unaligned by more than 2 %; margins: 0.005 on AbsRel, 2 frames.
  EXPECT_NEAR(a, 0.3468, 0.005);
  EXPECT_LE(a, 1.02 * un);
  EXPECT_NEAR(applied, 3, 2);
  // The model's own floor against the rest of its view (docs/FLOOR_ALIGNMENT.md, diagnosis point 2).
  ASSERT_TRUE(fs["alignment"]["diagnostics"].contains("median_model_log_error"));
  for (const json& fr : fs["frames"]) {
    const json& d = fr["alignment"]["diagnostics"];
    EXPECT_TRUE(d.contains("model_log_error")) << d.dump();
    if (d["floor_scale"] != "applied") {
      EXPECT_DOUBLE_EQ(fr["alignment"]["scale"].get<double>(), 1.0) << d.dump();
      EXPECT_TRUE(d.contains("floor_scale_reason")) << d.dump();
    }
  }
}

// --floor-scale-min-support sets the guard's share of the image: at 1 (the whole image) no fit is strong
// enough and every frame keeps the model's own scale; outside [0, 1], or without --align floor_scale,
// it is a usage error that names the flag.
TEST(ModelOutputKinds, FloorScaleMinSupportSetsTheGuard) {
  const UniformSet& u = uniformSet();
  const std::string model = kSource + "/models/default_vanilla.pt";
  const std::string base = "eval --model " + quote(model) + " --data " + quote(u.data) + " --list " + quote(u.list) +
                           " --threads 1 --quiet --json " + quote(scratch("fs_min.json"));
  eval_test::CommandResult r = runPadepth(base + " --align floor_scale --floor-scale-min-support 1.5");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--floor-scale-min-support 1.5 must be in [0, 1]"), std::string::npos) << r.output;
  r = runPadepth(base + " --floor-scale-min-support 0.2");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("tunes --align floor_scale"), std::string::npos) << r.output;
  const json all = evalOn(model, "fs_all.json", "--align floor_scale --floor-scale-min-support 1");
  EXPECT_DOUBLE_EQ(all["alignment"]["guard"]["min_support_fraction"].get<double>(), 1.0);
  EXPECT_EQ(all["alignment"]["diagnostics"]["floor_scale"].value("applied", 0), 0);
  EXPECT_DOUBLE_EQ(all["metrics"]["pooled"]["abs_rel"].get<double>(),
                   all["unaligned"]["metrics"]["pooled"]["abs_rel"].get<double>());
  const json zero = evalOn(model, "fs_zero.json", "--align floor_scale --floor-scale-min-support 0");
  const json def = evalOn(model, "fs_default.json", "--align floor_scale");
  EXPECT_DOUBLE_EQ(def["alignment"]["guard"]["min_support_fraction"].get<double>(), 0.08);
  // A lower minimum lets at least as many fits through.
  EXPECT_GE(zero["alignment"]["diagnostics"]["floor_scale"].value("applied", 0),
            def["alignment"]["diagnostics"]["floor_scale"].value("applied", 0));
}

}  // namespace
}  // namespace pose_aware_depth
