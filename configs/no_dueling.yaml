# No Dueling: plain Q head (Double-Q, PER, stacking, golden ratio kept).
inherit: paper.yaml
run:
  name: no_dueling
  label: no_dueling
  group: paper protocol
agent:
  dueling: false
