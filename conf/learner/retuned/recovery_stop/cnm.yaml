# Written by python -m hcnm_lab.tune learner=cnm: trial 5 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.275 [0.183, 0.360] (Newcombe 95%); study objective 0.4663 on seeds 100000-100019.
# Converged share there: mixed 0.42, dynamic 0.22, static 0.40, utrap 0.88.
# Journal: docs/tuning/readings/recovery_stop/cnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: sim.recovery=stop
steps_per_temperature: 1
kb_t0: 1.204685241203032
cooling: 0.9581977706541083
t_min: 0.18000455964558035
collision_reheat: 1.4350060741234096
