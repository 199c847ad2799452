# Written by python -m hcnm_lab.tune learner=cnm search=orientation: trial 6 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.135 [0.037, 0.229] (Newcombe 95%); study objective 0.5548 on seeds 100000-100019.
# Converged share there: mixed 0.40, dynamic 0.26, static 0.56, utrap 0.94.
# Journal: docs/tuning/cnm-orientation.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
w_head: 0.34517608539967565
w_obs: 1.1646313382487206
w_danger: 0.06366472621237583
