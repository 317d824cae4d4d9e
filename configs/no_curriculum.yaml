# No Curriculum: the same 40k episodes, all under phase-3 conditions (gap 2.0, door 1.0, d_coll 0.50, full randomisation).
inherit: paper.yaml
run:
  name: no_curriculum
  label: no_curriculum
  group: paper protocol
curriculum:
  enabled: false
