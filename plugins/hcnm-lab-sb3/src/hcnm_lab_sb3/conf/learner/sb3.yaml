# Any Stable-Baselines3 algorithm that acts on a Discrete action space, by name:
# python -m hcnm_lab learner=sb3 learner.algorithm=A2C '+learner.hyperparams.n_steps=8'.
# hyperparams: the algorithm's own defaults unless given.
name: sb3
algorithm: PPO
policy: MlpPolicy
structure: single
condition_on_state: true
observation: discrete
reward: orientation
schedule_steps: 100000
eval_policy: final
torch_threads: 1
init_from: null
hyperparams: {}
