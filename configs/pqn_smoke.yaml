# Tests only: configs/pqn.yaml trained on the phase-1 widths (gap 3.0, door 2.0, d_coll 0.35) under full
# randomisation for 1.2M env steps, a checkpoint after every chunk of 10 rollouts (≈ 45 s on 2 cores).
# After it the greedy policy passes the fixed phase-1 geometry (measured: 100/100 episodes, seed 0).
inherit: pqn.yaml
name: pqn_smoke
checkpoint_every: 1
curriculum:
  enabled: false  # every episode: the widths below, randomised at final_strength
  gap_width: [3.0, 3.0]
  door_width: [2.0, 2.0]
  d_coll: [0.35, 0.35]
pqn:
  total_env_steps: 1200000
