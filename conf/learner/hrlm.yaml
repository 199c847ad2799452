# HRLM: hierarchical SMDP Q-learning (Eq. 3; docs/model.md §5) on the same hierarchy and reward.
# docs/model.md §5's values, then the tuned ones of tuned/hrlm.yaml (python -m hcnm_lab.tune
# learner=hrlm, the same budget as HCNM's; docs/tuning.md). ~learner/tuned@learner runs
# these untuned values.
defaults:
  - _self_
  - optional tuned@_here_: hrlm
name: hrlm
structure: hierarchical
condition_on_state: true
alpha: 0.1           # learning rate
discount: 0.9        # g per tick; a behaviour of tau ticks discounts by g^tau
eps0: 1.0
eps_decay: 0.99      # per decision
eps_min: 0.01
# As HCNM's temperature floor (an addition, off here): after c collisions in a row
# epsilon is at least eps_min * collision_reheat^c, at most reheat_max.
collision_reheat: 1.0
reheat_max: 1.0
q_init: 0.0
goal_reward: 1.0
collision_reward: -1.0
init_from: null
# Evaluation rounds, learning off: final (epsilon-greedy at the epsilon learning ended
# at, as HCNM's); learned (argmax Q among the options tried); selection (argmax Q over
# all, where an untried option's q_init can beat every tried one).
eval_policy: final
