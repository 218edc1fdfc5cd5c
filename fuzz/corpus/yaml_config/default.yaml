# Default parameters of pose_aware_depth/DepthNodelet (docs/NODELET.md explains each one).
# Loaded into the nodelet's private namespace by launch/depth.launch; the launch arguments `model`,
# `pose_model` and `pose_source` override model_path, pose_model_path and pose_source.

# Models. model_path defaults to $(find pose_aware_depth)/models/default_cpp_pda.pt (set by the launch
# file); pose_model_path is needed only for pose_source predicted.
pose_model_path: ""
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

# Plumbing.
image_transport: raw        # transport of the input image (raw, compressed, ...)
queue_size: 5               # image + camera_info subscriber queue
imu_queue_size: 400         # IMU subscriber queue (2 s at 200 Hz)
warn_period: 5.0            # s between repeats of one kind of input warning
diagnostic_period: 1.0      # s between /diagnostics updates
