# HCNM Lab: one run = one learner, one scene, one seed (a Hydra job).
# Compose with `python -m hcnm_lab env=<scene> learner=<learner> seed=<n>`; see README.md.
defaults:
  - env: mixed
  - subtasks: signed
  - orientation: eq5   # the orientation function (Eq. 5): its gamma, zeta and error weights
  - behaviours: table1
  - robot: disk
  - learner: hcnm
  - tracking: mlflow
  - override hydra/sweeper: covering   # basic, checking a covering set first (hydra_plugins/hcnm_lab_sweeper)
  - _self_

seed: 0
max_rounds: 10        # learning rounds per run (docs/model.md §6)
eval_rounds: 1        # greedy evaluation rounds after learning (temperature / epsilon 0)
resume: false         # in a sweep: skip jobs whose identical config already finished

sim:
  dt: 0.1                   # seconds per tick (Sec. 4.2.1)
  round_time_limit_s: 300.0 # a round ends here if the goal was not reached
  recovery: wait_clear      # after a collision: wait while a mover still overlaps (or: restore)
  engine: events            # a behaviour is one scheduled event (or: ticks, the per-tick reference)

experiment:
  name: null

hydra:
  job:
    chdir: false
  # Before a multirun's jobs start: the sweep's parent MLflow run; after: the one-line
  # count of failed jobs; after each job: its result sent back without its two configs
  # (a callback of your own after this one sees job_return.cfg as None;
  # hcnm_lab/tracking/sweep.py, docs/tracking.md).
  callbacks:
    hcnm_sweep:
      _target_: hcnm_lab.tracking.sweep.SweepCallback
  # A folder per run (and per sweep): runs started in the same second differ in the
  # launching process's id (resolver registered in hcnm_lab/app.py).
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}-${hcnm_lab.pid:}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}-${hcnm_lab.pid:}
    subdir: ${hydra.job.num}
  # --help: what to type first, within one screen; the whole config is one flag away
  # (--cfg job). tests/test_app.py holds it to 40 lines.
  help:
    app_name: hcnm_lab
    header: |-
      HCNM Lab: hierarchical cognitive navigation (Cai et al.) and its baselines.

        python -m hcnm_lab env=mixed learner=hcnm seed=0        one run, logged to ./mlflow.db
        python -m hcnm_lab -m learner=hcnm,cnm,hrlm seed='range(20)'   a sweep, on every core
        python -m hcnm_lab -m +experiment=paper                 the paper's study (240 runs)
        python -m hcnm_lab.tracking.ui                          MLflow, on the latest comparison
        python -m hcnm_lab plugins                              the registered names, by plugin
        python -m hcnm_lab.tune learner=hrlm                    tune a learner (search=, tune.*)
    footer: |-
      == Common keys (key=value) ==
        seed=0  max_rounds=10  eval_rounds=1  sim.round_time_limit_s=300  sim.recovery=wait_clear
        tracking=mlflow|console|none  tracking.uri=http://127.0.0.1:5000  tracking.experiment=NAME
        env=path/to/scene.yaml (a scene file kept anywhere)   resume=true (skip finished jobs)

      The whole config, resolved: python -m hcnm_lab --cfg job  (one part: --cfg job -p learner)
      Docs: README.md, docs/running.md (every group and key), docs/model.md (the model)
    template: |-
      ${hydra.help.header}

      == Config groups (group=option) ==
      ${hcnm_lab.help_groups:}
      ${hydra.help.footer}
