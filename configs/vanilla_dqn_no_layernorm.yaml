# Diagnostic: vanilla DQN without LayerNorm (a plain 3×FC(256)+ReLU trunk, like world.md §13's stock DQN). Tests
# whether our vanilla DQN's LayerNorm trunk is why it beats the paper's vanilla DQN (68% Easy, ≈34% global).
inherit: vanilla_dqn.yaml
run:
  name: vanilla_dqn_no_layernorm
  label: vanilla_dqn_no_layernorm (diagnostic)
  group: paper protocol
agent:
  layer_norm: false
