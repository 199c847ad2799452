# Written by python -m hcnm_lab.tune learner=cnm search=sensing: trial 1 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.305 [0.223, 0.382] (Newcombe 95%); study objective 0.3901 on seeds 100000-100019.
# Converged share there: mixed 0.50, dynamic 0.18, static 0.54, utrap 0.40.
# Journal: docs/tuning/cnm-sensing.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
d_near_static: 0.5
d_near_dynamic: 1.5
