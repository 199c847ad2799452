# Written by python -m hcnm_lab.tune learner=hrlm: trial 10 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.220 [0.136, 0.301] (Newcombe 95%); study objective 0.8578 on seeds 100000-100019.
# Converged share there: mixed 0.96, dynamic 0.66, static 0.80, utrap 1.00.
# Journal: docs/tuning/readings/recovery_stop/hrlm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: sim.recovery=stop
alpha: 0.059972992444046455
discount: 0.8616346079755015
eps_decay: 0.9626944844484494
eps_min: 0.020356669834169505
collision_reheat: 1.3237470649885896
