# HRLM's search space for python -m hcnm_lab.tune: the Q-learning rate and discount and
# the exploration schedule (epsilon_n = max(eps_min, eps_0 decay^n)), plus the reheating
# that HCNM gets on its temperature: five keys, as HCNM's.
space:
  alpha: {low: 0.01, high: 0.5, log: true}
  discount: {low: 0.8, high: 0.99}
  eps_decay: {low: 0.95, high: 0.9995}
  eps_min: {low: 0.001, high: 0.1, log: true}
  collision_reheat: {low: 1.0, high: 1.5}
# Tried first, counted in the budget: docs/model.md §5's values (no reheating), the reference that
# --validate keeps unless a trial beats it there, and the defaults before this tuner.
enqueue:
  - {alpha: 0.1, discount: 0.9, eps_decay: 0.99, eps_min: 0.01, collision_reheat: 1.0}
  - {alpha: 0.05, discount: 0.9, eps_decay: 0.99, eps_min: 0.01, collision_reheat: 1.2}
