# No Stacking: a single 36-dim frame.
inherit: paper.yaml
run:
  name: no_stacking
  label: no_stacking
  group: paper protocol
frame_stack: 1
