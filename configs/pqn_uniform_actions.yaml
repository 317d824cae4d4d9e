# The paper's No Golden Ratio ablation under PQN: configs/pqn.yaml with the uniform 5 × 8
# (v, ω) action table instead of the golden-ratio one.
inherit: pqn_budget.yaml
run:
  name: pqn_uniform_actions
  label: pqn_uniform_actions (PQN)
  group: PQN
env:
  action_table: uniform
