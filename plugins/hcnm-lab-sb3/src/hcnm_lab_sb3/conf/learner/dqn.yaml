# DQN (Mnih et al. 2015) from Stable-Baselines3 on the single CNM's action set (every
# distinct leaf behaviour of Table I): hcnm_lab_sb3/learner.py. hyperparams are SB3's own
# defaults (the literal reading: no tuning); python -m hcnm_lab.tune learner=dqn
# tunes them with rl-zoo's ranges on the tuning seeds.
defaults:
  - _self_
  - optional tuned@_here_: dqn   # written by the tuner, if it ran (conf/learner/tuned/dqn.yaml)
name: dqn
algorithm: DQN
policy: MlpPolicy
structure: single
condition_on_state: true   # only the records' bookkeeping (the network sees the observation)
observation: discrete      # the chosen sub-task and its state (or: raw, ten readings)
reward: orientation        # Eq. 5's delta, the chosen sub-task's error (or: single)
schedule_steps: 100000     # decisions over which epsilon falls (SB3's total_timesteps)
eval_policy: final         # evaluation: epsilon-greedy at the final epsilon (or: selection)
torch_threads: 1
init_from: null
hyperparams:               # SB3 2.9.2's DQN defaults
  learning_rate: 1.0e-4
  buffer_size: 1000000
  learning_starts: 100
  batch_size: 32
  tau: 1.0
  gamma: 0.99              # per decision (one leaf behaviour)
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 10000
  exploration_fraction: 0.1
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.05
