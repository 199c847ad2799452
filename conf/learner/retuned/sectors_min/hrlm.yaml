# Written by python -m hcnm_lab.tune learner=hrlm: trial 15 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.105 [0.018, 0.190] (Newcombe 95%); study objective 0.2777 on seeds 100000-100019.
# Converged share there: mixed 0.44, dynamic 0.00, static 0.02, utrap 0.82.
# Journal: docs/tuning/readings/sectors_min/hrlm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: subtasks.sectors=min
alpha: 0.31026732608937574
discount: 0.8256184493513443
eps_decay: 0.9921068860557928
eps_min: 0.06379398093767619
collision_reheat: 1.4665075972843096
