# @package _global_
# The paper's claims under one reading of what the paper leaves open (issue 33;
# docs/choices.md gives each reading with the paper's words). One reading per sweep, into
# the MLflow experiment readings-<reading>; `python -m hcnm_lab.study --readings` runs every
# reading and writes the grid, claim by reading (docs/readings.md).
#
#   python -m hcnm_lab -m +experiment=readings experiment.reading=sectors_min
#   python -m hcnm_lab.study --readings --out report-readings      # every reading, then the grid
#
# Each job runs one arm: the claims' cells, the same for every reading, every learner with
# the same budget (max_rounds, the round limit, its own tuned defaults):
#   both        HCNM in the static scene, then the mover added, lambda 0.95, warm-started
#               (the static and transfer claims; the phase tags say which)
#   mixed_hcnm, mixed_cnm    hierarchical vs single: success and time (Fig. 10, Fig. 11)
#   utrap_hcnm, utrap_hrlm   HCNM vs HRLM convergence time (Figs. 12-13)
# Seeds 70000-70099: fresh, used by no other reported number and no tuning.
defaults:
  - override /hydra/launcher: joblib

experiment:
  name: readings-${experiment.reading}
  reading: paper
  # name -> the overrides of that reading, for every learner (all) or for one (its name)
  readings:
    paper: {}                                       # the project's defaults (docs/choices.md)
    recovery_stop: {all: [sim.recovery=stop]}       # a collision stops the robot where it was free
    recovery_end: {all: [sim.recovery=end]}         # a collision ends the round (the fish's rule)
    sectors_min: {all: [subtasks.sectors=min]}      # Eq. 21 as written: the least of the sectors
    sides_behind: {all: [subtasks.side_deg=180]}    # the side sectors reach behind the robot
    mover_cooling:                                  # lambda 0.95 wherever a mover is (Sec. 4.2.2);
      hcnm: [learner.mover_cooling=0.95]            # HRLM has no lambda, and the U-trap, its only
      cnm: [learner.mover_cooling=0.95]             # scene here, no mover
    scale_0.6: {all: [+env.scale=0.6]}              # every length of the scenes x 0.6 (half size
                                                    # leaves static/dynamic no way through)
    # A reading that flips a verdict, with every learner tuned again under it: the same
    # overrides, then the values the tuner chose there (retuned: <name> reads
    # conf/learner/retuned/<name>/<learner>.yaml; python -m hcnm_lab.study --readings
    # runs the tuner first, one budget per learner: docs/readings.md)
    recovery_stop_retuned: {all: [sim.recovery=stop], retuned: recovery_stop}
    recovery_end_retuned: {all: [sim.recovery=end], retuned: recovery_end}
    sectors_min_retuned: {all: [subtasks.sectors=min], retuned: sectors_min}
    sides_behind_retuned: {all: [subtasks.side_deg=180], retuned: sides_behind}
    scale_0.6_retuned: {all: [+env.scale=0.6], retuned: scale_0_6}
  arm: both
  arms:
    both:
      - {name: static, overrides: [env=static, learner=hcnm]}
      - {name: dynamic, overrides: [env=dynamic, learner=hcnm, learner.cooling=0.95]}
    mixed_hcnm:
      - {name: mixed, overrides: [env=mixed, learner=hcnm]}
    mixed_cnm:
      - {name: mixed, overrides: [env=mixed, learner=cnm]}
    utrap_hcnm:
      - {name: utrap, overrides: [env=utrap, learner=hcnm]}
    utrap_hrlm:
      - {name: utrap, overrides: [env=utrap, learner=hrlm]}

hydra:
  mode: MULTIRUN   # joblib: one worker per core; hydra/launcher=ray or submitit elsewhere
  sweeper:
    params:
      experiment.arm: both,mixed_hcnm,mixed_cnm,utrap_hcnm,utrap_hrlm
      seed: range(70000,70100)
