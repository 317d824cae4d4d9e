# The paper's No Stacking ablation under PQN: configs/pqn.yaml with one frame instead of three.
inherit: pqn_budget.yaml
run:
  name: pqn_no_stacking
  label: pqn_no_stacking (PQN)
  group: PQN
frame_stack: 1
