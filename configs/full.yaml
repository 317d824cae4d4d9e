# Full architecture = the paper protocol.
inherit: paper.yaml
name: full
label: full
group: paper protocol
