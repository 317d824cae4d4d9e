# The fault-robust leader: configs/pqn.yaml trained with sensor and actuation faults drawn
# afresh for every episode (domain randomisation, world.md §16): each level uniform in [0, the value below]
# (scan_offset in ±0.1 rad, latency an integer in {0, 1, 2}), all at once. The ceilings sit in the middle of
# the robustness grid (scripts/robustness.py) so that the grid's upper levels stay out of distribution.
inherit: pqn_budget.yaml
run:
  name: pqn_faults
  label: pqn_faults (ours)
  group: ours
env:
  faults:
    enabled: true
    randomise: true
    lidar_noise: 0.05  # m
    beam_dropout: 0.2
    dropout_zero: 0.5  # a dropped beam reads 0 or max range, evenly
    scan_offset: 0.1  # rad
    v_noise: 0.05  # m/s
    omega_noise: 0.2  # rad/s
    slip: 0.3
    latency: 2  # steps
    odom_drift: 0.005  # m and rad per step
