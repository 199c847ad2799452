# DQN's search space for python -m hcnm_lab.tune learner=dqn: rl-zoo's ranges
# (rl_zoo3/hyperparams_opt.py, sample_dqn_params) as the tuner's numeric ranges, six keys
# (HCNM's and HRLM's spaces have five). rl-zoo's categorical choices become integer or
# float ranges over the same span (gamma 0.9-0.9999, target_update_interval 1-20000,
# train_freq 1-1000, log scale); learning_rate stops at 1e-2 instead of rl-zoo's 1 (a
# rate of 1 diverges on every seed here); buffer_size, batch_size and the network keep
# SB3's defaults.
space:
  learner:
    hyperparams:
      learning_rate: {low: 1.0e-5, high: 1.0e-2, log: true}
      gamma: {low: 0.9, high: 0.9999}
      exploration_fraction: {low: 0.0, high: 0.5}
      exploration_final_eps: {low: 0.0, high: 0.2}
      target_update_interval: {low: 1, high: 20000, log: true, int: true}
      train_freq: {low: 1, high: 1000, log: true, int: true}
# Tried first, counted in the budget: SB3's defaults (conf/learner/dqn.yaml), the
# reference --validate keeps unless a trial beats it there.
enqueue:
  - learner:
      hyperparams: {learning_rate: 1.0e-4, gamma: 0.99, exploration_fraction: 0.1,
                    exploration_final_eps: 0.05, target_update_interval: 10000,
                    train_freq: 4}
