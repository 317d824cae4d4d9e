# Tests only: configs/pqn.yaml trained on the phase-1 widths (gap 3.0, door 2.0, d_coll 0.35) under full
# randomisation for 1.2M env steps, a checkpoint after every chunk of 10 rollouts (≈ 60 s on 2 cores).
# After it the greedy policy passes the fixed phase-1 geometry, measured with the follower's dead-band in the
# compiled env: seed 0 alone 79 of 100 episodes; seeds 0..2 vmapped 98, 100 and 100. At 0.8M, the budget
# before, they passed 0, 100 and 7 (and 100, 79 and 100 before the fix): 0.8M sat on the edge either way.
inherit: pqn_budget.yaml
run:
  name: pqn_smoke
  label: pqn_smoke (ours)
  group: ours
  checkpoint_every: 1
curriculum:
  enabled: false  # every episode: the widths below, randomised at final_strength
  gap_width: [3.0, 3.0]
  door_width: [2.0, 2.0]
  d_coll: [0.35, 0.35]
pqn:
  total_env_steps: 1200000
