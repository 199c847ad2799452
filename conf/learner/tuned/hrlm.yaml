# Written by python -m hcnm_lab.tune learner=hrlm: trial 15 of 20, the best of the study (objective 0.9341); study objective 0.9341 on seeds 100000-100019.
# Converged share there: mixed 0.95, dynamic 0.85, static 0.95, utrap 1.00.
# Journal: docs/tuning/hrlm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
alpha: 0.05435719014825138
discount: 0.8601015500400375
eps_decay: 0.9887554713654955
eps_min: 0.0039257554521824976
collision_reheat: 1.059207895687339
