# Written by python -m hcnm_lab.tune learner=cnm: trial 5 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.340 [0.262, 0.414] (Newcombe 95%); study objective 0.3901 on seeds 100000-100019.
# Converged share there: mixed 0.50, dynamic 0.18, static 0.54, utrap 0.40.
# Journal: docs/tuning/cnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
steps_per_temperature: 1
kb_t0: 1.204685241203032
cooling: 0.9581977706541083
t_min: 0.18000455964558035
collision_reheat: 1.4350060741234096
