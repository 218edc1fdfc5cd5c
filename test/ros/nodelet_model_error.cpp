// rostest: unusable models and parameters. Each such DepthNodelet stays loaded in the shared manager,
// reports ERROR in its diagnostics naming the model path and the reason, logs it, never subscribes
// its inputs and publishes no depth. So does one whose input transport is not installed (it fails when
// an output is subscribed). An RGB-only model in the same manager runs without a pose (and says so
// once), which also shows the manager survived its neighbours.
#include <gtest/gtest.h>
#include <ros/master.h>

#include "ros_test_support.h"
#include "rostest_support.h"

namespace pose_aware_depth {
namespace {

using namespace test;

struct BadCase {
  std::string ns;      // camera namespace
  std::string model;   // file name in test_models
  std::string reason;  // in the diagnostics message
};

TEST(NodeletModelError, BadModelsReportErrorAndTheManagerKeepsWorking) {
  ros::NodeHandle nh, pnh("~");
  std::string models;
  ASSERT_TRUE(pnh.getParam("test_models", models));
  DiagnosticsWatcher diag(nh);
  RosoutWatcher rosout(nh);
  image_transport::ImageTransport it(nh);

  const std::vector<BadCase> cases = {
      {"cam_missing", "does_not_exist.pt", "does_not_exist.pt"},
      {"cam_corrupt", "corrupt.pt", "corrupt.pt"},
      {"cam_no_contract", "no_contract.pt", "contract"},
      {"cam_bad_param", "tiny_cpp.pt", "pose_source 'gps' is not one of imu, tf, fixed, predicted"},
      {"cam_bad_param_rate", "tiny_cpp.pt", "max_output_rate -1.000000 Hz must be finite and >= 0"},
      {"cam_bad_param_conf", "tiny_cpp.pt", "confidence_align_support 1.500000 must be in [0, 1]"},
      {"cam_bad_param_fs", "tiny_cpp.pt", "floor_scale_min_support -0.1 must be in [0, 1]"},
  };
  std::vector<image_transport::CameraPublisher> inputs;
  std::vector<std::unique_ptr<OutputCollector>> outputs;
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.ns);
    const std::string node = c.ns + "/pose_aware_depth";
    ASSERT_TRUE(waitUntil([&] { return diag.get(node).count > 0; }, 60.0)) << "no diagnostics from " << node;
    const DiagStatus d = diag.next(node);
    EXPECT_EQ(d.level, 2) << d.message;  // ERROR
    EXPECT_NE(d.message.find("model not loaded"), std::string::npos) << d.message;
    EXPECT_NE(d.message.find(c.reason), std::string::npos) << d.message;
    if (c.ns.rfind("cam_bad_param", 0) != 0) {  // a parameter error names the parameter, not the path
      EXPECT_NE(d.message.find(models + "/" + c.model), std::string::npos) << d.message;  // the path
    }
    EXPECT_EQ(d.str("model_loaded"), "false");
    EXPECT_EQ(d.str("model_path"), models + "/" + c.model);
    // Outputs subscribed, yet the inputs stay unsubscribed: there is nothing to compute.
    inputs.push_back(it.advertiseCamera("/" + c.ns + "/color/image_raw", 5));
    outputs.emplace_back(new OutputCollector(nh, "/" + c.ns));
    // Logged at load, which may precede this test's /rosout subscription, and again to the new
    // output subscriber, which cannot.
    EXPECT_TRUE(waitUntil([&] { return rosout.count({c.reason, "an output is subscribed, but the nodelet publishes no depth"},
                                                    rosgraph_msgs::Log::ERROR) >= 1; }, 10.0))
        << rosout.dump();
  }

  // An input transport that is not installed: the subscription fails when an output is subscribed;
  // ERROR in the diagnostics, logged with the fix, the manager untouched.
  const std::string tnode = "cam_bad_transport/pose_aware_depth";
  ASSERT_TRUE(waitUntil([&] { return diag.get(tnode).count > 0; }, 30.0));
  EXPECT_EQ(diag.next(tnode).level, 0);  // idle until someone subscribes
  OutputCollector tout(nh, "/cam_bad_transport");
  ASSERT_TRUE(waitUntil([&] { return diag.get(tnode).level == 2; }, 10.0)) << diag.get(tnode).message;
  EXPECT_NE(diag.get(tnode).message.find("nonexistent_transport"), std::string::npos) << diag.get(tnode).message;
  EXPECT_TRUE(waitUntil([&] { return rosout.count({"nonexistent_transport", "Fix:"}, rosgraph_msgs::Log::ERROR) >= 1; }, 5.0))
      << rosout.dump();

  // The RGB-only model in the same manager.
  const std::string vnode = "cam_vanilla/pose_aware_depth";
  ASSERT_TRUE(waitUntil([&] { return diag.get(vnode).count > 0; }, 30.0));
  CameraStream vpub(nh, "/cam_vanilla/color/image_raw", 5);
  OutputCollector vout(nh, "/cam_vanilla");
  ASSERT_TRUE(waitUntil([&] { return vpub.connected(); }, 10.0));
  const SyntheticCamera cam("interiornet", false, 64, 48, 5.0);
  const ros::Time t0 = ros::Time::now();
  for (int i = 0; i < 4; ++i) {
    const SyntheticFrame f = cam.frame(0.5 + i);
    const ros::Time s = t0 + ros::Duration(0.1 * i);
    vpub.publish(imageMsg(f.rgb, header(s)), infoMsg(cam.intrinsics(), header(s)));
    PosePrior prior;
    ASSERT_TRUE(waitUntil([&] { return vout.priorAt(s, &prior); }, 10.0)) << rosout.dump();
    EXPECT_EQ(prior.source, PosePrior::SOURCE_NONE);
    EXPECT_TRUE(std::isnan(prior.pitch));
    OutputCollector::Depth depth;
    ASSERT_TRUE(waitUntil([&] { return vout.depthAt(s, &depth) != nullptr; }, 10.0));
    EXPECT_EQ(depth.image->encoding, "32FC1");
  }
  const DiagStatus vd = diag.next(vnode);
  // Not ERROR: OK while frames arrive, WARN ("no depth published recently") once the next update
  // comes after the last frame, which depends on timing (seen on an idle machine).
  EXPECT_LT(vd.level, 2) << vd.message;
  EXPECT_EQ(vd.str("pose_source"), "none (RGB-only model)");
  EXPECT_EQ(vd.num("frames_published"), 4);
  // Said once, not per frame.
  EXPECT_EQ(rosout.count({"takes no pose (RGB-only): running without a pose"}), 1) << rosout.dump();

  for (std::size_t i = 0; i < inputs.size(); ++i) {
    EXPECT_EQ(inputs[i].getNumSubscribers(), 0u) << cases[i].ns;
    EXPECT_EQ(outputs[i]->depthCount(), 0u) << cases[i].ns;
    EXPECT_EQ(diag.get(cases[i].ns + "/pose_aware_depth").level, 2) << cases[i].ns;  // still loaded, still ERROR
  }
  ros::V_string nodes;
  ASSERT_TRUE(ros::master::getNodes(nodes));
  EXPECT_NE(std::find(nodes.begin(), nodes.end(), "/shared_manager"), nodes.end());
}

}  // namespace
}  // namespace pose_aware_depth

int main(int argc, char** argv) {
  return pose_aware_depth::test::runRostest(argc, argv, "test_nodelet_model_error");
}
