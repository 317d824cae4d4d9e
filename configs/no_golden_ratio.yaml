# No Golden Ratio: v = linspace(0, 0.5, 5), ω = linspace(-1, 1, 8).
inherit: paper.yaml
run:
  name: no_golden_ratio
  label: no_golden_ratio
  group: paper protocol
env:
  action_table: uniform
