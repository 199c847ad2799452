# A2C (Mnih et al. 2016) from Stable-Baselines3 on the single CNM's action set:
# hcnm_lab_sb3/learner.py, with SB3's own defaults.
name: a2c
algorithm: A2C
policy: MlpPolicy
structure: single
condition_on_state: true
observation: discrete
reward: orientation
schedule_steps: 100000
eval_policy: final
torch_threads: 1
init_from: null
hyperparams:               # SB3 2.9.2's A2C defaults
  learning_rate: 7.0e-4
  n_steps: 5
  gamma: 0.99
  gae_lambda: 1.0
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
