# Written by python -m hcnm_lab.tune learner=hrlm: trial 14 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.165 [0.071, 0.255] (Newcombe 95%); study objective 0.7437 on seeds 100000-100019.
# Converged share there: mixed 0.62, dynamic 0.54, static 0.72, utrap 1.00.
# Journal: docs/tuning/readings/sides_behind/hrlm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: subtasks.side_deg=180
alpha: 0.08058574650165352
discount: 0.810992564952518
eps_decay: 0.9858373686048881
eps_min: 0.0027569766791109983
collision_reheat: 1.2199510892245038
