# The cognitive models' parameters before tuning (HCNM, Sec. 3; the single CNM, Sec. 4.2.2;
# docs/model.md §4): the paper's values where it gives them, the model's starting values elsewhere, and
# additions switched off. conf/learner/hcnm.yaml and cnm.yaml start from here and merge
# their tuned values (conf/learner/tuned/<name>.yaml, written by python -m hcnm_lab.tune);
# ~learner/tuned@learner on the command line runs these untuned values.
structure: hierarchical
update: boltzmann          # boltzmann | linear
# Level 2+ conditioned on the discrete state too (docs/model.md §4). Measured both (20 seeds,
# hand-tuned values of the time): true 100/90/90/100% converged in static/dynamic/mixed/
# utrap, false (the paper's literal S_ij = {a_ij}) 70/50/30/95%.
condition_on_state: true
# The annealing schedule (searched together by the tuner: conf/search/hcnm.yaml).
kb_t0: 10000.0             # K_B T_0 (Sec. 4.2.1)
cooling: 0.9               # lambda (Sec. 4.2.1; 0.95 when the mover is added, Sec. 4.2.2)
# lambda in a scene with a mover; null keeps cooling everywhere (today's reading), 0.95 is
# the paper's "the robot needs to explore more" when the mover is added (docs/choices.md)
mover_cooling: null
# T = lambda^n T_0 with n "the total number of iterations" (Sec. 3.2.1): cool at every
# decision (1, the literal reading); n > 1 is SA Step 5's "n times at each temperature".
steps_per_temperature: 1
t_min: 1.0e-6              # floor of K_B T (the model's start; the paper's T -> 0)
# An addition (neither the paper nor docs/model.md has it), off here: after c collisions in a row
# the temperature floor is t_min * collision_reheat^c, at most reheat_max; one behaviour
# without a collision (or a new round) ends it. HRLM has the same on epsilon.
collision_reheat: 1.0
reheat_max: 1.0            # the scale of |delta|: hotter, the operant update stops moving P
p_min: 0.001               # Theorem 1 bounds
p_max: 0.999
beta: 0.5                  # value-memory smoothing
v_init: 1.0                # optimistic: untried behaviours get tried
eta: 0.1                   # linear update only
delta_scale: 0.05          # linear update only
init_from: null            # path to a saved learner state JSON (warm start)
# What a warm start (init_from) keeps: both P and V, P only or V only; and whether the
# temperature restarts at T_0 (the paper's transfer, Sec. 4.2.2) or goes on from the
# saved schedule position.
carry: both
restart_temperature: true
# Evaluation rounds play the policy learned, with learning off: final (the selection rule
# at the temperature learning ended at, reheating included: the automaton as it acts once
# trained); learned (at each node the most probable option, P of Eq. 4, among those tried:
# deterministic, it repeats a colliding choice in an aliased state: 1% / 1% / 30% / 0%
# reached the goal in static / dynamic / mixed / utrap, 100 fresh seeds, docs/tuning.md);
# selection (the selection rule at zero temperature: argmax V, untried options first).
eval_policy: final
# The single structure's error: all (every term its union state implies: goal, heading,
# static and mover proximity, danger; docs/model.md §5) | dynamic (the dynamic-avoidance error
# alone, which says nothing of static obstacles).
single_error: all
