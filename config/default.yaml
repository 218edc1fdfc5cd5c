# Default parameters of pose_aware_depth/DepthNodelet (docs/NODES.md explains each one).
# Loaded into the nodelet's private namespace by launch/depth.launch; the launch arguments `model`,
# `pose_model` and `pose_source` override model_path, pose_model_path and pose_source.

# Models. model_path defaults to $(find pose_aware_depth)/models/default_cpp_pda.pt (set by the launch
# file); pose_model_path is needed only for pose_source predicted.
pose_model_path: ""
device: cpu                 # cpu | cuda | cuda:N (CUDA needs a CUDA LibTorch, -DTorch_DIR=...)
num_threads: 0              # LibTorch intra-op threads; 0 = one per core. Process-wide: every nodelet
                            # in one manager shares LibTorch's pool (the last one loaded sets it).

# Pose prior (CONVENTIONS.md: pitch, roll from gravity; height above the floor).
pose_source: imu            # imu | tf | fixed | predicted
height_source: ""           # tf | fixed | predicted; "" = tf for imu/tf, fixed for fixed, predicted for predicted
gravity_frame: odom         # gravity-aligned frame (z up) for pose_source tf
floor_frame: base_footprint # z = 0 on the floor (REP 120) for height_source tf
fixed_pitch_deg: 90.0       # deg, [0, 180]: 90 = looking at the horizon
fixed_roll_deg: 0.0         # deg
fixed_height_m: 1.5         # m above the floor
ceiling_height: 0.0         # m; <= 0: the model's contract (3.0 m for our models)
align: auto                 # auto (floor for relative models, none for metric) | none | floor | floor_scale
align_smoothing_s: 1.0      # s; time constant of the alignment's pooling over time (0: none)
align_pooling: lowpass      # lowpass | median (a robust estimate over the last 3 align_smoothing_s)
align_ceiling_height: 0.0   # m; real ceiling height for the alignment; <= 0: floor only
floor_scale_min_support: 0.08 # align floor_scale: share of the image a floor fit needs before it is applied
pose_check: false           # self-check of the pose prior against the predicted floor (~pose_check);
                            # off: the shipped demonstrator models' floors are too coarse for it
pose_check_window_s: 1.5    # s of image stamps the check's medians cover
pose_check_min_frames: 5    # frames with a visible floor in the window before a verdict
pose_check_max_height_error_m: 0.15  # m; |prior - image| height above this: WARN (metric models)
pose_check_max_pitch_error_deg: 5.0  # deg; |prior - image| pitch above this: WARN
pose_check_max_roll_error_deg: 5.0   # deg; |prior - image| roll above this: WARN
max_pose_age: 0.2           # s; an older pose is stale
on_stale_pose: skip         # skip | last | fixed
tf_timeout: 0.05            # s (wall) the worker waits for tf at the image stamp
imu_wait: 0.05              # s (wall) the worker waits for IMU samples to reach the image stamp

# IMU gravity filter (core ImuGravityEstimator; used when the Imu message carries no orientation).
imu_use_orientation: true   # use Imu.orientation when orientation_covariance[0] != -1
imu_time_constant: 1.5      # s, accelerometer correction time constant
imu_accel_gate_sigma: 0.5   # m/s^2, soft gate on |a| - gravity (.inf disables)
imu_gravity: 9.80665        # m/s^2
imu_history: 5.0            # s of filtered states kept for queries at image stamps
imu_max_gap: 0.5            # s; a longer gap restarts the filter

# Output.
output_resolution: input    # input (the camera's size and K) | model (the network's size, scaled K)
publish_cpp_map: true       # advertise cpp_map (computed only while it has subscribers)
max_output_rate: 0.0        # Hz (wall time) the worker may start frames at; 0 = unlimited
min_confidence: 0.0         # [0, 1]; depth/image pixels with a lower depth/confidence are NaN; 0 = off
confidence_flip: false      # confidence also from a mirrored second forward (doubles the network cost)
confidence_front_scale: 0.6 # confidence factor for predictions in front of the prior's floor; 0 = off
confidence_edge_scale: 0.3  # confidence factor at depth discontinuities (ln z spread, 3x3); 0 = off
confidence_align_support: 0.2 # aligned frames: share of the image supporting the floor fit for full confidence; 0 = off
# Changeable while running (dynamic_reconfigure, cfg/DepthNodelet.cfg): fixed_pitch_deg, fixed_roll_deg,
# fixed_height_m, on_stale_pose, max_pose_age, max_output_rate, align, align_smoothing_s, min_confidence,
# colorized_min_m, colorized_max_m, obstacle_min_height_m, obstacle_max_height_m.
colorized_min_m: 1.0        # m, depth/colorized: turbo's blue end
colorized_max_m: 6.0        # m, depth/colorized: turbo's red end (indoor rooms; up to 10 for the model range)
obstacle_min_height_m: 0.1  # m above the floor: depth/obstacles and scan keep points from here ...
obstacle_max_height_m: 1.8  # m above the floor: ... to here (min >= max is a parameter error)
scan_range_max_m: 10.0      # m, scan range_max; farther band points are no return (+inf)
level_frame: ""             # frame of depth/obstacles and scan; "" = <image frame_id>_level

# Plumbing.
image_transport: raw        # raw | compressed (<image>/compressed, decoded here) | another plugin
queue_size: 5               # image + camera_info subscriber queue
imu_queue_size: 400         # IMU subscriber queue (2 s at 200 Hz)
warn_period: 5.0            # s between repeats of one kind of input warning
diagnostic_period: 1.0      # s between /diagnostics updates
