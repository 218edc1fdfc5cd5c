#pragma once
// The sensor stream of a generated sequence (sequence_bag.h describes topics, frames and mounting):
// a trajectory through a generated room, its simulated IMU and the robot's tf, as ROS messages in stamp
// order. One source for both consumers, so a bag and a live run carry the very same data:
//   - writeSequenceBag (`padepth synth-bag`) writes it into a bag;
//   - the synthetic_camera node publishes it in real time (stamps from the wall clock at start).
//
// Stamps: start_stamp_s + k / rate for frames, IMU and tf alike (nanoseconds from integers, so equal
// instants of two streams are equal stamps); tf also at every frame stamp (an exact lookup there).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/data/dataset_io.h"
#include "pose_aware_depth/core/synth/render.h"
#include "pose_aware_depth/ros/sequence_bag.h"

namespace pose_aware_depth {

struct Scene;
class Trajectory;
class FurnishedScenes;
class FurnishedRoomScene;

class SensorSequence {
 public:
  /// Builds the room, the trajectory and the IMU samples of `params` (validated: InputError naming the
  /// parameter). Rendering happens per frame in frame().
  explicit SensorSequence(const SequenceBagParams& params);
  ~SensorSequence();

  const SequenceBagParams& params() const { return params_; }
  const CameraIntrinsics& intrinsics() const { return K_; }
  /// The room the trajectory was planned in (a furnished room's proxy with SequenceBagParams::scenes
  /// = "furniture").
  const Scene& scene() const;
  const Trajectory& trajectory() const;
  /// With scenes = "furniture": the catalogues and the prepared room; null otherwise.
  const FurnishedScenes* furnished() const;
  const FurnishedRoomScene* furnishedRoom() const;
  std::int64_t startNs() const { return start_ns_; }
  std::size_t frameCount() const { return frame_ns_.size(); }
  std::int64_t frameNs(std::size_t k) const { return frame_ns_[k]; }

  /// Moves the whole sequence in time: frame 0 at start_stamp_s (s, > 0), every stamp replanned.
  /// For a live run whose start is known only once the sequence is built. Before any emitUpTo only
  /// (InputError otherwise).
  void setStartStamp(double start_stamp_s);

  /// camera_link -> optical frame and camera_link -> imu_link, stamped at the start (latched topic).
  tf2_msgs::TFMessage staticTransforms() const;

  /// Empty when the camera sees the floor in at least one frame (rays through a grid of pixels of up
  /// to 200 frames spread over the run, furniture in the way included); otherwise a warning naming the
  /// pitch range (and the robot's mount) and the fix. For a mount that looks over the floor all along.
  std::string floorWarning() const;

  struct StreamSinks {
    std::function<void(const tf2_msgs::TFMessage&)> tf;  ///< odom -> base_footprint -> camera_link
    std::function<void(const sensor_msgs::Imu&)> imu;    ///< imu_link, no orientation (REP 145)
  };
  /// Hands every IMU and tf message with a stamp <= limit_ns that was not handed out before to the
  /// sinks, in stamp order (tf first at equal stamps). Returns the last stamp handed out (or the
  /// previous one when there was nothing new).
  std::int64_t emitUpTo(std::int64_t limit_ns, const StreamSinks& sinks);
  /// Stamp of the next IMU or tf message emitUpTo would hand out; INT64_MAX when the stream is over.
  std::int64_t nextStreamNs() const;
  std::int64_t imuEmitted() const { return static_cast<std::int64_t>(next_imu_); }
  std::int64_t tfEmitted() const { return static_cast<std::int64_t>(next_tf_); }

  struct Frame {
    RenderedFrame rendered;              ///< rgb (CV_8UC3, R G B) and depth (z, m, NaN invalid)
    FrameRecord record;                  ///< id k, the true pose
    sensor_msgs::ImagePtr image;         ///< rgb8
    sensor_msgs::CameraInfoPtr info;     ///< same header as image
    sensor_msgs::ImagePtr depth_gt;      ///< 32FC1, same header
  };
  /// Renders frame k (0 <= k < frameCount()) and builds its messages (header seq = k).
  Frame frame(std::size_t k) const;

 private:
  void planStamps();

  SequenceBagParams params_;
  CameraIntrinsics K_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::int64_t start_ns_ = 0;
  std::vector<std::int64_t> frame_ns_;
  std::vector<std::int64_t> tf_ns_;
  std::size_t next_imu_ = 0, next_tf_ = 0;
  std::int64_t last_emitted_ns_ = 0;
};

}  // namespace pose_aware_depth
