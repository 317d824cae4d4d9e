# Attempt 5 at our generalization variant: configs/robust_select.yaml (attempt 3's training with
# policy snapshots) with Adam's learning rate 1e-4 instead of the paper's 5e-4. Why: in attempt 3 the seed
# that kept collapsing (seed 0) showed replayed Q up to 150 (mean) and 300 (max |Q|) while the stable seeds sat
# at Q ≈ 92 and max |Q| ≈ 120, i.e. the collapses are over-estimation bursts, and a stable seed's greedy policy
# still changed enough between chunks to lose 15 points of generalization. A smaller step is the standard
# remedy for both (Rainbow uses 6.25e-5); the stable seeds reached 90% training success by episode ~4k, so
# 20k episodes leave room for a 5× slower learner.
inherit: robust_select.yaml
run:
  name: robust_lr
  label: robust_lr (ours)
  group: ours
agent:
  lr: 1.0e-4
