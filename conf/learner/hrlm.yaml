# HRLM: hierarchical SMDP Q-learning (Eq. 3; SPEC 5) on the same hierarchy and reward.
name: hrlm
structure: hierarchical
condition_on_state: true
# alpha and eps_decay tuned (SPEC defaults 0.1, 0.99) by
#   python -m hcnm_lab.bench tune --learners hrlm --seeds 20 \
#       --grid learner.alpha=0.05,0.1,0.3 learner.eps_decay=0.99,0.995
# converged share static/dynamic/mixed/utrap (mean): 0.05/0.995 .85/.70/.55/.95 (.76),
# 0.1/0.995 .75/.75/.55/.95 (.75), 0.1/0.99 (SPEC) .75/.45/.65/.95 (.70), 0.05/0.99 (.73),
# 0.3/0.995 (.69), 0.3/0.99 (.65); a 10-seed pass over alpha 0.05-0.5 x decay
# 0.99-0.999 found nothing better (README).
# Re-tuned with collision_reheat (the same reheating HCNM got), 50 seeds (200-299):
#   python -m hcnm_lab.bench tune --learners hrlm --seeds 50 --seed-offset 200 --grid \
#       learner.alpha=0.05,0.1 learner.eps_decay=0.99,0.995 learner.eps_min=0.01,0.03 \
#       learner.collision_reheat=1.2
# best 0.05/0.99/0.01 .90/.82/.72/.96 (.85); 0.05/0.995/0.01 .92/.76/.72/.96 (.84);
# the other six .785-.845. Without reheating (1.0) the best of alpha 0.05-0.3 x decay
# 0.99/0.995 was .765 (at w_obs 1.0, which HRLM liked less than the shared 0.3).
# Re-checked after subtasks.d_near_dynamic became 1.5, 50 seeds (200-249), dynamic /
# mixed:  python -m hcnm_lab.bench tune --learners hrlm --seeds 50 --seed-offset 200 \
#     --scenes dynamic mixed --grid learner.alpha=0.05,0.1 learner.eps_decay=0.99,0.995
# 0.05/0.99 .80/.82, 0.1/0.99 .80/.82, 0.05/0.995 .82/.74, 0.1/0.995 .74/.82: kept.
alpha: 0.05          # learning rate
discount: 0.9        # g per tick; a behaviour of tau ticks discounts by g^tau
eps0: 1.0
eps_decay: 0.99      # per decision
eps_min: 0.01
# After c collisions in a row epsilon is at least eps_min * collision_reheat^c (at most
# reheat_max), as HCNM's temperature floor. 100 seeds (200-299), alpha 0.05 / decay
# 0.995: 1.0 76/71/70/96%, 1.2 90/82/76/97%, 1.5 88/79/72/95% converged.
collision_reheat: 1.2
reheat_max: 1.0
q_init: 0.0
goal_reward: 1.0
collision_reward: -1.0
init_from: null
