# Written by python -m hcnm_lab.tune learner=hcnm: trial 1 of 40, the best on validation seeds 200000-200049 (objective 0.9635) of the 5 trials validated; study objective 0.9334 on seeds 100000-100019.
# Converged share there: mixed 0.92, dynamic 0.98, static 0.98, utrap 0.98.
# Journal: docs/tuning/hcnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
steps_per_temperature: 10
kb_t0: 10000.0
cooling: 0.9
t_min: 0.05
collision_reheat: 1.2
