# Written by python -m hcnm_lab.tune learner=hcnm search=sensing: trial 13 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.310 [0.239, 0.380] (Newcombe 95%); study objective 0.9850 on seeds 100000-100019.
# Converged share there: mixed 0.96, dynamic 0.94, static 0.98, utrap 1.00.
# Journal: docs/tuning/hcnm-sensing.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
d_near_static: 0.6083988431518047
d_near_dynamic: 1.1864067323000889
