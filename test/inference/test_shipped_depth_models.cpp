// The shipped depth models (models/default_cpp_pda.pt, default_vanilla.pt, quality_cpp_pda.pt) on
// Uniform poses, the pose distribution a robot's camera meets: the pose-aware model must beat its
// RGB-only twin there, and the quality model be level with the fast one, and ahead of it near the
// camera in furnished rooms.
//
// Fixture: `padepth synth --preset uniform --count 600 --seed 24` at 160x120 (fx 150), the robot test
// set's poses and rooms at the models' input size; every frame scored over 1-10 m (the issue's
// comparison range) with `padepth eval`. Bounds from measured values (the robot-recipe models of
// scripts/train_robot_models.sh); retraining the models means re-measuring them.
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <vector>

#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval_test_support.h"
#include "pose_aware_depth/core/data/dataset_io.h"

namespace pose_aware_depth {
namespace {

using eval_test::quote;
using eval_test::readJson;
using eval_test::runPadepth;
using eval_test::scratch;
using nlohmann::json;
namespace fs = std::filesystem;

const std::string kModels = std::string(PADEPTH_SOURCE_DIR) + "/models/";

// Renders `synth --preset uniform --count N --seed 24 --scenes SCENES` at W x H (the robot Uniform
// test's poses, and its rooms for procedural scenes) into the scratch folder; returns the folder, and
// the list of all its frames in *list.
std::string renderUniform(const std::string& name, int count, int width, int height, double fx, std::string* list,
                          const std::string& scenes = "procedural") {
  const std::string data = scratch(name);
  const eval_test::CommandResult r =
      runPadepth("synth --preset uniform --count " + std::to_string(count) + " --seed 24 --width " +
                 std::to_string(width) + " --height " + std::to_string(height) + " --fx " + std::to_string(fx) +
                 " --scenes " + scenes + " --threads 1 --quiet --out " + quote(data));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::vector<std::int64_t> ids;
  const DatasetReader reader(data);
  for (const FrameRecord& rec : reader.records()) ids.push_back(rec.id);
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(count));
  *list = scratch(name + "_all.txt");
  writeFrameList(*list, ids);
  return data;
}

// `padepth eval` of models/MODEL.pt on every frame of the list over RANGE ("MIN,MAX" in m): the
// JSON's "metrics".
json scoreShipped(const std::string& model, const std::string& data, const std::string& list,
                  const std::string& range = "1,10") {
  const std::string out = scratch(model + "_" + fs::path(data).filename().string() + "_" + range + ".json");
  const eval_test::CommandResult e = runPadepth("eval --model " + quote(kModels + model + ".pt") + " --data " +
                                                quote(data) + " --list " + quote(list) + " --depth-range " + range +
                                                " --threads 2 --quiet --json " + quote(out));
  EXPECT_EQ(e.exit_code, 0) << e.output;
  return readJson(out)["metrics"];
}

// Measured (600 frames, 20 rooms, 1-10 m, pooled) with the pair trained on procedural and furnished
// rooms: CPP + PDA AbsRel 0.240, delta1 0.516; RGB-only 0.271, 0.456 (11 % lower AbsRel for the
// pose-aware model; the 320x240 robot test set: 0.239 / 0.271). The pair trained on procedural rooms
// alone: 0.254 / 0.289. The shipped pair trains on Uniform poses too, so the RGB-only model has seen such
// views and the gap is the robot recipe's, not the paper's Natural-only one (models/README.md). Bounds:
// the pose-aware model at least 6 % below, each model within measured + 0.03 (the earlier pair's).
TEST(ShippedDepthModels, PoseAwareBeatsRgbOnlyOnUniformPoses) {
  std::string list;
  const std::string data = renderUniform("shipped_uniform", 600, 160, 120, 150, &list);
  const json cpp = scoreShipped("default_cpp_pda", data, list);
  const json vanilla = scoreShipped("default_vanilla", data, list);
  const double a_cpp = cpp["pooled"]["abs_rel"].get<double>(), a_van = vanilla["pooled"]["abs_rel"].get<double>();
  std::printf("[ shipped pair ] Uniform 1-10 m: CPP + PDA AbsRel %.3f delta1 %.3f; RGB-only AbsRel %.3f delta1 %.3f\n",
              a_cpp, cpp["pooled"]["delta1"].get<double>(), a_van, vanilla["pooled"]["delta1"].get<double>());
  // 567 of the 600 frames have ground truth in 1-10 m (the others look at the floor from below 1 m).
  EXPECT_EQ(cpp["frames_used"].get<int>(), 567);
  EXPECT_EQ(vanilla["frames_used"].get<int>(), 567);
  EXPECT_DOUBLE_EQ(cpp["coverage"].get<double>(), 1.0);
  EXPECT_LT(a_cpp, 0.284);
  EXPECT_LT(a_van, 0.319);
  EXPECT_LT(a_cpp, 0.94 * a_van);
  EXPECT_GT(cpp["pooled"]["delta1"].get<double>(), vanilla["pooled"]["delta1"].get<double>());
}

// A bound of the quality model against the fast one over one depth range ("MIN,MAX" in m): its AbsRel
// at most max_ratio x the fast model's, and at most measured + 0.03.
struct QualityBound {
  const char* range;
  double measured, max_ratio;
};

// The quality model against the fast one on every frame of DATA, each resizing to its own input; both
// must score the same frames, more than MIN_FRAMES. WHAT names the set in the printed figures.
void expectQualityBounds(const std::string& what, const std::string& data, const std::string& list,
                         std::initializer_list<QualityBound> bounds, int min_frames) {
  for (const QualityBound& b : bounds) {
    const json quality = scoreShipped("quality_cpp_pda", data, list, b.range);
    const json fast = scoreShipped("default_cpp_pda", data, list, b.range);
    const double a_q = quality["pooled"]["abs_rel"].get<double>(), a_f = fast["pooled"]["abs_rel"].get<double>();
    std::printf("[ shipped pair ] %s %s m at 256x192: quality AbsRel %.3f delta1 %.3f; fast AbsRel %.3f delta1 %.3f\n",
                what.c_str(), b.range, a_q, quality["pooled"]["delta1"].get<double>(), a_f,
                fast["pooled"]["delta1"].get<double>());
    EXPECT_EQ(quality["frames_used"].get<int>(), fast["frames_used"].get<int>()) << b.range;
    EXPECT_GT(quality["frames_used"].get<int>(), min_frames) << b.range;
    EXPECT_LT(a_q, b.max_ratio * a_f) << b.range;
    EXPECT_LT(a_q, b.measured + 0.03) << b.range;
  }
}

// The quality model (models/quality_cpp_pda.pt: the fast model's weights at 256x192, fine-tuned there
// in two cosine cycles) against the fast one on frames rendered at the quality model's input size
// (fx 240: the robot test's field of view). Measured (200 frames, 7 rooms, pooled): over the models'
// range 0.25-10 m quality AbsRel 0.310, fast 0.315 (ratio 0.984); over 1-10 m 0.229 and 0.231 (0.991);
// 187 frames have depth in 1-10 m. The retrained fast model is as good as the quality one on procedural
// rooms (models/README.md), so the bound is level, not a lead: the quality model at most 1 % above the
// fast one.
TEST(ShippedDepthModels, QualityModelIsAtLeastLevelWithTheFastOneAtItsInputSize) {
  std::string list;
  const std::string data = renderUniform("shipped_uniform_256", 200, 256, 192, 240, &list);
  expectQualityBounds("Uniform", data, list, {{"0.25,10", 0.310, 1.01}, {"1,10", 0.229, 1.01}}, 180);
}

#ifdef PADEPTH_FURNITURE_FOUND
// Where the quality model leads: near the camera in furnished rooms (docs/FURNISHED_ROOMS.md), the same
// 200 Uniform poses at 256x192 rendered in furnished rooms. Measured (pooled): over 0.25-1 m quality
// AbsRel 0.556, fast 0.627 (ratio 0.886; 129 frames have depth there); over 0.25-10 m 0.316 and 0.337
// (0.939); over 1-10 m the two are level (0.227 and 0.228). Bounds: the quality model at least 6 %
// below the fast one over 0.25-1 m and 2 % below over 0.25-10 m.
TEST(ShippedDepthModels, QualityModelLeadsNearTheCameraInFurnishedRooms) {
  std::string list;
  const std::string data = renderUniform("shipped_furnished_256", 200, 256, 192, 240, &list, "furniture");
  expectQualityBounds("furnished Uniform", data, list, {{"0.25,1", 0.556, 0.94}, {"0.25,10", 0.316, 0.98}}, 120);
}
#endif

}  // namespace
}  // namespace pose_aware_depth
