depth:
  pose_source: 'fixed'
  fixed_pitch_deg: 80 # tilted
  imu_accel_gate_sigma: .inf
  on_stale_pose: last
