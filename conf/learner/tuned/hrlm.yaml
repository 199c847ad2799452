# Written by python -m hcnm_lab.tune learner=hrlm: trial 14 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.080 [0.005, 0.154] (Newcombe 95%); study objective 0.9219 on seeds 100000-100019.
# Converged share there: mixed 0.80, dynamic 0.76, static 0.94, utrap 0.96.
# Journal: docs/tuning/hrlm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
alpha: 0.058305504930715325
discount: 0.8056997133791908
eps_decay: 0.9879423301715508
eps_min: 0.0025252726013570434
collision_reheat: 1.1331408655202562
