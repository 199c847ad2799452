# PPO (Schulman et al. 2017) from Stable-Baselines3 on the single CNM's action set (every
# distinct leaf behaviour of Table I): hcnm_lab_sb3/learner.py. hyperparams are SB3's own
# defaults (the literal reading: no tuning); python -m hcnm_lab.tune learner=ppo
# tunes them with rl-zoo's ranges on the tuning seeds.
defaults:
  - _self_
  - optional tuned@_here_: ppo   # written by the tuner, if it ran (conf/learner/tuned/ppo.yaml)
name: ppo
algorithm: PPO
policy: MlpPolicy
structure: single
condition_on_state: true   # only the records' bookkeeping (the network sees the observation)
observation: discrete      # the chosen sub-task and its state (or: raw, ten readings)
reward: orientation        # Eq. 5's delta, the chosen sub-task's error (or: single)
schedule_steps: 100000     # decisions over which a learning-rate schedule would run
eval_policy: final         # evaluation: sample the policy (or: selection, its likeliest)
torch_threads: 1
init_from: null
hyperparams:               # SB3 2.9.2's PPO defaults
  learning_rate: 3.0e-4
  n_steps: 2048            # decisions per rollout (rounds do not cut it)
  batch_size: 64
  n_epochs: 10
  gamma: 0.99              # per decision (one leaf behaviour)
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
