# PQN with the paper's three-phase curriculum instead of training on phase 3 from the start.
# The paper's boundaries sit at 25% and 75% of its 40k episodes; configs/pqn.yaml's 3M env steps come to
# ≈ 14k episodes (seed 0 of configs/pqn.yaml: 13,999), so the boundaries keep those fractions: 3,500 / 10,500.
inherit: pqn_budget.yaml
run:
  name: pqn_curriculum
  label: pqn_curriculum (PQN)
  group: PQN
curriculum:
  enabled: true
  phase1_end: 3500
  phase2_end: 10500
