// The nodelet's diagnostics summary names the dominant problem (problem_causes.h). Issue 32, item 10:
// with every frame rejected it said "no depth published recently: ok"; a model whose output shape
// changed after loading showed as "waiting for pose: no frame yet" with 60 processing errors; NaN IMU
// samples read as "a gap in the IMU data". Here the counts of those runs (by the nodelet's problem
// kinds) give the cause in words, with its count and last message.
#include <gtest/gtest.h>

#include "pose_aware_depth/ros/problem_causes.h"

namespace pose_aware_depth {
namespace {

TEST(ProblemCauses, TheMostFrequentRecentCauseIsNamed) {
  // Every frame rejected (bad encoding): input rejected, not "ok".
  DominantCause c = dominantCause({{"bad_image", 40}, {"waiting_for_pose", 0}}, {},
                                  {{"bad_image", "encoding 'yuv422' is not supported"}});
  EXPECT_EQ(c.cause, "input rejected");
  EXPECT_EQ(c.count, 40u);
  EXPECT_EQ(c.text(), "input rejected (40 since the last update: encoding 'yuv422' is not supported)");
  // A model whose output changed shape: 60 processing errors outweigh the initial "waiting".
  c = dominantCause({{"processing_error", 60}, {"waiting_for_pose", 1}}, {},
                    {{"processing_error", "frame not processed: model 'm.pt': forward returned a float tensor of "
                                          "shape [1, 2, 24, 32]"}});
  EXPECT_EQ(c.cause, "model output invalid");
  EXPECT_NE(c.text().find("forward returned"), std::string::npos) << c.text();
  // NaN IMU samples: the samples, not a gap.
  c = dominantCause({{"imu_non_finite", 200}, {"waiting_for_pose", 15}}, {}, {});
  EXPECT_EQ(c.cause, "IMU sample invalid");
  // Only what happened since the previous update counts: an old burst does not hide a new cause.
  c = dominantCause({{"bad_image", 500}, {"pose_stale", 30}}, {{"bad_image", 500}, {"pose_stale", 10}}, {});
  EXPECT_EQ(c.cause, "pose stale");
  EXPECT_EQ(c.count, 20u);
  // Kinds that stop no frame are not causes; nothing new, no cause.
  EXPECT_EQ(dominantCause({{"distortion", 9}, {"time_jump", 2}}, {}, {}).cause, "");
  EXPECT_EQ(dominantCause({{"bad_image", 3}}, {{"bad_image", 3}}, {}).text(), "");
  // Kinds of one cause add up.
  c = dominantCause({{"bad_image", 3}, {"bad_camera_info", 4}, {"imu_non_finite", 6}}, {}, {});
  EXPECT_EQ(c.cause, "input rejected");
  EXPECT_EQ(c.count, 7u);
  EXPECT_EQ(problemCause("align_refused"), "floor alignment refused");
  EXPECT_EQ(problemCause("waiting_for_pose"), "waiting for pose");
}

}  // namespace
}  // namespace pose_aware_depth
