# Tests only: tiny buffer and budget, several chunks with a checkpoint after each (< 1 min on 2 cores).
inherit: paper.yaml
run:
  name: smoke
  chunk_steps: 50
  checkpoint_every: 1
episodes: 40
curriculum:
  phase1_end: 10
  phase2_end: 30
agent:
  hidden: 32
  head_hidden: 16
replay:
  capacity: 2000
  batch_size: 32
  warmup: 100
exploration:
  eps_decay_episodes: 20
