# Written by python -m hcnm_lab.tune learner=hrlm: trial 0 of 20, the reference (trial 0): none of the 3 other trials validated on seeds 200000-200049 converged more often by a Newcombe 95% interval above 0; study objective 0.3415 on seeds 100000-100019.
# Converged share there: mixed 0.68, dynamic 0.06, static 0.10, utrap 0.44.
# Journal: docs/tuning/readings/recovery_end/hrlm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: sim.recovery=end
alpha: 0.1
discount: 0.9
eps_decay: 0.99
eps_min: 0.01
collision_reheat: 1.0
