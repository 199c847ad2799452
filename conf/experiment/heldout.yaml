# @package _global_
# The held-out scenes (conf/env/heldout_*.yaml: the paper's four mirrored, mixed with
# start and goal swapped, and new layouts of the same family), which no tuning ever uses:
# HCNM, single CNM and HRLM with their defaults, 20 seeds each, as the paper sweep.
#   python -m hcnm_lab -m +experiment=heldout
#   python -m hcnm_lab.report --experiment paper --experiment heldout --out report/
defaults:
  - override /hydra/launcher: joblib

experiment:
  name: heldout

hydra:
  mode: MULTIRUN
  launcher:
    n_jobs: 2
  sweeper:
    params:
      learner: hcnm,cnm,hrlm
      env: heldout_static_mirror,heldout_dynamic_mirror,heldout_mixed_mirror,heldout_utrap_mirror,heldout_mixed_swap,heldout_bent_corridor,heldout_clutter,heldout_gap_mover,heldout_two_crossers,heldout_timed_door
      seed: range(20)
