# No Stacking: a single 36-dim frame.
inherit: paper.yaml
name: no_stacking
frame_stack: 1
