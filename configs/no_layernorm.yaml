# No LayerNorm (beyond the paper; world.md §13 saw Q explode without it).
inherit: paper.yaml
run:
  name: no_layernorm
  label: no_layernorm
  group: paper protocol
agent:
  layer_norm: false
