# Attempt 2 at the fault-robust leader. Attempt 1 (configs/pqn_faults.yaml, every fault at
# once up to mid-grid levels) learned on 2 seeds of 5 (training success 97% and 62%); the other 3 peaked at
# 16–36% and ended stalling (almost every episode a time-out). The cause is not isolated: alone, each of its
# ceilings costs the nominal PQN policies at most a few points (results/robustness/nominal.json), so it is the
# combination, or learning under it. This one keeps the sensor faults (where the nominal policies are weakest:
# dropped beams, a scan offset) and slip, allows at most 1 step of latency, drops the actuation noise and
# shrinks the odometry drift.
inherit: pqn_budget.yaml
run:
  name: pqn_faults_mild
  label: pqn_faults_mild (ours)
  group: ours
env:
  faults:
    enabled: true
    randomise: true
    lidar_noise: 0.05  # m
    beam_dropout: 0.3
    dropout_zero: 0.5  # a dropped beam reads 0 or max range, evenly
    scan_offset: 0.1  # rad
    slip: 0.3
    latency: 1  # steps
    odom_drift: 0.002  # m and rad per step
