# HCNM (Sec. 3; docs/model.md §4): the values of base/cognitive.yaml, then the tuned ones of
# tuned/hcnm.yaml (python -m hcnm_lab.tune learner=hcnm; docs/tuning.md).
defaults:
  - base/cognitive@_here_
  - _self_
  - optional tuned@_here_: hcnm
name: hcnm
