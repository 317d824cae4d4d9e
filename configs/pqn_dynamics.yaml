# The dynamics-robust leader: configs/pqn.yaml trained with robot dynamics (world.md §18) drawn afresh for
# every robot of every episode: a first-order velocity response whose acceleration limits span a sluggish
# base to a near-kinematic one (log-uniform), an actuation lag of up to 0.15 s and a velocity loop of up to
# 0.1 s. The range covers the `pioneer` and `sluggish` classes of lfjax.env.dynamics.PRESETS with room on
# either side; the nominal world (exact (v, ω)) is its fast end. The leader observes its measured
# (v, ω) (odometry), so it can tell a sluggish robot from a fast one. 8 M env steps, 2.7 × pqn.yaml's budget (6 M left seed 1 at fresh 98.0%).
inherit: pqn_budget.yaml
run:
  name: pqn_dynamics
  label: pqn_dynamics (ours)
  group: ours
pqn:
  total_env_steps: 8000000
env:
  velocity_obs: true
  dynamics:
    enabled: true
    accel_min: 0.25  # m/s²
    accel_max: 20.0
    alpha_min: 0.8  # rad/s²
    alpha_max: 50.0
    lag_min: 0.0  # s
    lag_max: 0.15
    tau_min: 0.0  # s
    tau_max: 0.1
