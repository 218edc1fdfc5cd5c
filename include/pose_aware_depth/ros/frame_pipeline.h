#pragma once
// The per-frame pipeline of the DepthNodelet, free of ROS messages so that `padepth bag-eval` runs
// exactly the same steps offline: pose prior at the image stamp (IMU, tf, fixed or predicted, with the
// staleness policy), the predictor (centre crop, resize, CPP map, forward, resize back) and, on demand,
// the CPP map at the published resolution.
//
// Built only on the layers below (no formula of its own): ImuGravityEstimator for IMU gravity,
// poseFromGravityAlignedTransforms for tf, DepthPredictor / PoseRegressor for the networks, the core
// CppEncoder for the published CPP map (a ceiling override goes to the predictor's encoder).
//
// Frames and units: CONVENTIONS.md. Stamps are ros::Time (header stamps; simulated time is fine).
// Pitch and roll in radians, heights in metres, ages in seconds, timeouts in seconds of wall time.
//
// Threads: process() and estimatePose() are for one thread (the nodelet's worker; not reentrant);
// addImu() may run concurrently with them from another thread (the IMU callback).
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <ros/time.h>

#include "pose_aware_depth/core/geometry/camera_model.h"
#include "pose_aware_depth/core/geometry/camera_pose.h"
#include "pose_aware_depth/core/geometry/imu_gravity_estimator.h"
#include "pose_aware_depth/core/outputs/depth_confidence.h"
#include "pose_aware_depth/core/floor/floor_alignment.h"
#include "pose_aware_depth/core/floor/floor_scale_guard.h"
#include "pose_aware_depth/core/floor/pose_self_check.h"
#include "pose_aware_depth/inference/depth_predictor.h"
#include "pose_aware_depth/ros/tf_lookup.h"

namespace pose_aware_depth {

class CppEncoder;
class PoseRegressor;

/// Where pitch and roll come from (ROS parameter `pose_source`).
enum class PoseSourceKind { kImu, kTf, kFixed, kPredicted };
/// Where the height comes from (`height_source`); kPredicted only with pose_source predicted.
enum class HeightSourceKind { kTf, kFixed, kPredicted };
/// What a pose older than max_pose_age (or a failed lookup after an earlier success) leads to.
enum class StalePolicy { kSkip, kLast, kFixed };

const char* poseSourceName(PoseSourceKind k);      ///< "imu", "tf", "fixed", "predicted"
const char* heightSourceName(HeightSourceKind k);  ///< "tf", "fixed", "predicted"
const char* stalePolicyName(StalePolicy p);        ///< "skip", "last", "fixed"
/// Parse the parameter values; InputError naming `param` and the accepted values otherwise.
PoseSourceKind parsePoseSource(const std::string& value, const std::string& param = "pose_source");
/// "" (or "auto") picks the natural one: tf for imu and tf, fixed for fixed, predicted for predicted.
HeightSourceKind parseHeightSource(const std::string& value, PoseSourceKind pose_source,
                                   const std::string& param = "height_source");
StalePolicy parseStalePolicy(const std::string& value, const std::string& param = "on_stale_pose");
/// "input" or "model".
OutputResolution parseOutputResolution(const std::string& value, const std::string& param = "output_resolution");

/// The fixed pose's height when none is configured (fixed_height_m): the nodelet's and the offline
/// tools' one default, a camera at a person's eye height (the paper's restricted set: 1.45-1.55 m).
constexpr double kDefaultFixedHeightM = 1.5;

struct PosePolicy {
  PoseSourceKind source = PoseSourceKind::kImu;
  HeightSourceKind height_source = HeightSourceKind::kTf;
  std::string gravity_frame = "odom";           ///< z up; g = its -z axis in the camera frame
  std::string floor_frame = "base_footprint";   ///< z = 0 on the floor; h = camera origin's z in it
  double max_pose_age_s = 0.2;   ///< s; an older pose is stale
  StalePolicy on_stale = StalePolicy::kSkip;
  /// pose_source fixed, height_source fixed and on_stale_pose fixed: level (pitch 90 deg, roll 0) at
  /// kDefaultFixedHeightM unless configured.
  CameraPose fixed{1.5707963267948966, 0.0, kDefaultFixedHeightM};
  double tf_timeout_s = 0.05;    ///< s (wall) to wait for tf at the image stamp
  double imu_wait_s = 0.05;      ///< s (wall) to wait for IMU samples to reach the image stamp; 0 offline
  bool imu_use_orientation = true;  ///< false: ignore Imu.orientation, always run the filter

  /// Throws InputError naming the parameter (non-finite or negative ages / timeouts, fixed pose out of
  /// range, empty frames where they are needed, height_source predicted without pose_source predicted).
  void validate() const;
};

struct FramePipelineConfig {
  std::string model_path;        ///< TorchScript depth model with its contract
  std::string pose_model_path;   ///< pose regressor; needed for pose_source predicted only
  std::string device = "cpu";    ///< where the depth model runs: cpu | cuda | cuda:N (CUDA LibTorch only)
  /// CPP ceiling C (m). NaN or <= 0: the model's contract (what it was trained with).
  double ceiling_m = std::numeric_limits<double>::quiet_NaN();
  OutputResolution output_resolution = OutputResolution::kInput;
  /// Floor alignment (floor_alignment.h) of the prediction to the pose prior's floor: "auto" (floor
  /// for relative models, none for metric ones), "none", "floor", "floor_scale" (metric models only:
  /// the floor's scale correction where floor_scale_guard accepts the fit; weak frames hold a recent
  /// pooled correction or keep the model's own scale). A relative model with "none" or "floor_scale"
  /// is refused.
  std::string align = "auto";
  double align_smoothing_s = 1.0;  ///< time constant of the alignment's pooling, s (0: none)
  std::string align_pooling = "lowpass";  ///< "lowpass" or "median" (alignment_filter.h)
  FloorScaleGuard floor_scale_guard;      ///< align floor_scale
  /// Real ceiling height above the floor, m, for aligning on ceiling pixels too; <= 0: floor only.
  double align_ceiling_m = 0.0;
  /// Offline scoring only (`padepth bag-eval --align median|lsq`): accept align "none" for a relative
  /// model, whose depth is then the unaligned 1 / raw or raw (meaningless until the caller aligns
  /// FrameResult::model_raw, e.g. with an oracle alignment from ground truth). Never for the nodelet.
  bool allow_unaligned_relative = false;
  /// Self-check of the pose prior against the predicted floor (pose_self_check.h), on every frame
  /// that uses a prior. The texts' names (height_name, height_fix, angle_fix) are set from the pose
  /// policy (which parameter or tf the prior came from).
  bool pose_check = false;
  PoseCheckOptions pose_check_options;
  FloorObservationOptions floor_observation;
  /// Pixels whose confidence (depth_confidence.h) is below this are published as NaN; 0: off.
  double min_confidence = 0.0;
  /// Confidence also from a second forward on the mirrored image (doubles the network cost).
  bool confidence_flip = false;
  DepthConfidenceOptions confidence;  ///< its depth range is set from the model's contract
  PosePolicy pose;
  ImuGravityEstimatorParams imu;
};

/// The part of the pose policy that may change while the pipeline runs (the nodelet's
/// dynamic_reconfigure parameters fixed_pitch_deg, fixed_roll_deg, fixed_height_m, on_stale_pose,
/// max_pose_age). Units as in PosePolicy: radians, metres, seconds.
struct PoseTunables {
  CameraPose fixed;
  StalePolicy on_stale = StalePolicy::kSkip;
  double max_pose_age_s = 0.2;
  /// The values of `policy`.
  static PoseTunables of(const PosePolicy& policy);
};

/// Values of PosePrior.msg's source fields (same numbers).
enum class PriorSource : std::uint8_t { kImu = 0, kTf = 1, kFixed = 2, kPredicted = 3, kNone = 4 };

/// The content of a PosePrior message (header aside).
struct PosePriorInfo {
  double pitch = std::numeric_limits<double>::quiet_NaN();   ///< rad; NaN when no pose was used
  double roll = std::numeric_limits<double>::quiet_NaN();    ///< rad
  double height = std::numeric_limits<double>::quiet_NaN();  ///< m
  PriorSource source = PriorSource::kNone;
  PriorSource height_source = PriorSource::kNone;
  double age_s = 0.0;         ///< image stamp minus the stamp of the newest data the pose used, >= 0
  bool stale = false;         ///< age > max_pose_age (or the source failed): on_stale_pose decided
  bool outside_room = false;  ///< height outside (0, ceiling): the CPP used its fallback values
};

/// One frame in: rectified colour, its intrinsics, the header stamp and optical frame.
struct FrameInput {
  cv::Mat rgb;                  ///< CV_8UC3, R, G, B, at intrinsics' size (read only)
  CameraIntrinsics intrinsics;  ///< validated (ros_conv::intrinsicsFromCameraInfo)
  ros::Time stamp;
  std::string frame_id;         ///< the camera optical frame (tf lookups use it)
};

enum class FrameOutcome {
  kDepth,            ///< depth (and the prior) produced
  kWaitingForPose,   ///< no pose has been available yet: no depth
  kSkippedStale,     ///< pose stale or lookup failed, on_stale_pose skip: no depth
};

/// A pose source problem worth a throttled warning (the frame may still have been processed).
struct PoseIssue {
  std::string kind;  ///< stable key for throttling and counters, e.g. "missing_tf", "imu_rejected"
  std::string what;  ///< e.g. "no transform odom <- camera_optical at t = 12.3: <tf2's reason>"
  std::string fix;   ///< e.g. "publish odom -> ... (robot_state_publisher / odometry)"
  bool empty() const { return kind.empty(); }
};

/// What the floor alignment did on a frame (FrameResult::align).
struct FrameAlignmentInfo {
  bool active = false;     ///< the pipeline aligns (align floor, or auto with a relative model)
  bool fitted = false;     ///< this frame's fit was accepted (else refused: reason)
  bool held = false;       ///< refused, but the filtered alignment of a recent frame was used
  double scale = 1.0;      ///< alignment used (filtered), see depth_output.h for units
  double shift = 0.0;
  double frame_scale = std::numeric_limits<double>::quiet_NaN();  ///< this frame's own fit
  int support = 0;         ///< supporting floor pixels of this frame's fit
  int band_support = 0;    ///< pixels within the fit's band, plane test or not
  int candidates = 0;
  std::string fit;         ///< "ok" or the refusal kind (floorRefusalName)
  std::string floor_scale; ///< align floor_scale: the guard's verdict (floorScaleVerdictName)
  cv::Mat support_mask;    ///< CV_8UC1 at the model's size when the pipeline keeps it (confidence)
  double residual_m = std::numeric_limits<double>::quiet_NaN();
  std::string reason;      ///< why the fit was refused
};

struct FrameResult {
  FrameOutcome outcome = FrameOutcome::kWaitingForPose;
  cv::Mat depth;                ///< CV_32FC1 m, NaN invalid, at `intrinsics` (kDepth only)
  CameraIntrinsics intrinsics;  ///< of depth and cpp_map: input or model resolution
  PosePriorInfo prior;
  cv::Mat cpp_map;              ///< CV_32FC1 at `intrinsics` when requested and a pose was used
  std::string pose_status;      ///< one line for diagnostics, e.g. "ok (imu, age 0.000 s)"
  PoseIssue issue;              ///< set when the pose source reported a problem this frame
  bool size_changed = false;    ///< the input size differs from the previous frame's (caches rebuilt)
  double pose_ms = 0.0;         ///< time spent finding the pose (includes tf / IMU waits)
  double predict_ms = 0.0;      ///< time spent in the predictor (preprocessing, forward, resize back)
  double cpp_ms = 0.0;          ///< time spent on the published CPP map
  FrameAlignmentInfo align;     ///< floor alignment of this frame (align.active false: none)
  /// The network's output at the model's size in the contract's output kind (kDepth only; before
  /// any alignment), and where the input landed in it: what an evaluation re-aligns or scores
  /// unaligned (dataset_evaluation.h, alignedDepth).
  cv::Mat model_raw;
  ModelGeometry geometry;
  /// Pose self-check: this frame's floor observation and the window's report (pose_check_active
  /// false: no check ran, e.g. no prior this frame or pose_check off).
  bool pose_check_active = false;
  FloorObservation floor_observation;
  PoseCheckReport pose_check;
  /// CV_32FC1 in [0, 1] at `intrinsics` when asked for (want_confidence) or min_confidence > 0.
  cv::Mat confidence;
  int confidence_blanked = 0;   ///< finite depth pixels set to NaN by min_confidence
  double confidence_ms = 0.0;   ///< time for the confidence (with the flipped forward, if on)
};

/// The pose part of one frame (FramePoseSource::estimate).
struct PoseStep {
  /// kDepth: `pose` is to be used (fresh, or stale with on_stale_pose last / fixed); otherwise no
  /// pose this frame (waiting for the first one, or stale with on_stale_pose skip).
  FrameOutcome outcome = FrameOutcome::kWaitingForPose;
  CameraPose pose;         ///< valid when outcome is kDepth
  PosePriorInfo prior;     ///< pitch, roll, height set when outcome is kDepth; source, age, stale always
  std::string status;      ///< one line, as FrameResult::pose_status
  PoseIssue issue;         ///< set when the pose source reported a problem this frame
  double pose_ms = 0.0;    ///< time spent (includes tf / IMU waits)
};

/// The per-frame pose prior of the nodelet: pose source (imu / tf / fixed / predicted), height source
/// and the staleness policy, with the state they keep between frames (IMU estimate, camera <- IMU
/// mounting, last pose). FramePipeline runs it before the predictor; `padepth bag-to-dataset` runs it
/// alone, so a dataset made from a bag carries exactly the prior the nodelet would give at run time.
/// Threads as FramePipeline: estimate() from one thread, addImu() from any.
class FramePoseSource {
 public:
  /// `policy` as validated by PosePolicy::validate() (frames without a leading '/'). `regressor`
  /// (not owned, may be null) is needed for pose_source predicted only: InputError without it.
  FramePoseSource(const PosePolicy& policy, const ImuGravityEstimatorParams& imu, PoseRegressor* regressor);
  const PosePolicy& policy() const { return policy_; }
  bool needsImu() const { return policy_.source == PoseSourceKind::kImu; }
  bool needsTf() const;
  ImuAddResult addImu(const ImuMeasurement& sample, const std::string& imu_frame);
  ImuGravityStatus imuStatus() const { return imu_.status(); }
  void resetImu() { imu_.reset(); }
  /// The live-tunable part of the policy (dynamic_reconfigure), already validated by the caller; call
  /// from the estimate() thread between frames.
  void setTunables(const PoseTunables& t) {
    policy_.fixed = t.fixed;
    policy_.on_stale = t.on_stale;
    policy_.max_pose_age_s = t.max_pose_age_s;
  }
  /// The pose for one frame (rgb is read by pose_source predicted only). tf may be null when
  /// needsTf() is false.
  PoseStep estimate(const FrameInput& in, const TfLookup* tf);

 private:
  struct RawPose;
  RawPose lookupPose(const FrameInput& in, const TfLookup* tf);
  bool heightAt(const FrameInput& in, const TfLookup* tf, double* height, double* age, PoseIssue* issue);
  bool updateCameraFromImu(const FrameInput& in, const TfLookup* tf, PoseIssue* issue);
  void waitForImu(const ros::Time& stamp);

  PosePolicy policy_;
  PoseRegressor* regressor_ = nullptr;

  ImuGravityEstimator imu_;
  mutable std::mutex imu_mutex_;
  std::condition_variable imu_cv_;
  std::string imu_frame_;
  double imu_newest_s_ = -std::numeric_limits<double>::infinity();
  bool have_camera_from_imu_ = false;
  std::string camera_from_imu_pair_;  // "camera<-imu" the rotation was looked up for

  // The most recent pose any source delivered (for on_stale_pose last).
  bool have_last_ = false;
  CameraPose last_pose_;
  PriorSource last_source_ = PriorSource::kNone;
  PriorSource last_height_source_ = PriorSource::kNone;
  ros::Time last_data_stamp_;
};

class FramePipeline {
 public:
  /// Loads the model(s) and checks the configuration: ModelLoadError (naming the path and the reason)
  /// for a missing, corrupt or contract-less model; InputError naming the parameter for a bad setting
  /// (e.g. pose_source predicted without pose_model_path).
  explicit FramePipeline(const FramePipelineConfig& config);
  ~FramePipeline();
  FramePipeline(const FramePipeline&) = delete;
  FramePipeline& operator=(const FramePipeline&) = delete;

  const FramePipelineConfig& config() const { return config_; }
  DepthPredictor& predictor() { return *predictor_; }
  /// False for RGB-only models: the model takes no pose.
  bool usesPose() const;
  /// True when the pose prior is looked up: the model takes it, or the floor alignment needs it.
  bool needsPrior() const { return usesPose() || prior_at_start_; }
  /// True when predictions are aligned to the prior's floor (align floor, or auto and relative).
  bool aligning() const { return aligning_.load(); }
  /// The CPP ceiling in use (contract or override), m.
  double ceiling() const { return ceiling_m_; }
  /// True when the ceiling override differs from the contract's.
  bool ceilingOverridden() const { return ceiling_override_; }
  /// Whether IMU samples are consumed (pose_source imu).
  bool needsImu() const { return pose_->needsImu() && needsPrior(); }
  /// Whether tf is consulted (tf source, tf height, or the camera <- imu rotation).
  bool needsTf() const;

  /// Feeds one IMU sample measured in frame `imu_frame` (the Imu header's frame_id). Thread-safe.
  ImuAddResult addImu(const ImuMeasurement& sample, const std::string& imu_frame);
  ImuGravityStatus imuStatus() const { return pose_->imuStatus(); }
  /// Forgets the IMU estimate (e.g. when the clock jumped backwards).
  void resetImu() { pose_->resetImu(); }

  /// Replaces the tunable part of the pose policy. Thread-safe (any thread, e.g. a dynamic_reconfigure
  /// callback while the worker is inside process()): the values are checked here (InputError naming
  /// the parameter; nothing changes then) and take effect from the next process() call on, a frame
  /// never sees half of an update.
  void setPoseTunables(const PoseTunables& t);
  /// The tunables in use, or pending for the next frame. Thread-safe.
  PoseTunables poseTunables() const;

  /// Runs one frame. tf may be null when needsTf() is false. want_cpp_map: also compute the CPP map at
  /// the published resolution. Throws InputError only for a frame the predictor cannot take (which
  /// the callers' checks should have caught); pose problems are reported in the result.
  FrameResult process(const FrameInput& in, const TfLookup* tf, bool want_cpp_map, bool want_confidence = false);

  /// Live-tunable settings (dynamic_reconfigure). Thread-safe like setPoseTunables: checked here
  /// (InputError naming the parameter; nothing changes then), in effect from the next frame on.
  void setAlignSmoothing(double smoothing_s);
  double alignSmoothing() const;
  /// align: "auto", "none" or "floor". Refused (InputError) where it would need a pose prior the
  /// pipeline does not look up (an RGB-only metric model started without alignment), or where it
  /// leaves a relative model without a scale (none).
  void setAlign(const std::string& align);
  std::string align() const;
  void setMinConfidence(double min_confidence);
  double minConfidence() const { return min_confidence_.load(); }
  /// floor_scale's guard: the share of the image [0, 1] that must support a fit (InputError naming
  /// floor_scale_min_support otherwise).
  void setFloorScaleMinSupport(double share);
  double floorScaleMinSupport() const { return floor_scale_min_support_.load(); }

 private:
  void alignToPrior(DepthPrediction* pred, const CameraPose& prior, double stamp_s, FrameAlignmentInfo* info);
  /// Whether `align` turns the floor alignment on for this model; InputError for an unknown value or
  /// one the model's output kind cannot take.
  bool alignOn(const std::string& align, bool at_start) const;
  void checkPose(const DepthPrediction& pred, const CameraPose& prior, double stamp_s, FrameResult* r);
  void addConfidence(const FrameInput& in, const DepthPrediction& pred, const CameraPose* prior,
                     const DepthAlignment* alignment, FrameResult* r);

  FramePipelineConfig config_;
  // setPoseTunables() stores here; process() copies them into config_.pose at its start.
  mutable std::mutex tunables_mutex_;
  PoseTunables tunables_;
  bool tunables_pending_ = false;
  double align_smoothing_pending_ = -1.0;  // >= 0: a new align_smoothing_s for the next frame
  std::atomic<double> min_confidence_{0.0};
  std::atomic<double> floor_scale_min_support_{0.0};  // set from config_ at start, then live
  std::unique_ptr<DepthPredictor> predictor_;
  std::unique_ptr<PoseRegressor> regressor_;
  std::unique_ptr<FramePoseSource> pose_;
  double ceiling_m_ = 3.0;
  bool ceiling_override_ = false;
  std::atomic<bool> aligning_{false};
  bool floor_scale_ = false;       // align floor_scale (worker thread only, like config_.align)
  bool keep_support_mask_ = false; // the confidence's floor-residual factor wants the fit's support
  bool prior_at_start_ = false;  // aligning at construction: the prior is looked up for good
  std::string align_pending_;    // non-empty: a new align for the next frame (under tunables_mutex_)
  std::unique_ptr<AlignmentFilter> align_filter_;
  std::unique_ptr<PoseSelfCheck> pose_check_;

  std::unique_ptr<CppEncoder> cpp_encoder_;  // for the published CPP map, rebuilt when intrinsics change
  int last_width_ = 0;
  int last_height_ = 0;
};

}  // namespace pose_aware_depth
