# Attempt 3 at the fault-robust leader: configs/pqn_faults.yaml's faults (all at once, the
# same ceilings) ramped in over training instead of present from the first episode. Why: in attempts 1 and 2
# the seeds that failed never learned at all (they stalled into time-outs from the start), while the nominal
# PQN solves the task in ≈ 2M env steps; here the first episodes are nominal and the fault ceilings grow
# linearly to their configured values over the first 6,000 episodes (≈ 40% of the 3M-step budget;
# `curriculum.fault_ramp_episodes`, world.md §16).
inherit: pqn_faults.yaml
run:
  name: pqn_faults_ramp
  label: pqn_faults_ramp (ours)
  group: ours
curriculum:
  fault_ramp_episodes: 6000
