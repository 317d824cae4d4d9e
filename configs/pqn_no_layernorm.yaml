# PQN without LayerNorm: configs/pqn.yaml with the torso's LayerNorm removed. PQN has no target
# network; its paper credits LayerNorm with keeping the bootstrapped targets stable.
inherit: pqn.yaml
name: pqn_no_layernorm
agent:
  layer_norm: false
