algorithm: pqn
pqn:
  total_env_steps: 6000000
  rollout_steps: 32
  lam: 0.9
  epochs: 2
  minibatches: 8
  optimizer: radam
  lr: 0.0003
  lr_final: 0.0
  max_grad_norm: 10.0
  eps_start: 1.0
  eps_end: 0.05
  eps_decay_fraction: 0.3
env:
  dt: 0.1
  max_steps: 500
  num_beams: 21
  fov: 2.0943951023931953
  max_range: 3.0
  body_radius: 0.25
  goal_radius: 0.3
  d_des: 0.9
  tau_delay: 4
  k_vp: 0.8
  k_vd: 0.1
  k_wp: 1.4
  k_wd: 0.1
  follower_v_max: 0.45
  follower_omega_max: 1.0
  action_table: golden_ratio
  collision_mode: lidar
  target_mode: milestones
  obs_pos_scale: 8.0
  obs_dlf_scale: 2.0
  reward:
    progress: 10.0
    orient: 0.1
    vel_bonus: 0.05
    stall_penalty: 0.1
    gap_bonus: 10.0
    door_bonus: 20.0
    smooth: 0.05
    lidar: 2.0
    d_saf: 0.65
    safety: 1.0
    success: 100.0
    collision: 100.0
  num_followers: 8
  follower_topology: leader
  follower_law: dcacc
  cacc_k_ff: 1.0
  cacc_k_gap: 1.0
  cacc_min_gap: 0.7
  dcacc_stale_steps: 10
  dcacc_blend_rate: 0.2
  start_release_gap: 0.15
  dcacc_lookahead: 0.3
  sense_fov: 4.71238898038469
  success_mode: platoon
  follower_obs: first_and_last
  bursts: true
  variable_platoon: true
  velocity_obs: false
  faults:
    enabled: false
    randomise: false
    lidar_noise: 0.0
    beam_dropout: 0.0
    dropout_zero: 0.0
    scan_offset: 0.0
    v_noise: 0.0
    omega_noise: 0.0
    slip: 0.0
    latency: 0
    odom_drift: 0.0
  dynamics:
    enabled: false
    substeps: 5
    accel_min: 0.3
    accel_max: 0.3
    alpha_min: 1.0
    alpha_max: 1.0
    lag_min: 0.0
    lag_max: 0.0
    tau_min: 0.05
    tau_max: 0.05
    followers: true
curriculum:
  enabled: false
  phase1_end: 10000
  phase2_end: 30000
  gap_width:
  - 3.0
  - 2.0
  door_width:
  - 2.0
  - 1.0
  d_coll:
  - 0.35
  - 0.5
  final_strength: 1.0
  fault_ramp_episodes: 0
agent:
  dueling: true
  layer_norm: true
  hidden: 256
  num_layers: 3
  head_hidden: 128
  gamma: 0.99
channel:
  randomise: true
  delay_min:
  - 2
  - 4
  delay_max:
  - 4
  - 4
  packet_loss:
  - 0.0
  - 0.3
  burst_length:
  - 1.0
  - 8.0
  platoon_size:
  - 1
  - 8
run:
  name: platoon8_dcacc
  label: platoon8, dcacc followers (ours)
  group: ours
  chunk_steps: 320
  checkpoint_every: 10
  snapshot_every: 0
  validate_every: 4
  validate_episodes: 256
  validate_min_success: 0.5
  stop_when_solved: false
  confirm_episodes: 0
  stop_success: 0.99
  success_window: 100
frame_stack: 3
num_envs: 256
