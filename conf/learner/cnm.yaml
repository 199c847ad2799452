# Single-structure CNM (Sec. 4.2.2; docs/model.md §5): one node over every distinct leaf behaviour
# on the union state space, with HCNM's orientation function, update, selection and
# cooling; its own tuned values (python -m hcnm_lab.tune learner=cnm; docs/tuning.md), and
# its own error weights (conf/orientation/tuned/cnm.yaml, search=orientation).
defaults:
  - base/cognitive@_here_
  - _self_
  - optional tuned@_here_: cnm
name: cnm
structure: single
