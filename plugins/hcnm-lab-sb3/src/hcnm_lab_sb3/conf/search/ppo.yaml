# PPO's search space for python -m hcnm_lab.tune learner=ppo: rl-zoo's ranges
# (rl_zoo3/hyperparams_opt.py, sample_ppo_params) as the tuner's numeric ranges, six keys
# (HCNM's and HRLM's spaces have five). rl-zoo's categorical choices become ranges over the
# same span (n_steps 8-2048, clip_range 0.1-0.4, gae_lambda 0.8-1.0, gamma 0.9-0.9999);
# learning_rate stops at 1e-2 instead of rl-zoo's 1; batch_size, n_epochs and the network
# keep SB3's defaults.
space:
  learner:
    hyperparams:
      learning_rate: {low: 1.0e-5, high: 1.0e-2, log: true}
      gamma: {low: 0.9, high: 0.9999}
      n_steps: {low: 8, high: 2048, log: true, int: true}
      ent_coef: {low: 1.0e-8, high: 0.1, log: true}
      clip_range: {low: 0.1, high: 0.4}
      gae_lambda: {low: 0.8, high: 1.0}
# Tried first, counted in the budget: SB3's defaults (conf/learner/ppo.yaml).
enqueue:
  - learner:
      hyperparams: {learning_rate: 3.0e-4, gamma: 0.99, n_steps: 2048, ent_coef: 1.0e-8,
                    clip_range: 0.2, gae_lambda: 0.95}
