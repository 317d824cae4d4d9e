# How scripts/make_figures.py describes this row (its config was retired for a command-line flag):
# the run was trained from configs/full.yaml with a policy snapshot every 10 chunks,
#   lfjax train --config full --snapshot-every 10 --set run.name=full_snapshots --seed ...
# and config.yaml beside this file is its record (tests/test_results_data.py checks the two agree).
# The config's own words:
# A second draw of Full: Full exactly (the paper protocol), retrained with a policy snapshot every 10 chunks (≈ 600
# episodes), so its row can be scored over its last 5k episodes' snapshots as well as its final policies.
# Snapshots are written from the host loop only: the training program is Full's. results/runs/full/ was
# trained on another machine, so this is a second 5-seed measurement of Full, not the same bits.
config: full
snapshot_every: 10
label: full_snapshots
group: paper protocol
