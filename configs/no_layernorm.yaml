# No LayerNorm (beyond the paper; world.md §13 saw Q explode without it).
inherit: paper.yaml
name: no_layernorm
agent:
  layer_norm: false
