# The fast solver: parallel Q(λ) (PQN, lfjax/learners/pqn.py) with the paper's observation, 3-frame
# stack, 40 golden-ratio actions and 3 × 256 dueling LayerNorm network, trained from scratch on the
# full-strength randomised geometry (no curriculum: every episode gap 2.0, door 1.0, d_coll 0.50, a fresh
# randomised layout). 256 envs × 32-step rollouts, λ = 0.9, γ = 0.99, 2 epochs × 8 minibatches of 1,024,
# RAdam 3e-4 decayed linearly to 0 over the 3M-step budget, ε 1 → 0.05 over its first 30%. No replay, no target
# network. Validated inside training (lfjax.validator): every chunk, once its ε-greedy success reaches 0.5, the
# greedy policy plays 512 Hard and 512 fresh-geometry episodes on the validation key, and the best is kept as
# the policy. Training stops once both reach 99.6% (at most 2 failures in 512 each: a margin over the 99%
# standard) and 512 other episodes per geometry confirm it. The same recipe trained to its budget with its
# last step kept: configs/pqn_budget.yaml; the recipe search: docs/pqn.md. These are TrainConfig's defaults
# (lfjax/config.py), written out; the paper's DQN is configs/paper.yaml.
algorithm: pqn
run:
  name: pqn
  label: pqn (PQN)
  group: PQN
  chunk_steps: 320  # 10 rollouts per compiled chunk
  checkpoint_every: 10
  success_window: 100
  validate_every: 1
  validate_episodes: 512
  validate_min_success: 0.5
  stop_when_solved: true
  stop_success: 0.996
  confirm_episodes: 512
num_envs: 256
frame_stack: 3
env:
  action_table: golden_ratio
  collision_mode: lidar
  target_mode: milestones
curriculum:
  enabled: false
agent:  # the network and γ (the DQN's learning fields in this section are not read by PQN)
  dueling: true
  layer_norm: true
  hidden: 256
  num_layers: 3
  head_hidden: 128
  gamma: 0.99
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
