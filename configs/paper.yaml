# The paper's full protocol (world.md §10–11): Dueling Double DQN + PER + 3-frame stacking + golden-ratio actions,
# 12 envs, 40k episodes over the three-phase curriculum, no validation inside training (the policy is the last
# step's). The DQN configs inherit from this one; the default learner, PQN, is configs/pqn.yaml.
algorithm: dqn
run:
  name: full
  chunk_steps: 1000
  checkpoint_every: 10
  success_window: 100
  validate_every: 0
  validate_episodes: 256
  validate_min_success: 0.0
  stop_when_solved: false
  stop_success: 0.99
  confirm_episodes: 0
episodes: 40000
num_envs: 12
frame_stack: 3
env:
  action_table: golden_ratio
  collision_mode: lidar
  target_mode: milestones
curriculum:
  enabled: true
  phase1_end: 10000
  phase2_end: 30000
  gap_width: [3.0, 2.0]
  door_width: [2.0, 1.0]
  d_coll: [0.35, 0.5]
  final_strength: 1.0
agent:
  dueling: true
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
replay:
  prioritized: true
  capacity: 100000
  batch_size: 128
  alpha: 0.6
  beta_start: 0.4
  beta_end: 1.0
  priority_eps: 1.0e-6
  warmup: 1000
exploration:
  eps_start: 1.0
  eps_end: 0.02
  eps_decay_episodes: 10000
