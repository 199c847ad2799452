# @package _global_
# The paper's comparison study (Sec. 4.2.2, docs/model.md §6-7): HCNM, single CNM and HRLM in the
# static (Fig. 4), dynamic (Fig. 7), mixed (Fig. 10) and utrap (Fig. 12) scenes, 20 seeds
# each (the paper's "twenty times experiments"): 240 runs, two at a time with joblib.
#
#   python -m hcnm_lab -m +experiment=paper
#   python -m hcnm_lab.report --experiment paper --out report/
#
# The transfer experiment (static, then the dynamic obstacle added, lambda 0.95) is a
# second command; the report reads both:
#   python -m hcnm_lab -m +experiment=transfer seed='range(20)' hydra/launcher=joblib \
#       hydra.launcher.n_jobs=2
#   python -m hcnm_lab.report --experiment paper --experiment transfer --out report/
# Measured on this 2-core machine, nothing else running, taking turns with tracking=none:
# these 240 runs with MLflow took 1.28x-1.72x the time without (2026-12-25, seven pairs, e.g.
# 58.8 s against 43.3 s; 47.9-58.0 s with MLflow on a faster day, 2026-12-17). A sweep's
# runs draw no figures unless tracking.figures=true (docs/tracking.md#cost-of-logging).
#
# Every run logs to the MLflow experiment "paper" (sqlite:///mlflow.db in the directory
# you ran from unless tracking.uri is set). Any key can still be overridden on the
# command line, e.g. seed='range(5)' or hydra.launcher.n_jobs=4.
defaults:
  - override /hydra/launcher: joblib

experiment:
  name: paper

hydra:
  mode: MULTIRUN
  launcher:
    n_jobs: 2       # the 2-core machine the 10-minute goal is measured on
  sweeper:
    params:
      learner: hcnm,cnm,hrlm
      env: static,dynamic,mixed,utrap
      seed: range(20)
