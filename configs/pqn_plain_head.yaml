# The paper's No Dueling ablation under PQN: configs/pqn.yaml with a plain Q head.
inherit: pqn_budget.yaml
run:
  name: pqn_plain_head
  label: pqn_plain_head (PQN)
  group: PQN
agent:
  dueling: false
