// align floor_scale over a sequence (bag-eval, the nodelet's pipeline): a metric model whose scale is
// off by 30 % on a robot's camera gets most of the way back to the unshifted model, and with a lower
// floor_scale_min_support takes the floor's scale outright. docs/FLOOR_ALIGNMENT.md ("floor_scale on
// sequences") measures the other views.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "bag_test_support.h"
#include "pose_aware_depth/ros/bag_eval.h"
#include "pose_aware_depth/ros/sequence_bag.h"

namespace pose_aware_depth {
namespace {

using nlohmann::json;

// Pooled AbsRel of each model over 0.25-10 m, the prior from the simulated IMU; MIN_SUPPORT, when given,
// replaces the floor_scale guard's default support minimum.
std::vector<double> absRel(const std::string& bag, const std::string& align,
                           std::optional<double> min_support = std::nullopt) {
  BagEvalOptions o;
  o.bag_path = bag;
  o.model_paths = {std::string(PADEPTH_SOURCE_DIR) + "/models/default_cpp_pda.pt",
                   bagtest::testModel("default_cpp_pda_x1.3.pt")};
  o.pipeline.pose.source = PoseSourceKind::kImu;
  o.pipeline.pose.height_source = parseHeightSource("", PoseSourceKind::kImu);
  o.pipeline.align = align;
  o.pipeline.align_pooling = "median";
  o.pipeline.align_smoothing_s = 5.0;
  if (min_support) o.pipeline.floor_scale_guard.min_support_fraction = *min_support;
  o.depth_min_m = 0.25;
  o.depth_max_m = 10.0;
  o.temp_dir = bagtest::scratchDir();
  const json j = evalReportJson(evaluateBag(o).report);
  std::vector<double> r;
  for (const json& m : j["models"]) r.push_back(m["metrics"]["pooled"]["abs_rel"].get<double>());
  return r;
}

// The `robot` preset's run (camera 0.45 m up, level), seed 2, 20 s at 10 Hz, as in the docs' table.
// Measured: unaligned 0.212 (shipped) and 0.386 (x1.3); floor_scale with median pooling at 5 s 0.213 and
// 0.264: most fits reach 4-7 % of the image, short of the guard's 8 %, and 76 of the 200 frames keep
// the model's own scale; the shipped model stays where it was and the shifted one loses 70 % of its
// excess. With floor_scale_min_support 0.03 every frame takes the floor's scale: 0.2255 and 0.2250.
// Bounds: the shipped model within 2 % of its unaligned figure, the shifted one at least 60 % of the
// way back, and at 0.03 the two within 2 % of each other and below the shifted model's own scale by a
// third.
TEST(FloorScaleSequence, RobotRunTakesTheFloorsScale) {
  SequenceBagParams p;
  p.preset = "robot";
  p.seconds = 20.0;
  p.rate_hz = 10.0;
  p.seed = 2;
  p.threads = 2;
  const std::string bag = bagtest::scratchDir() + "/floor_scale_robot.bag";
  writeSequenceBag(p, bag);
  const std::vector<double> none = absRel(bag, "none"), scaled = absRel(bag, "floor_scale"),
                            low = absRel(bag, "floor_scale", 0.03);
  ASSERT_EQ(none.size(), 2u);
  ASSERT_EQ(scaled.size(), 2u);
  ASSERT_EQ(low.size(), 2u);
  std::cout << "robot run, AbsRel 0.25-10 m: unaligned " << none[0] << " (shipped), " << none[1]
            << " (x1.3); floor_scale " << scaled[0] << ", " << scaled[1] << "; at min support 0.03 " << low[0]
            << ", " << low[1] << "\n";
  RecordProperty("abs_rel_x13_floor_scale", std::to_string(scaled[1]));
  EXPECT_GT(none[1], 1.5 * none[0]);  // the shift is there
  EXPECT_LT(scaled[0], 1.02 * none[0]);
  EXPECT_LT(scaled[1] - none[0], 0.4 * (none[1] - none[0]));
  EXPECT_LT(std::abs(low[1] / low[0] - 1.0), 0.02);
  EXPECT_LT(low[1], none[1] * 2.0 / 3.0);
}

}  // namespace
}  // namespace pose_aware_depth
