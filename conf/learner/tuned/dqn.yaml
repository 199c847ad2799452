# Written by python -m hcnm_lab.tune learner=dqn: trial 17 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.780 [0.713, 0.831] (Newcombe 95%); study objective 0.7800 on seeds 100000-100019.
# Converged share there: mixed 0.52, dynamic 0.80, static 1.00, utrap 0.84.
# Journal: docs/tuning/dqn.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
hyperparams:
  learning_rate: 0.0010839585130116565
  gamma: 0.9164515332725339
  exploration_fraction: 0.03279621250937467
  exploration_final_eps: 0.059900998716601296
  target_update_interval: 11
  train_freq: 2
