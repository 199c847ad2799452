# @package _global_
# Sec. 4.2.2 as a controlled experiment: learn in the static scene, then add the dynamic
# obstacle and go on learning from what was learned with slower cooling (lambda 0.95),
# against the dynamic scene learned from scratch at the same lambda and schedule, on the
# same seeds. Each job runs one arm (experiment.arm); each phase is its own MLflow run,
# tagged <arm>/<phase>; a warm-started phase loads the previous phase's learner state.
#   python -m hcnm_lab -m +experiment=transfer                 # every arm, 20 seeds
#   python -m hcnm_lab +experiment=transfer experiment.arm=both seed=0 hydra.mode=RUN
#   python -m hcnm_lab.report --experiment transfer --out report/
# Arms (the ablations are one switch each):
#   scratch  the control: the dynamic scene from scratch, lambda 0.95
#   both     static, then dynamic keeping P and V, temperature restarted at T_0 (the paper)
#   P, V     keep only the operant probabilities P, or only the value memory V
#   keep_T   keep P and V and the temperature where the static phase left it
# The static phase runs the learner's own lambda (its tuned default); the dynamic phase
# and the control run the paper's 0.95.
defaults:
  - override /env: static
  - override /learner: hcnm
  - override /hydra/launcher: joblib

experiment:
  name: transfer
  arm: both
  arms:
    scratch:
      - {name: dynamic, overrides: [env=dynamic, learner.cooling=0.95]}
    both:
      - {name: static, overrides: [env=static]}
      - {name: dynamic, overrides: [env=dynamic, learner.cooling=0.95]}
    P:
      - {name: static, overrides: [env=static]}
      - {name: dynamic, overrides: [env=dynamic, learner.cooling=0.95, learner.carry=P]}
    V:
      - {name: static, overrides: [env=static]}
      - {name: dynamic, overrides: [env=dynamic, learner.cooling=0.95, learner.carry=V]}
    keep_T:
      - {name: static, overrides: [env=static]}
      - {name: dynamic, overrides: [env=dynamic, learner.cooling=0.95,
                                    learner.restart_temperature=false]}

hydra:
  mode: MULTIRUN
  launcher:
    n_jobs: 2
  sweeper:
    params:
      experiment.arm: scratch,both,P,V,keep_T
      seed: range(20)
