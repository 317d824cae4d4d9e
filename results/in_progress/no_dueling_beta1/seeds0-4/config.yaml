algorithm: dqn
pqn:
  total_env_steps: 3000000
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
  num_followers: 1
  follower_topology: predecessor
  success_mode: leader
  follower_obs: first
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
curriculum:
  enabled: true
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
  dueling: false
  double_q: true
  layer_norm: true
  hidden: 256
  num_layers: 3
  head_hidden: 128
  lr: 0.0005
  max_grad_norm: 10.0
  gamma: 0.99
  huber_delta: 1.0
  target_update: soft
  tau: 0.005
  hard_update_every: 1000
replay:
  prioritized: true
  capacity: 100000
  batch_size: 128
  alpha: 0.6
  beta_start: 1.0
  beta_end: 1.0
  priority_eps: 1.0e-06
  warmup: 1000
  n_step: 1
exploration:
  eps_start: 1.0
  eps_end: 0.02
  eps_decay_episodes: 10000
channel:
  randomise: false
  delay_min:
  - 4
  - 4
  delay_max:
  - 4
  - 4
  packet_loss:
  - 0.0
  - 0.0
name: no_dueling_beta1
frame_stack: 3
num_envs: 12
episodes: 40000
chunk_steps: 1000
checkpoint_every: 10
snapshot_every: 10
success_window: 100
