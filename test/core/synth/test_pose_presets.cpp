// Pose presets, pool generation, pose pool CSV I/O and the `padepth poses` / `padepth subset`
// verbs.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../../common/scratch_dir.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/synth/pose_pool_io.h"
#include "pose_aware_depth/core/synth/pose_presets.h"
#include "pose_aware_depth/core/synth/scene.h"

namespace pad = pose_aware_depth;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kRows = 20000;

struct Stats {
  double mean = 0.0, sd = 0.0, min = INFINITY, max = -INFINITY;
};
template <typename F>
Stats stats(const std::vector<pad::PoseSample>& rows, F value) {
  Stats s;
  double sum = 0.0, sum2 = 0.0;
  for (const auto& r : rows) {
    const double v = value(r);
    sum += v;
    sum2 += v * v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.mean = sum / rows.size();
  s.sd = std::sqrt(sum2 / rows.size() - s.mean * s.mean);
  return s;
}
template <typename F>
double fraction(const std::vector<pad::PoseSample>& rows, F pred) {
  size_t n = 0;
  for (const auto& r : rows) n += pred(r) ? 1 : 0;
  return static_cast<double>(n) / rows.size();
}

// One pool per preset, shared by the tests below (generation + scene rebuilding is the slow part).
const std::vector<pad::PoseSample>& pool(const std::string& preset) {
  static std::map<std::string, std::vector<pad::PoseSample>> cache;
  auto it = cache.find(preset);
  if (it == cache.end()) {
    it = cache.emplace(preset, pad::generatePosePool(pad::posePreset(preset), kRows, 7, {}, 2)).first;
  }
  return it->second;
}

// Every position is free with the preset's clearance and below the ceiling minus the margin.
void expectAllFree(const std::string& preset_name) {
  const pad::PosePreset preset = pad::posePreset(preset_name);
  const auto& rows = pool(preset_name);
  std::unique_ptr<pad::Scene> scene;
  int bad = 0;
  for (const auto& r : rows) {
    if (!scene || scene->scene_id != r.scene_id) {
      scene.reset(new pad::Scene(pad::makeScene(7, r.scene_id, {})));
    }
    const double ceiling = pad::sceneCeilingHeight(*scene);
    if (!pad::isCameraPositionFree(*scene, r.position, preset.clearance_m)) ++bad;
    if (r.position.z() > ceiling - preset.ceiling_margin_m + 1e-12) ++bad;
    if (r.position.z() < preset.clearance_m - 1e-12) ++bad;
  }
  EXPECT_EQ(bad, 0) << preset_name;
}

std::string tempPath(const std::string& name) {
  static const std::string dir = pad::test_scratch::scratchDir("poses");
  return dir + "/" + name;
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// Runs padepth with the given arguments; returns the exit code, output into *out.
int runPadepth(const std::string& args, std::string* out = nullptr) {
  const std::string log = tempPath("cli.log");
  const std::string cmd = std::string(PADEPTH_EXE) + " " + args + " > " + log + " 2>&1";
  const int rc = std::system(cmd.c_str());
  if (out) {
    std::ifstream f(log);
    std::stringstream s;
    s << f.rdbuf();
    *out = s.str();
  }
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Preset statistics. Bounds are the stated ranges; the measured values (seed 7, 20000 rows)
// are in the comments.
// ---------------------------------------------------------------------------------------------------
TEST(PosePresets, InteriorNetStatistics) {
  const auto& rows = pool("interiornet");
  ASSERT_EQ(rows.size(), static_cast<size_t>(kRows));
  // Few below 45 or above 120 deg: measured 2.2 %; bound 5 %. But a real tail exists (> 1 %).
  const double tail = fraction(rows, [](const pad::PoseSample& r) { return r.pitch < 45 * kDeg || r.pitch > 120 * kDeg; });
  EXPECT_LT(tail, 0.05);
  EXPECT_GT(tail, 0.01);
  // Concentrated near horizontal: measured 58.9 % in [85, 100] deg (expected 58.8 %), 80.6 % in
  // [80, 105] deg.
  EXPECT_GT(fraction(rows, [](const pad::PoseSample& r) { return r.pitch >= 85 * kDeg && r.pitch <= 100 * kDeg; }), 0.5);
  EXPECT_GT(fraction(rows, [](const pad::PoseSample& r) { return r.pitch >= 80 * kDeg && r.pitch <= 105 * kDeg; }), 0.75);
  const Stats pitch = stats(rows, [](const pad::PoseSample& r) { return r.pitch / kDeg; });
  EXPECT_NEAR(pitch.mean, 92.0, 1.5);  // measured 91.6
  const Stats roll = stats(rows, [](const pad::PoseSample& r) { return r.roll / kDeg; });
  EXPECT_NEAR(roll.mean, 0.0, 0.1);    // measured 0.00
  EXPECT_GT(roll.sd, 1.0);             // measured 1.50
  EXPECT_LT(roll.sd, 2.0);
  const Stats h = stats(rows, [](const pad::PoseSample& r) { return r.position.z(); });
  EXPECT_GE(h.min, 0.5);
  EXPECT_LE(h.max, 2.2);
  EXPECT_LT(h.min, 0.55);  // spread over the whole range
  EXPECT_GT(h.max, 2.15);
  EXPECT_NEAR(h.mean, 1.35, 0.05);  // measured 1.35
}

TEST(PosePresets, ScanNetStatistics) {
  const auto& rows = pool("scannet");
  // Mostly looking down, 50 to 100 deg: measured 94.6 %; bound 90 %.
  EXPECT_GT(fraction(rows, [](const pad::PoseSample& r) { return r.pitch >= 50 * kDeg && r.pitch <= 100 * kDeg; }), 0.9);
  const Stats pitch = stats(rows, [](const pad::PoseSample& r) { return r.pitch / kDeg; });
  EXPECT_LT(pitch.mean, 85.0);  // measured 74.9: below horizontal on average
  EXPECT_GT(pitch.mean, 65.0);
  // Roll spread about +-10 deg: sd measured 5.0, |roll| <= 10 deg measured 95 %.
  const Stats roll = stats(rows, [](const pad::PoseSample& r) { return r.roll / kDeg; });
  EXPECT_GT(roll.sd, 4.0);
  EXPECT_LT(roll.sd, 6.5);
  EXPECT_GT(fraction(rows, [](const pad::PoseSample& r) { return std::fabs(r.roll) <= 10 * kDeg; }), 0.9);
  const Stats h = stats(rows, [](const pad::PoseSample& r) { return r.position.z(); });
  EXPECT_GE(h.min, 1.0);
  EXPECT_LE(h.max, 1.8);
}

TEST(PosePresets, UniformIsFlat) {
  const auto& rows = pool("uniform");
  // Per-bin counts against the flat expectation: 12 pitch bins in [30, 150) deg expect 1667 rows
  // each (Poisson sd 41, 2.5 %); bound 10 %. Measured worst bin 3.0 % (pitch), 6.2 % (roll).
  auto flat = [&](double lo, double hi, int bins, auto value, double tol) {
    std::vector<int> count(bins, 0);
    int outside = 0;
    for (const auto& r : rows) {
      const double v = value(r);
      const int b = static_cast<int>(std::floor((v - lo) / (hi - lo) * bins));
      if (b < 0 || b >= bins) ++outside;
      else ++count[b];
    }
    double mean = 0.0;
    for (int c : count) mean += c;
    mean /= bins;
    for (int b = 0; b < bins; ++b) EXPECT_NEAR(count[b] / mean, 1.0, tol) << "bin " << b;
    return outside;
  };
  EXPECT_EQ(flat(30 * kDeg, 150 * kDeg, 12, [](const pad::PoseSample& r) { return r.pitch; }, 0.1), 0);
  EXPECT_EQ(flat(-30 * kDeg, 30 * kDeg, 12, [](const pad::PoseSample& r) { return r.roll; }, 0.1), 0);
  // Heights: [0.3, 2.15) m is below every room's ceiling minus the margin (ceilings >= 2.4 m);
  // rooms with a ceiling under 2.65 m cut the range short, so the top bins above 2.15 m hold fewer
  // rows and are left out. 0.1 m bins expect ~1100 rows (sd 3 %); bound 12 %, measured worst 6.1 %.
  int above = 0;
  for (const auto& r : rows) above += r.position.z() >= 2.1 ? 1 : 0;
  const int outside = flat(0.3, 2.1, 18, [](const pad::PoseSample& r) { return r.position.z(); }, 0.12);
  EXPECT_EQ(outside, above);  // nothing below 0.3 m
  const Stats h = stats(rows, [](const pad::PoseSample& r) { return r.position.z(); });
  EXPECT_GE(h.min, 0.3);
  EXPECT_LE(h.max, 2.4);
  const Stats yaw = stats(rows, [](const pad::PoseSample& r) { return r.yaw; });
  EXPECT_NEAR(yaw.mean, 0.0, 0.05);  // uniform on [-pi, pi): sd of the mean 0.013
  EXPECT_NEAR(yaw.sd, M_PI / std::sqrt(3.0), 0.03);
}

TEST(PosePresets, EveryPositionIsFree) {
  for (const std::string& name : pad::posePresetNames()) expectAllFree(name);
}

TEST(PosePresets, SceneAssignmentAndIds) {
  const auto& rows = pool("interiornet");
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].id, static_cast<std::int64_t>(i));
    ASSERT_EQ(rows[i].scene_id, static_cast<int>(i / 30));
  }
  pad::PosePreset p = pad::posePreset("scannet");
  p.frames_per_scene = 7;
  const auto small = pad::generatePosePool(p, 50, 3, {}, 1);
  EXPECT_EQ(small.back().scene_id, 49 / 7);
}

TEST(PosePresets, DeterministicPerSeedAndThreadCount) {
  const pad::PosePreset p = pad::posePreset("interiornet");
  const auto a = pad::generatePosePool(p, 900, 11, {}, 1);
  const auto b = pad::generatePosePool(p, 900, 11, {}, 3);
  const auto c = pad::generatePosePool(p, 900, 12, {}, 2);
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position, b[i].position);  // bit-identical
    EXPECT_EQ(a[i].yaw, b[i].yaw);
    EXPECT_EQ(a[i].pitch, b[i].pitch);
    EXPECT_EQ(a[i].roll, b[i].roll);
    EXPECT_EQ(a[i].scene_id, b[i].scene_id);
    differ += a[i].pitch != c[i].pitch ? 1 : 0;
  }
  EXPECT_EQ(differ, 900);
  // A prefix of a longer pool is the shorter pool (rows are keyed by index).
  const auto longer = pad::generatePosePool(p, 1000, 11, {}, 2);
  EXPECT_EQ(longer[899].position, a[899].position);
}

TEST(PosePresets, OverridesAndValidation) {
  EXPECT_THROW(pad::posePreset("bogus"), pad::InputError);
  auto bad = [](auto edit) {
    pad::PosePreset p = pad::posePreset("interiornet");
    edit(p);
    EXPECT_THROW(pad::validatePosePreset(p), pad::InputError);
  };
  bad([](pad::PosePreset& p) { p.pitch.sd = 0.0; });
  bad([](pad::PosePreset& p) { p.pitch.min = 2.0; p.pitch.max = 1.0; });
  bad([](pad::PosePreset& p) { p.pitch.max = 4.0; });
  bad([](pad::PosePreset& p) { p.roll.tail_weight = 1.5; });
  bad([](pad::PosePreset& p) { p.roll.tail_weight = 0.2; p.roll.tail_sd = -1.0; });
  bad([](pad::PosePreset& p) { p.height.mean = NAN; });
  bad([](pad::PosePreset& p) { p.clearance_m = -0.1; });
  bad([](pad::PosePreset& p) { p.frames_per_scene = 0; });
  bad([](pad::PosePreset& p) { p.height.max = 0.2; });  // below the clearance
  EXPECT_THROW(pad::parseDistributionKind("gauss"), pad::InputError);
  EXPECT_THROW(pad::generatePosePool(pad::posePreset("uniform"), -1, 0), pad::InputError);

  // The parameter table reaches every field with the right unit.
  pad::PosePreset p = pad::posePreset("scannet");
  for (const auto& param : pad::presetParameters()) {
    if (param.flag == "pitch-mean-deg") param.ref(p) = 60.0 * param.to_si;
    if (param.flag == "height-max-m") param.ref(p) = 1.5 * param.to_si;
    if (param.flag == "roll-tail-weight") EXPECT_EQ(param.to_si, 1.0);
  }
  EXPECT_DOUBLE_EQ(p.pitch.mean, 60 * kDeg);
  EXPECT_DOUBLE_EQ(p.height.max, 1.5);
  const auto rows = pad::generatePosePool(p, 3000, 5, {}, 2);
  const Stats pitch = stats(rows, [](const pad::PoseSample& r) { return r.pitch / kDeg; });
  EXPECT_NEAR(pitch.mean, 60.0, 1.5);  // measured 61.0 (the 15 deg truncation and the tail lift it)
  EXPECT_LE(stats(rows, [](const pad::PoseSample& r) { return r.position.z(); }).max, 1.5);
  EXPECT_NE(pad::describePosePreset(p).find("mean 60"), std::string::npos);
}

TEST(PosePresets, SampleDistributionLimits) {
  pad::PoseDistribution d;
  d.kind = pad::PoseDistribution::Kind::kNormal;
  d.mean = 1.4;
  d.sd = 0.2;
  d.min = 1.0;
  d.max = 1.8;
  double x = 0.25;
  auto u01 = [&x] { x = std::fmod(x + 0.618034, 1.0); return x; };
  auto n01 = [] { return 0.0; };
  EXPECT_EQ(pad::samplePoseDistribution(d, 0.0, 0.9, u01, n01), 0.9);   // room too low: its top
  EXPECT_EQ(pad::samplePoseDistribution(d, 2.0, 3.0, u01, n01), 2.0);   // range above: its bottom
  EXPECT_EQ(pad::samplePoseDistribution(d, 0.0, 1.0, u01, n01), 1.0);   // single point
  EXPECT_EQ(pad::samplePoseDistribution(d, 0.0, 3.0, u01, n01), 1.4);
  // A far-tail truncation falls back to uniform on the interval instead of looping.
  auto n_far = [] { return 0.0; };
  const double v = pad::samplePoseDistribution(d, 1.7, 1.8, u01, n_far);
  EXPECT_GE(v, 1.7);
  EXPECT_LE(v, 1.8);
}

TEST(PosePresets, LowCeilingIsAnError) {
  pad::SceneParams sp;
  sp.empty_room = true;
  sp.empty_room_ceiling_m = 0.4;  // 0.4 - 0.25 margin < 0.25 clearance
  try {
    pad::generatePosePool(pad::posePreset("uniform"), 10, 1, sp, 1);
    FAIL() << "expected InputError";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("clearance-m"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------------
// CSV I/O
// ---------------------------------------------------------------------------------------------------
TEST(PosePoolIo, RoundTripIsExact) {
  std::vector<pad::PoseSample> rows = pad::generatePosePool(pad::posePreset("scannet"), 500, 9, {}, 2);
  pad::PoseSample odd;
  odd.id = -5;
  odd.scene_id = 2147483647;
  odd.position = Eigen::Vector3d(1e-310, -0.0, 123456789.123456789);  // subnormal, -0, large
  odd.yaw = -M_PI;
  odd.pitch = M_PI;
  odd.roll = std::nextafter(M_PI, 0.0);
  rows.push_back(odd);
  pad::PosePoolMeta meta = pad::makePosePoolMeta(pad::posePreset("scannet"), 9, 500, {});
  meta.set("note", "  trimmed value  ");
  const std::string path = tempPath("roundtrip.csv");
  pad::writePosePoolCsv(path, rows, meta);
  const pad::PosePool back = pad::readPosePoolCsv(path);
  ASSERT_EQ(back.rows.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back.rows[i].id, rows[i].id);
    EXPECT_EQ(back.rows[i].scene_id, rows[i].scene_id);
    EXPECT_EQ(back.rows[i].position, rows[i].position);
    EXPECT_EQ(back.rows[i].yaw, rows[i].yaw);
    EXPECT_EQ(back.rows[i].pitch, rows[i].pitch);
    EXPECT_EQ(back.rows[i].roll, rows[i].roll);
  }
  EXPECT_EQ(back.meta.entries, meta.entries);
  EXPECT_EQ(back.meta.get("note"), "trimmed value");
  std::uint64_t scene_seed = 0;
  ASSERT_TRUE(pad::posePoolSceneSeed(back.meta, &scene_seed));
  EXPECT_EQ(scene_seed, 9u);
}

TEST(PosePoolIo, SceneParamsInMetadata) {
  pad::SceneParams sp;
  sp.min_ceiling_m = 2.61;
  sp.empty_room = true;
  sp.max_alcoves = 1;
  const pad::PosePoolMeta meta = pad::makePosePoolMeta(pad::posePreset("uniform"), 3, 10, sp);
  const pad::SceneParams back = pad::posePoolSceneParams(meta);
  EXPECT_EQ(back.min_ceiling_m, 2.61);
  EXPECT_TRUE(back.empty_room);
  EXPECT_EQ(back.max_alcoves, 1);
  EXPECT_EQ(back.furniture_per_10m2, sp.furniture_per_10m2);
  pad::PosePoolMeta bad = meta;
  bad.set("scene.max_alcoves", "two");
  EXPECT_THROW(pad::posePoolSceneParams(bad, {}, "x.csv"), pad::InputError);
  bad = meta;
  bad.set("scene.empty_room", "maybe");
  EXPECT_THROW(pad::posePoolSceneParams(bad), pad::InputError);
  bad.set("scene_seed", "-3");
  std::uint64_t s;
  EXPECT_THROW(pad::posePoolSceneSeed(bad, &s), pad::InputError);
  EXPECT_FALSE(pad::posePoolSceneSeed(pad::PosePoolMeta(), &s));
  EXPECT_THROW(bad.set("bad key", "v"), pad::InputError);
  EXPECT_THROW(bad.set("key", "two\nlines"), pad::InputError);
}

TEST(PosePoolIo, AcceptsSpacesCrlfAndEmptyLines) {
  const std::string path = tempPath("lenient.csv");
  writeText(path, "# a = b\r\nid, scene_id, x, y, z, yaw_rad, pitch_rad, roll_rad\r\n\r\n"
                  " 3 , 1 , 0.5, -0.5, 1.5, 0.1, 1.5, -0.1 \r\n\n");
  const pad::PosePool p = pad::readPosePoolCsv(path);
  ASSERT_EQ(p.rows.size(), 1u);
  EXPECT_EQ(p.rows[0].id, 3);
  EXPECT_EQ(p.rows[0].position.z(), 1.5);
  EXPECT_EQ(p.meta.get("a"), "b");
}

TEST(PosePoolIo, BadFilesNameFileAndLine) {
  const std::string header = "id,scene_id,x,y,z,yaw_rad,pitch_rad,roll_rad\n";
  const std::string good = "0,0,1,1,1.5,0,1.5,0\n";
  struct Case {
    std::string name, text, expect;  // expect: "<line>: <part of the problem>"
  };
  const std::vector<Case> cases = {
      {"empty", "", ":0: no header row"},
      {"only_meta", "# a=b\n", ":1: no header row"},
      {"wrong_header", "id,scene,x,y,z,yaw,pitch,roll\n" + good, ":1: expected the header row"},
      {"few_fields", header + good + "1,0,1,1,1.5,0,1.5\n", ":3: expected 8 comma-separated fields"},
      {"many_fields", header + "1,0,1,1,1.5,0,1.5,0,9\n", ":2: expected 8"},
      {"not_number", header + good + "1,0,1,abc,1.5,0,1.5,0\n", ":3: y 'abc'"},
      {"nan", header + "1,0,1,1,nan,0,1.5,0\n", ":2: z 'nan' is not a finite number"},
      {"inf", header + "1,0,1,1,1,inf,1.5,0\n", ":2: yaw_rad 'inf'"},
      {"bad_id", header + "1.5,0,1,1,1,0,1.5,0\n", ":2: id '1.5' is not an integer"},
      {"neg_scene", header + "1,-2,1,1,1,0,1.5,0\n", ":2: scene_id '-2'"},
      {"pitch_range", header + "1,0,1,1,1,0,3.5,0\n", ":2: pitch_rad 3.5 is outside [0, pi]"},
      {"roll_range", header + "1,0,1,1,1,0,1.5,-4\n", ":2: roll_rad -4 is outside"},
      {"duplicate", header + good + "5,0,1,1,1,0,1.5,0\n" + good, ":4: duplicate id 0 (first on line 2)"},
      {"bad_meta", "# no equals sign\n" + header + good, ":1: metadata line"},
      {"meta_after_header", header + "# a=b\n", ":2: expected 8"},
  };
  for (const Case& c : cases) {
    const std::string path = tempPath("bad_" + c.name + ".csv");
    writeText(path, c.text);
    try {
      pad::readPosePoolCsv(path);
      ADD_FAILURE() << c.name << ": expected InputError";
    } catch (const pad::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path + c.expect), std::string::npos)
          << c.name << ": " << e.what();
    }
  }
  try {
    pad::readPosePoolCsv(tempPath("does_not_exist.csv"));
    ADD_FAILURE() << "expected InputError";
  } catch (const pad::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does_not_exist.csv"), std::string::npos) << e.what();
  }
  std::vector<pad::PoseSample> rows(1);
  rows[0].position.x() = NAN;
  EXPECT_THROW(pad::writePosePoolCsv(tempPath("nan_out.csv"), rows), pad::InputError);
  EXPECT_THROW(pad::writePosePoolCsv("/nonexistent_dir/x.csv", {}), pad::InputError);
}

// ---------------------------------------------------------------------------------------------------
// The padepth verbs
// ---------------------------------------------------------------------------------------------------
TEST(PosePresetsCli, PosesAndSubset) {
  const std::string pool_path = tempPath("cli_pool.csv"), subset_path = tempPath("cli_subset.csv");
  std::remove(pool_path.c_str());
  std::remove(subset_path.c_str());
  std::string out;
  ASSERT_EQ(runPadepth("poses --preset scannet --count 3000 --seed 4 --frames-per-scene 20 "
                       "--roll-sd-deg 8 --out " + pool_path, &out), 0) << out;
  EXPECT_NE(out.find("pitch (deg)"), std::string::npos) << out;
  EXPECT_NE(out.find("[70, 80) deg"), std::string::npos) << out;
  const pad::PosePool pool_file = pad::readPosePoolCsv(pool_path);
  ASSERT_EQ(pool_file.rows.size(), 3000u);
  EXPECT_EQ(pool_file.rows.back().scene_id, 2999 / 20);
  EXPECT_EQ(pool_file.meta.get("preset"), "scannet");
  EXPECT_EQ(pool_file.meta.get("preset.roll-sd-deg"), "8");
  // The CLI's pool equals the library's for the same parameters.
  pad::PosePreset p = pad::posePreset("scannet");
  p.frames_per_scene = 20;
  p.roll.sd = 8 * kDeg;
  const auto lib = pad::generatePosePool(p, 3000, 4, {}, 1);
  EXPECT_EQ(lib[1234].position, pool_file.rows[1234].position);
  EXPECT_EQ(lib[1234].roll, pool_file.rows[1234].roll);

  ASSERT_EQ(runPadepth("subset --pool " + pool_path + " --kind uniform --count 400 --seed 2 --split train --out " +
                       subset_path, &out), 0) << out;
  EXPECT_NE(out.find("height (m)"), std::string::npos) << out;
  const pad::PosePool sub = pad::readPosePoolCsv(subset_path);
  EXPECT_EQ(sub.rows.size(), 400u);
  EXPECT_EQ(sub.meta.get("subset.kind"), "uniform");
  EXPECT_EQ(sub.meta.get("scene_seed"), "4");

  EXPECT_EQ(runPadepth("poses --help", &out), 0);
  EXPECT_NE(out.find("--pitch-tail-weight"), std::string::npos) << out;
  EXPECT_EQ(runPadepth("subset --help", &out), 0);
  EXPECT_NE(out.find("--kind"), std::string::npos) << out;
}

TEST(PosePresetsCli, BadInvocations) {
  const std::string pool_path = tempPath("cli_bad_pool.csv");
  std::string out;
  // Usage errors: exit code 2.
  EXPECT_EQ(runPadepth("poses --preset interiornet --count 10", &out), 2) << out;  // no --out
  EXPECT_EQ(runPadepth("poses --preset bogus --count 10 --out " + pool_path, &out), 2) << out;
  EXPECT_NE(out.find("unknown pose preset 'bogus'"), std::string::npos) << out;
  EXPECT_EQ(runPadepth("poses --preset scannet --count 10 --pitch-sd-deg -1 --out " + pool_path, &out), 2);
  EXPECT_NE(out.find("pitch sd must be > 0"), std::string::npos) << out;
  EXPECT_EQ(runPadepth("poses --preset scannet --count 0 --out " + pool_path, &out), 2) << out;
  EXPECT_EQ(runPadepth("poses --preset scannet --count 10 --seed -4 --out " + pool_path, &out), 2) << out;
  EXPECT_EQ(runPadepth("poses --preset scannet --count 10 --roll-kind cauchy --out " + pool_path, &out), 2);
  // Input errors: exit code 1, message names the file.
  const std::string missing = tempPath("no_such_pool.csv");
  EXPECT_EQ(runPadepth("subset --pool " + missing + " --kind natural --count 5 --out " + pool_path, &out), 1);
  EXPECT_NE(out.find(missing), std::string::npos) << out;
  const std::string small = tempPath("cli_small_pool.csv");
  ASSERT_EQ(runPadepth("poses --preset uniform --count 20 --seed 1 --out " + small, &out), 0) << out;
  EXPECT_EQ(runPadepth("subset --pool " + small + " --kind natural --count 50 --out " + pool_path, &out), 1) << out;
  EXPECT_EQ(runPadepth("subset --pool " + small + " --kind sideways --count 5 --out " + pool_path, &out), 2) << out;
  EXPECT_EQ(runPadepth("subset --pool " + small + " --kind natural --count 5 --split dev --out " + pool_path, &out), 2);
  const std::string corrupt = tempPath("cli_corrupt_pool.csv");
  writeText(corrupt, "id,scene_id,x,y,z,yaw_rad,pitch_rad,roll_rad\n0,0,1,1,1,0,1.5\n");
  EXPECT_EQ(runPadepth("subset --pool " + corrupt + " --kind natural --count 1 --out " + pool_path, &out), 1);
  EXPECT_NE(out.find(corrupt + ":2:"), std::string::npos) << out;
}

// ---------------------------------------------------------------------------------------------------
// padepth pda-poses: the poses of PDA's rotated views (samplePdaAngles + rotatedPose, as the trainer).
// ---------------------------------------------------------------------------------------------------
namespace {

struct PdaPosesLine {
  double rows_pct = -1, views_pct = -1, max_change_deg = -1;
};

// Parses the summary line "... X % of the rows, Y % of the PDA views (...; largest pitch change Z deg)".
PdaPosesLine parsePdaPoses(const std::string& out) {
  PdaPosesLine l;
  const std::size_t at = out.find("from level: ");
  if (at == std::string::npos) return l;
  std::sscanf(out.c_str() + at, "from level: %lf %% of the rows, %lf %% of the PDA views", &l.rows_pct, &l.views_pct);
  const std::size_t ch = out.find("largest pitch change ", at);
  if (ch != std::string::npos) std::sscanf(out.c_str() + ch, "largest pitch change %lf", &l.max_change_deg);
  return l;
}

// 50 level rows (pitch 90 deg, roll 0, 1.5 m) and 10 rows 40 deg below level (pitch 50 deg).
std::string writePdaFixture() {
  std::vector<pad::PoseSample> rows;
  for (int i = 0; i < 60; ++i) {
    pad::PoseSample r;
    r.id = i;
    r.scene_id = i / 10;
    r.position = Eigen::Vector3d(1.0, 1.0, 1.5);
    r.pitch = i < 50 ? M_PI / 2 : 50 * kDeg;
    rows.push_back(r);
  }
  const std::string path = tempPath("pda_poses_fixture.csv");
  pad::writePosePoolCsv(path, rows);
  return path;
}

}  // namespace

TEST(PdaPosesCli, RotatedViewsStayWithinTheAngleBound) {
  const std::string poses = writePdaFixture();
  std::string out;
  // No rotation: the views are the rows.
  ASSERT_EQ(runPadepth("pda-poses --poses " + poses + " --scale 0 --far-deg 30", &out), 0) << out;
  PdaPosesLine l = parsePdaPoses(out);
  EXPECT_NEAR(l.rows_pct, 100.0 * 10 / 60, 0.01) << out;
  EXPECT_NEAR(l.views_pct, l.rows_pct, 1e-9) << out;
  EXPECT_EQ(l.max_change_deg, 0.0) << out;
  EXPECT_NE(out.find("PDA views:\n1200 rows"), std::string::npos) << out;  // 60 rows x 20 draws

  // Scale 0.1 rad: a rotation Rx(a) Ry(b) Rz(c) with |a|, |b|, |c| <= 0.1 turns the optical axis by at
  // most 0.3 rad, so no pitch changes by more than 17.2 deg; a = pitch's own angle reaches ~0.1 rad.
  ASSERT_EQ(runPadepth("pda-poses --poses " + poses + " --scale 0.1 --far-deg 3 --seed 5", &out), 0) << out;
  l = parsePdaPoses(out);
  EXPECT_GT(l.max_change_deg, 5.0) << out;
  EXPECT_LE(l.max_change_deg, 0.3 / kDeg) << out;
  // 3 deg from level: the level rows do not count, many of their rotated views do.
  EXPECT_NEAR(l.rows_pct, 100.0 * 10 / 60, 0.01) << out;
  EXPECT_GT(l.views_pct, l.rows_pct + 20.0) << out;
  const std::string first = out;
  ASSERT_EQ(runPadepth("pda-poses --poses " + poses + " --scale 0.1 --far-deg 3 --seed 5", &out), 0) << out;
  EXPECT_EQ(out, first) << "same seed, same views";
  // 20 deg from level: only the 40-deg rows (and their views, which stay beyond 40 - 17.2 deg) count.
  ASSERT_EQ(runPadepth("pda-poses --poses " + poses + " --scale 0.1 --far-deg 20", &out), 0) << out;
  l = parsePdaPoses(out);
  EXPECT_NEAR(l.views_pct, 100.0 * 10 / 60, 0.01) << out;

  // Bad input: exit 2 for flags, 1 for a missing file, each named.
  EXPECT_EQ(runPadepth("pda-poses --poses " + poses + " --scale 1", &out), 2);
  EXPECT_NE(out.find("--scale"), std::string::npos) << out;
  EXPECT_EQ(runPadepth("pda-poses --poses " + poses + " --draws 0", &out), 2);
  EXPECT_NE(out.find("--draws"), std::string::npos) << out;
  const std::string missing = tempPath("no_such_poses.csv");
  EXPECT_EQ(runPadepth("pda-poses --poses " + missing, &out), 1);
  EXPECT_NE(out.find(missing), std::string::npos) << out;
}
