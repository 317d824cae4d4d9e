# Full architecture = the paper protocol.
inherit: paper.yaml
run:
  name: full
  label: full
  group: paper protocol
