# The orientation function (Eq. 5) and its error (docs/model.md §4): phi = |tanh(gamma * chi)|,
# chi = de/dt + zeta * e. Every learner learns from it (HRLM's reward is built from the
# same error): HCNM, the single CNM and HRLM are told the same things, each with the
# weights of its own study where it had one (as with the sensing thresholds).
# Merged after this file: the learner's own error weights, where its tuner study chose
# them (python -m hcnm_lab.tune learner=<name> search=orientation --validate writes
# conf/orientation/tuned/<learner>.yaml; docs/tuning.md). The values below are docs/model.md §4's
# starting values, for a learner without a study (a plugin's).
defaults:
  - _self_
  - optional tuned@_here_: ${learner}
gamma: 0.5      # the model's starting value: gamma * zeta * e_max stays near 1 (no saturation)
zeta: 1.5       # 1/s; >= speed / goal_tolerance = 1.33 keeps chi >= 0 until the goal
w_head: 0.3     # e_goal = d_goal / d_0 + w_head * |theta| / pi
w_obs: 0.3      # static / dynamic: + w_obs * e_obs of that kind
w_danger: 0.5   # dynamic: + w_danger when theta_d reads danger
