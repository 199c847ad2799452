# Written by python -m hcnm_lab.tune learner=ppo: trial 18 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.760 [0.694, 0.814] (Newcombe 95%); study objective 0.7552 on seeds 100000-100019.
# Converged share there: mixed 0.68, dynamic 0.60, static 0.78, utrap 0.98.
# Journal: docs/tuning/ppo.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
hyperparams:
  learning_rate: 0.0005043745947188777
  gamma: 0.9065140234064636
  n_steps: 39
  ent_coef: 5.833663209435048e-06
  clip_range: 0.13174000829632987
  gae_lambda: 0.8047015039044324
