# PQN without LayerNorm: configs/pqn.yaml with the torso's LayerNorm removed. PQN has no target
# network; its paper credits LayerNorm with keeping the bootstrapped targets stable.
inherit: pqn_budget.yaml
run:
  name: pqn_no_layernorm
  label: pqn_no_layernorm (PQN)
  group: PQN
agent:
  layer_norm: false
