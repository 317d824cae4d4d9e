# No PER: uniform replay.
inherit: paper.yaml
name: no_per
replay:
  prioritized: false
