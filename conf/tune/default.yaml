# The tuner's budget and objective (python -m hcnm_lab.tune learner=<name>), the same for
# every learner: a fair comparison needs equal care in tuning. Override any key as
# tune.<key>=value; the search space is the learner's own, conf/search/<learner>.yaml.
#
# The objective, stated once: the mean over `scenes` of the share of runs that converged
# within max_rounds (docs/model.md §6), with convergence time as the tie-breaker: minus
# mean(censored time) / time limit / (runs + 1), where a run that never converged counts
# the whole limit (max_rounds x round_time_limit_s). That term is below one run's worth
# of share, so a trial that converges in more runs always ranks higher.
trials: 20                  # trials per learner, the enqueued starting points included
seeds:                      # tuning seeds only (hcnm_lab/config/seedsets.py: 100000 and up)
  first: 100000
  count: 20                 # per scene
# Hardest first, so that the pruner sees the telling scenes first.
scenes: [mixed, dynamic, static, utrap]
sampler:
  name: tpe                 # tpe | random
  seed: 0
  startup_trials: 10        # random (or enqueued) trials before TPE models the space
pruner:
  name: median              # median | none: stop a trial below the median after a scene
  startup_trials: 10
  warmup_scenes: 1          # never prune after the first scene
# --validate: the best `top` trials and the enqueued starting points again on these
# seeds (every scene, no pruning). The written config is the first enqueued point (the
# paper's reading) unless a trial converges more often there by a Newcombe 95% interval
# above 0 (then the best such trial): literal first, departing only where seeds that
# chose nothing say so.
validation:
  top: 3
  seeds: {first: 200000, count: 50}
jobs: 2                     # worker processes for a trial's runs
# Trials at once, each on a worker of its own (a job of one Hydra multirun on the launcher
# the command line names: hydra/launcher=joblib by default, ray or submitit_* on a
# cluster), sharing the study through its journal. 1: one trial after another, so that TPE
# sees every earlier trial and the same command gives the same trials; with more, which
# trials come out depends on which finished first. Locally, workers x jobs <= cores.
workers: 1
dir: docs/tuning            # the study's state (an Optuna journal per learner): resumable
write: conf/learner/tuned   # the best values go to <write>/<learner>.yaml (null: nowhere)
