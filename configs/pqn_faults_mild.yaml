# Attempt 2 at the fault-robust leader (issue 19 item 5). Attempt 1 (configs/pqn_faults.yaml, every fault at
# once up to mid-grid levels) did not learn: training success peaked at 9% and fell to 0–5%, the episodes ending
# in time-outs — with latency up to 2 steps and turn-rate noise up to 0.2 rad/s the leader's path jitters by more
# than the Hard door's ≈ 0.1 m LiDAR margin, so passing became a lottery and the policy learned to stall. This
# one keeps the sensor faults (where the nominal policy is weakest: zeros from dropped beams, a scan offset) and
# slip, allows at most 1 step of latency, and drops the actuation noise; odometry drift stays small.
inherit: pqn.yaml
name: pqn_faults_mild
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
