# Written by python -m hcnm_lab.tune learner=hcnm: trial 13 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.060 [0.010, 0.113] (Newcombe 95%); study objective 0.9340 on seeds 100000-100019.
# Converged share there: mixed 0.90, dynamic 0.96, static 0.98, utrap 1.00.
# Journal: docs/tuning/readings/recovery_stop/hcnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: sim.recovery=stop
steps_per_temperature: 1
kb_t0: 1919.4854031386399
cooling: 0.9724430022352119
t_min: 0.030689955336086216
collision_reheat: 1.1992159771492268
