// The shipped models through the nodelet's per-frame pipeline (padepth bag-eval on FramePipeline):
// depth near ground truth for the default model, on the 3 s hand-held sequence of the bag tests.
// Bounds from measured values (models/default_*.pt as trained by scripts/train_robot_models.sh);
// retraining the models means re-measuring these. The pose-aware model's advantage over the RGB-only
// one is asserted on Uniform poses (test/inference/test_shipped_depth_models.cpp), not here.
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bag_test_support.h"

namespace pose_aware_depth {
namespace {

using nlohmann::json;

json runBagEval(const std::string& bag, const std::string& models, const std::string& pose_source,
                const std::string& dir) {
  const bagtest::CommandResult r = bagtest::runCommand(bagtest::padepth() + " bag-eval --bag " + bag + models +
                                                       " --pose-source " + pose_source + " --report " + dir);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::ifstream f(dir + "/metrics.json");
  return json::parse(f);
}

TEST(DefaultModels, DepthNearGroundTruthThroughThePipeline) {
  const std::string models_dir = std::string(PADEPTH_SOURCE_DIR) + "/models/";
  const bagtest::SharedBag& s = bagtest::sharedBag();
  const json j = runBagEval(s.bag,
                            " --model " + models_dir + "default_cpp_pda.pt --model " + models_dir +
                                "default_vanilla.pt",
                            "imu", bagtest::scratchDir() + "/default_models_imu");
  ASSERT_EQ(j["models"].size(), 2u);
  const json& cpp = j["models"][0]["metrics"];
  const json& vanilla = j["models"][1]["metrics"];
  EXPECT_EQ(cpp["frames_used"].get<int>(), 45);
  EXPECT_DOUBLE_EQ(cpp["coverage"].get<double>(), 1.0);
  std::printf("[ default models ] imu pose: CPP + PDA AbsRel %.3f, delta3 %.3f, RMSE %.3f m; RGB-only AbsRel %.3f\n",
              cpp["pooled"]["abs_rel"].get<double>(), cpp["pooled"]["delta3"].get<double>(),
              cpp["pooled"]["rmse"].get<double>(), vanilla["pooled"]["abs_rel"].get<double>());
  // Measured (3 s hand-held sequence, 160x120, pose from the simulated IMU): CPP + PDA AbsRel 0.192,
  // delta3 0.994, RMSE 0.542 m; RGB-only AbsRel 0.230. (The pair trained on procedural rooms alone:
  // 0.249, 0.973, 0.617 m; RGB-only 0.217. The 1-10 m demonstrators before them: 0.468, 0.847, 1.0 m;
  // RGB-only 0.702.) Bounds: measured + 0.05 (AbsRel), - 0.03 (delta3), + 0.1 m (RMSE).
  EXPECT_LT(cpp["pooled"]["abs_rel"].get<double>(), 0.24) << cpp.dump();
  EXPECT_GT(cpp["pooled"]["delta3"].get<double>(), 0.96) << cpp.dump();
  EXPECT_LT(cpp["pooled"]["rmse"].get<double>(), 0.64) << cpp.dump();
  EXPECT_LT(vanilla["pooled"]["abs_rel"].get<double>(), 0.28) << vanilla.dump();

  // The tf pose gives nearly the same depth (IMU prior error about 1 deg): measured AbsRel 0.191.
  const json t = runBagEval(s.bag, " --model " + models_dir + "default_cpp_pda.pt", "tf",
                            bagtest::scratchDir() + "/default_models_tf");
  std::printf("[ default models ] tf pose: CPP + PDA AbsRel %.3f\n",
              t["models"][0]["metrics"]["pooled"]["abs_rel"].get<double>());
  EXPECT_NEAR(t["models"][0]["metrics"]["pooled"]["abs_rel"].get<double>(),
              cpp["pooled"]["abs_rel"].get<double>(), 0.05);
}

}  // namespace
}  // namespace pose_aware_depth
