#pragma once
// pose_aware_depth/DepthNodelet: rectified colour image + camera_info + IMU or tf gravity -> camera
// pose prior (pitch, roll, height) -> CPP map -> TorchScript depth network -> depth/image.
// Topics, parameters and required tf: docs/NODES.md, "DepthNodelet". The per-frame work is FramePipeline
// (frame_pipeline.h), shared with `padepth bag-eval`; this class is the ROS shell around it:
// parameters, lazy subscriptions, a one-slot latest-frame hand-off to a worker thread, publishing,
// throttled warnings and diagnostics.
//
// Compressed colour input (parameter image_transport: compressed) is subscribed here, not through an
// image_transport plugin (Debian ships none): <image>/compressed + camera_info paired by exact stamp,
// decoded on the worker (ros_conv::rgbFromCompressed), so a dropped frame costs no decode.
// dynamic_reconfigure (cfg/DepthNodelet.cfg) changes the fixed pose, the staleness policy and the
// output rate limit of the running nodelet; see reconfigureCb.
//
// Threads: ROS callbacks (image, IMU, connect, diagnostics timer, reconfigure) run on the manager's threads and
// never block (the image callback only stores the frame in the slot); the worker thread takes the
// newest frame, waits briefly for tf / IMU at its stamp, runs the pipeline and publishes.
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <boost/thread/recursive_mutex.hpp>
#include <diagnostic_updater/diagnostic_updater.h>
#include <image_transport/image_transport.h>
#include <message_filters/subscriber.h>
#include <message_filters/time_synchronizer.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include "pose_aware_depth/ros/depth_outputs.h"
#include "pose_aware_depth/ros/frame_pipeline.h"
#include "pose_aware_depth/ros/latest_slot.h"

namespace tf2_ros {
class Buffer;
class TransformListener;
}
namespace dynamic_reconfigure {
template <class ConfigType>
class Server;
}

namespace pose_aware_depth {

class DepthNodeletConfig;  // generated from cfg/DepthNodelet.cfg

class DepthNodelet : public nodelet::Nodelet {
 public:
  DepthNodelet() = default;
  ~DepthNodelet() override;

 private:
  struct Frame {
    sensor_msgs::ImageConstPtr image;                 ///< raw input, or
    sensor_msgs::CompressedImageConstPtr compressed;  ///< compressed input (decoded on the worker)
    sensor_msgs::CameraInfoConstPtr info;
    ros::WallTime received;
  };

  void onInit() override;
  bool readParameters(FramePipelineConfig* config);
  void connectCb();
  void cameraCb(const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info);
  void compressedCb(const sensor_msgs::CompressedImageConstPtr& image,
                    const sensor_msgs::CameraInfoConstPtr& info);
  /// Stamps that go back by more than this (s) on the image or IMU topic are a jump in time (a looped
  /// bag, a restarted clock): the tf buffer and the IMU filter are cleared once, and said once.
  static constexpr double kTimeJumpS = 1.0;
  void noteStamp(const ros::Time& stamp, ros::Time* newest, const std::string& topic);
  void imuCb(const sensor_msgs::ImuConstPtr& msg);
  /// dynamic_reconfigure: hands the pose values to the pipeline (a rejected value is put back in
  /// `config`, so the server reports what is in use) and sets the rate limit.
  void reconfigureCb(DepthNodeletConfig& config, uint32_t level);
  void workerLoop();
  void processFrame(const Frame& frame);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnosticsTimerCb(const ros::WallTimerEvent&);
  /// One warning per `kind` per warn_period: "<topic>: <what>. Fix: <fix>", and counts it.
  void warnInput(const std::string& kind, const std::string& topic, const std::string& what, const std::string& fix);
  bool anyOutputSubscribed() const;

  // Configuration.
  FramePipelineConfig config_;
  std::string init_error_;  // non-empty: not running (model or parameter error), diagnostics say ERROR
  int num_threads_ = 0;
  int queue_size_ = 5;
  int imu_queue_size_ = 400;
  bool publish_cpp_map_ = true;
  double warn_period_s_ = 5.0;
  std::string image_topic_, info_topic_, imu_topic_;
  bool compressed_input_ = false;  // image_transport: compressed (our own subscription)
  std::string compressed_topic_;   // <image>/compressed
  /// Most frames per second the worker starts (wall time); 0 = unlimited. Set by reconfigureCb.
  std::atomic<double> max_output_rate_{0.0};

  std::unique_ptr<FramePipeline> pipeline_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<TfLookup> tf_lookup_;

  // ROS I/O. connect_mutex_ guards the subscribers and the advertise step (connectCb must not run
  // before every publisher exists).
  std::mutex connect_mutex_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraSubscriber sub_camera_;
  message_filters::Subscriber<sensor_msgs::CompressedImage> sub_compressed_;
  message_filters::Subscriber<sensor_msgs::CameraInfo> sub_compressed_info_;
  std::unique_ptr<message_filters::TimeSynchronizer<sensor_msgs::CompressedImage, sensor_msgs::CameraInfo>>
      compressed_sync_;
  ros::Subscriber sub_imu_;
  image_transport::CameraPublisher pub_depth_;
  image_transport::Publisher pub_cpp_;
  image_transport::Publisher pub_confidence_;  // depth/confidence, 32FC1 in [0, 1]
  ros::Publisher pub_prior_;
  ros::Publisher pub_pose_check_;  // ~pose_check, latched
  DepthOutputs outputs_;  // depth/colorized, depth/rgb, depth/obstacles, scan, the level frame
  std::atomic<bool> subscribed_{false};
  std::string subscribe_error_;  // set (under connect_mutex_) when the input transport cannot be loaded
  /// When the not-running nodelet last repeated init_error_ to a new output subscriber (under
  /// connect_mutex_). Per instance: a THROTTLE macro would be shared by every nodelet in the manager.
  ros::WallTime init_error_said_;

  // Declared after pipeline_: destroyed (and so stops calling reconfigureCb) before it.
  boost::recursive_mutex reconfigure_mutex_;  // dynamic_reconfigure::Server takes a boost mutex
  std::unique_ptr<dynamic_reconfigure::Server<DepthNodeletConfig>> reconfigure_;

  // Worker.
  LatestSlot<Frame> slot_;
  std::thread worker_;
  std::atomic<bool> stop_{false};

  // Diagnostics.
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diag_timer_;
  mutable std::mutex stats_mutex_;
  struct Stats {
    std::uint64_t received = 0, processed = 0, published = 0;
    std::uint64_t frames_waiting = 0, skipped_stale = 0, stale_used = 0, errors = 0;
    std::uint64_t imu_received = 0, imu_rejected = 0;
    std::uint64_t size_changes = 0;
    std::map<std::string, std::uint64_t> input_problems;  // kind -> count (every warned input problem)
    std::map<std::string, std::string> last_problem;      // kind -> its last message (the summary names it)
    double predict_ms_sum = 0.0, overhead_ms_sum = 0.0, latency_ms_sum = 0.0;
    std::uint64_t timed = 0;
    double last_predict_ms = 0.0;
    std::string pose_status = "no frame yet";
    double pose_age_s = 0.0;
    bool waiting_for_pose = true;
    int last_width = 0, last_height = 0;
    FrameAlignmentInfo align;                      // the last frame's floor alignment
    std::uint64_t align_refused = 0, align_held = 0;
    bool pose_check_active = false;                // the last frame ran the pose self-check
    PoseCheckReport pose_check;                    // its window's report
    std::uint64_t pose_check_warn_frames = 0;      // frames whose report was ready and not ok
    std::uint64_t confidence_published = 0;
    std::uint64_t confidence_blanked_px = 0;       // depth pixels set to NaN by min_confidence, in all
    double confidence_ms_last = 0.0;
  } stats_;
  // Rates between diagnostics updates.
  ros::WallTime rate_time_;
  std::uint64_t rate_received_ = 0, rate_published_ = 0, rate_timed_ = 0;
  double rate_predict_sum_ = 0.0, rate_overhead_sum_ = 0.0, rate_latency_sum_ = 0.0;
  std::map<std::string, std::uint64_t> rate_problems_;  // problem counts by kind at the last update
  /// Newest IMU stamp: a jump back beyond kTimeJumpS (a bag loop) clears tf and the IMU state once.
  ros::Time last_imu_stamp_;
  ros::Time last_image_stamp_;

  std::mutex warn_mutex_;
  std::map<std::string, ros::WallTime> last_warn_;
};

}  // namespace pose_aware_depth
