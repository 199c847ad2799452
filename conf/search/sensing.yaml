# The sensing thresholds, a search space for every learner alike
# (python -m hcnm_lab.tune learner=<name> search=sensing --validate): the static and the
# mover sectors' N thresholds (subtasks.d_near_static, subtasks.d_near_dynamic), shared by
# all learners and set by hand before the tuner (conf/subtasks/signed.yaml says how).
# Ranges nested under a group are for that whole config key (at the top: learner keys).
# Each learner keeps its own tuned values otherwise; the budget, seeds, scenes and
# objective are those of conf/tune/default.yaml, as for the learners' own studies.
# The chosen values go to <write>/<learner>.yaml, which conf/subtasks/signed.yaml (and
# paper_binary.yaml) merge for that learner (null: reported, not written).
write: conf/subtasks/tuned
space:
  subtasks:
    d_near_static: {low: 0.3, high: 1.2}
    d_near_dynamic: {low: 0.5, high: 2.0}
# Tried first, counted in the budget: the paper's reading (every sector N within
# d_m = 0.9 m, docs/model.md §2), the reference that --validate keeps unless a trial beats it
# there, and the hand-set defaults.
enqueue:
  - {subtasks: {d_near_static: 0.9, d_near_dynamic: 0.9}}
  - {subtasks: {d_near_static: 0.5, d_near_dynamic: 1.5}}
