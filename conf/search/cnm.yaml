# The single CNM's search space: the same as HCNM's (conf/search/hcnm.yaml), since it
# shares HCNM's orientation, update, selection and cooling (Sec. 4.2.2; docs/model.md §5).
space:
  steps_per_temperature: {low: 1, high: 20, log: true, int: true}  # 1: the literal reading
  kb_t0: {low: 1.0, high: 10000.0, log: true}
  cooling: {low: 0.8, high: 0.99}
  t_min: {low: 0.005, high: 0.5, log: true}
  collision_reheat: {low: 1.0, high: 1.5}
# Tried first, counted in the budget: the paper's schedule (cooling at every decision from
# K_B T_0 = 10000 with lambda 0.9, Sec. 4.2.1) with the floor and reheating of the
# defaults before this tuner, and those defaults (10 decisions per temperature). The
# first is the reference that --validate keeps unless a trial beats it there.
enqueue:
  - {steps_per_temperature: 1, kb_t0: 10000.0, cooling: 0.9, t_min: 0.05, collision_reheat: 1.2}
  - {steps_per_temperature: 10, kb_t0: 10000.0, cooling: 0.9, t_min: 0.05, collision_reheat: 1.2}
