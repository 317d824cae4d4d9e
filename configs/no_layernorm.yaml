# No LayerNorm (beyond the paper; SPEC §9 saw Q explode without it).
inherit: paper.yaml
name: no_layernorm
agent:
  layer_norm: false
