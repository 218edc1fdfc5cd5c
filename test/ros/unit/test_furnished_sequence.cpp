// `padepth synth-bag --scenes furniture` and the synthetic camera's `scenes` parameter through the
// class they share (SensorSequence): a trajectory through a furnished room (catalogue written here,
// boxes of every role), rendered by the furnished renderer, clear of every piece, its dataset folder
// crediting the models; unknown scene words and missing catalogues are errors naming the fix.
#include <gtest/gtest.h>

#include <cstdlib>

#include "../../core/furniture/furniture_fixtures.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/furniture/furnished_scenes.h"
#include "pose_aware_depth/core/synth/trajectory.h"
#include "pose_aware_depth/ros/sensor_sequence.h"
#include "pose_aware_depth/ros/sequence_bag.h"

namespace pose_aware_depth {
namespace {

using namespace furniture_test;

TEST(FurnishedSequence, BagThroughAFurnishedRoomClearOfEveryPiece) {
  const std::string dir = scratch("ros_sequence");
  writeBoxCatalogue(dir + "/boxes.sh3f", roomSpecs());
  SequenceBagParams p;
  p.scenes = "furniture";
  p.furniture_dir = dir;
  p.seconds = 2.0;
  p.rate_hz = 4.0;
  p.width = 64;
  p.height = 48;
  p.seed = 3;
  p.scene_id = 1;
  p.dataset_dir = dir + "/ds";
  ASSERT_EQ(::setenv("PADEPTH_FURNITURE_CACHE", "off", 1), 0);
  const SensorSequence seq(p);
  ASSERT_NE(seq.furnished(), nullptr);
  ASSERT_NE(seq.furnishedRoom(), nullptr);
  const FurnishedRoom& room = seq.furnishedRoom()->room();
  EXPECT_GT(room.pieces.size(), 5u);
  // The trajectory keeps clear of every piece's box (it was planned in the room's proxy).
  const Trajectory& t = seq.trajectory();
  for (double s = 0.0; s <= t.duration(); s += 0.05) {
    const Eigen::Vector3d c = t.at(s).position;
    for (const PlacedPiece& piece : room.pieces) {
      if (seq.furnished()->library().models[static_cast<std::size_t>(piece.model)].role == FurnitureRole::kRug) continue;
      EXPECT_GT(piece.bounds.exteriorDistance(c), 0.2) << "t = " << s;
    }
  }
  // A frame is the furnished renderer's frame of that pose.
  const SensorSequence::Frame f = seq.frame(2);
  RenderOptions ro;
  ro.threads = p.threads;
  ro.noise_sigma = p.image_noise_sigma;
  ro.frame_id = 2;
  const RenderedFrame direct = seq.furnished()->render(*seq.furnishedRoom(), seq.intrinsics(), f.record.T_world_cam, ro);
  EXPECT_EQ(cv::countNonZero(cv::Mat(f.rendered.rgb != direct.rgb).reshape(1)), 0);

  const SequenceBagSummary sum = writeSequenceBag(p, dir + "/run.bag");
  EXPECT_EQ(sum.frames, 8);
  const DatasetReader ds(p.dataset_dir);
  EXPECT_EQ(ds.size(), 8u);
  EXPECT_EQ(ds.meta()["scene_source"], "furniture");
  EXPECT_GE(ds.meta()["furniture"]["models_used"].size(), 5u);
  EXPECT_EQ(ds.meta()["furniture"]["models_used"][0]["creator"], "Tester");
}

TEST(FurnishedSequence, BadScenesAndMissingCataloguesAreErrors) {
  SequenceBagParams p;
  p.scenes = "kitchens";
  EXPECT_THROW(p.validate(), InputError);
  p.scenes = "furniture";
  p.furniture_density = 5.0;
  EXPECT_THROW(p.validate(), InputError);
  p.furniture_density = 1.0;
  p.furniture_dir = scratch("ros_no_catalogues");
  try {
    SensorSequence seq(p);
    ADD_FAILURE() << "a furnished sequence without catalogues";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sweethome3d-furniture"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pose_aware_depth
