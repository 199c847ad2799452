# Written by python -m hcnm_lab.tune learner=cnm: trial 10 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.140 [0.068, 0.212] (Newcombe 95%); study objective 0.2521 on seeds 100000-100019.
# Converged share there: mixed 0.06, dynamic 0.00, static 0.00, utrap 0.88.
# Journal: docs/tuning/readings/sectors_min/cnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: subtasks.sectors=min
steps_per_temperature: 1
kb_t0: 1.474855167069156
cooling: 0.8837961712557246
t_min: 0.09468344685779717
collision_reheat: 1.470336063023701
