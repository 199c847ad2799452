# Written by python -m hcnm_lab.tune learner=hcnm search=orientation: trial 0 of 20, the reference (trial 0): none of the 3 other trials validated on seeds 200000-200049 converged more often by a Newcombe 95% interval above 0; study objective 0.9850 on seeds 100000-100019.
# Converged share there: mixed 0.96, dynamic 0.94, static 0.98, utrap 1.00.
# Journal: docs/tuning/hcnm-orientation.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
w_head: 0.3
w_obs: 0.3
w_danger: 0.5
