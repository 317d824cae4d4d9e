# PQN's recipe before the recipe search and validation inside training, kept so that its rows stay reproducible:
# parallel Q(λ) with the paper's observation, 3-frame stack, 40 golden-ratio actions and 3 × 256 dueling LayerNorm
# network on the full-strength randomised geometry, 256 envs × 32-step rollouts, λ = 0.9, γ = 0.99, 2 epochs × 8
# minibatches of 1,024, RAdam 3e-4 decayed linearly to 0, ε 1 → 0.05 over the first 30% of the 3M-step budget;
# trained to the whole budget and saved at its last step (no validation, no stop). Its 20 seeds:
# results/runs/pqn_budget/ (trained as `pqn` before the rename: run.name and run.label say how a run is reported,
# not what it trains). The PQN variants and ablations (pqn_*.yaml) inherit this file, the recipe they were
# measured with.
algorithm: pqn
run:
  name: pqn_budget
  label: pqn_budget (PQN before the search, the last step)
  group: PQN
  chunk_steps: 320  # 10 rollouts per compiled chunk
  checkpoint_every: 10
  success_window: 100
  validate_every: 0  # no validation inside training: the policy is the last step's
  validate_episodes: 256
  validate_min_success: 0.0
  stop_when_solved: false
  stop_success: 0.99
  confirm_episodes: 0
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
