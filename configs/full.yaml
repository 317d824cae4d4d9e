# Full architecture = the paper protocol.
inherit: paper.yaml
name: full
