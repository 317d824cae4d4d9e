# No Dueling: plain Q head (Double-Q, PER, stacking, golden ratio kept).
inherit: paper.yaml
name: no_dueling
agent:
  dueling: false
