# Tests only: configs/pqn.yaml trained on the phase-1 widths (gap 3.0, door 2.0, d_coll 0.35) under full
# randomisation for 0.8M env steps, a checkpoint after every chunk of 10 rollouts (≈ 40 s on 2 cores).
# After it the greedy policy passes the fixed phase-1 geometry (measured: 100/100 episodes for each of seeds
# 0, 1, 2; at 0.6M seed 2 passed only 50/100, at 0.4M seed 0 none).
inherit: pqn.yaml
name: pqn_smoke
checkpoint_every: 1
curriculum:
  enabled: false  # every episode: the widths below, randomised at final_strength
  gap_width: [3.0, 3.0]
  door_width: [2.0, 2.0]
  d_coll: [0.35, 0.35]
pqn:
  total_env_steps: 800000
