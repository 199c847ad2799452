# The orientation function's error weights (Eq. 5, docs/model.md §4: "tune inside this structure
# (... error weights ...)"), a search space for every learner alike
# (python -m hcnm_lab.tune learner=<name> search=orientation --validate): w_head, w_obs and
# w_danger, docs/model.md §4's starting values until now, shared by every learner and never searched.
# Each learner keeps its own tuned values otherwise (its schedule, its sensing
# thresholds); the budget, seeds, scenes and objective are those of conf/tune/default.yaml,
# as for every other study. The chosen values go to <write>/<learner>.yaml, which
# conf/orientation/eq5.yaml merges for that learner (null: reported, not written).
write: conf/orientation/tuned
space:
  orientation:
    w_head: {low: 0.05, high: 1.5, log: true}
    w_obs: {low: 0.05, high: 1.5, log: true}
    w_danger: {low: 0.05, high: 1.5, log: true}
# Tried first, counted in the budget: docs/model.md §4's starting values, the reference that
# --validate keeps unless a trial beats it there; and w_obs 1.0, the one other value
# measured by hand before on every learner (docs/history.md).
enqueue:
  - {orientation: {w_head: 0.3, w_obs: 0.3, w_danger: 0.5}}
  - {orientation: {w_head: 0.3, w_obs: 1.0, w_danger: 0.5}}
