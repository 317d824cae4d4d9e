# The paper's No Dueling ablation under PQN (issue 17 §6): configs/pqn.yaml with a plain Q head.
inherit: pqn.yaml
name: pqn_plain_head
agent:
  dueling: false
