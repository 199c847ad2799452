# The tuner's workers as the jobs of one Hydra multirun (python -m hcnm_lab.tune_workers),
# started by python -m hcnm_lab.tune ... tune.workers=N: each job runs
# `python -m hcnm_lab.tune <argv> --worker` where its launcher puts it, and the workers share
# the study through its Optuna journal (docs/tuning.md). Not a run's config: conf/config.yaml.
defaults:
  - override hydra/launcher: joblib   # one job per worker at once; or hydra/launcher=ray, submitit_*
  - _self_

worker: 0       # swept: worker=range(N)
argv: []        # the tuner's command line (learner=..., tune.*, overrides for every run)

hydra:
  mode: MULTIRUN
  job:
    chdir: false
  sweep:
    dir: docs/tuning/workers   # the tuner sets it: <tune.dir>/workers/<time>
    subdir: ${hydra.job.num}
