# The platoon-aware leader, attempt 2: configs/pqn_platoon.yaml with twice the budget.
# Why: attempt 1 (3M env steps) was still learning when its learning rate reached zero (last training windows
# 52 / 2 / 18% platoon success); here the learning rate decays over 6M env steps and ε over the first 1.8M.
inherit: pqn_platoon.yaml
run:
  name: pqn_platoon_long
  label: pqn_platoon_long (ours)
  group: ours
pqn:
  total_env_steps: 6000000
