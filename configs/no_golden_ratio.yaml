# No Golden Ratio: v = linspace(0, 0.5, 5), ω = linspace(-1, 1, 8).
inherit: paper.yaml
name: no_golden_ratio
env:
  action_table: uniform
