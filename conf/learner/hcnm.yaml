# HCNM (Sec. 3; SPEC 4). Values are the paper's or SPEC's starting values unless a
# comment says what was tuned and why.
name: hcnm
structure: hierarchical
update: boltzmann          # boltzmann | linear
# Level 2+ conditioned on the discrete state too (SPEC 4). Measured both (20 seeds,
# with the tuned values below): true 100/90/90/100% converged in static/dynamic/mixed/
# utrap, false (the paper's literal S_ij = {a_ij}) 70/50/30/95%.
condition_on_state: true
kb_t0: 10000.0             # K_B T_0 (Sec. 4.2.1)
cooling: 0.9               # lambda, static scenes (Sec. 4.2.1); 0.95 with movers (Sec. 4.2.2)
steps_per_temperature: 10  # SA Step 5: decisions per temperature (SPEC 4)
# Tuned (SPEC start 1e-6): the annealing ends at the scale of delta differences, so the
# Metropolis step still accepts near-equal behaviours (V gap 0.01: ~80%) but not ones
# that collided (gap ~0.3: e^-6). At 1e-6 selection froze into repeated identical
# collisions. 20 seeds: static 95 -> 100%, mixed 85 -> 90% converged at 0.03; with
# collision_reheat 1.2, 100 seeds (200-299): 0.03 99/95/86/97%, 0.05 98/94/90/98%.
t_min: 0.05
# Added (neither the paper nor SPEC has it): simulated-annealing reheating. After c
# collisions in a row the temperature floor is t_min * collision_reheat^c, at most
# reheat_max; one behaviour without a collision (or a new round) ends it. Without it a
# state whose every option has collided somewhere (an aliased corner) keeps choosing
# the one whose remembered delta is least bad, from the same restored pose: hundreds of
# collisions a round, the cause of most failed runs. 100 seeds (200-299), converged in
# static/dynamic/mixed/utrap (t_min 0.03): 1.0 (off) 87/86/82/94%, 1.2 99/95/86/97%, 1.5
# 100/96/84/93%; with no reheat_max, 1.1 99/93/82/96%, 1.2 98/89/84/94%. HRLM has the
# same mechanism on epsilon.
collision_reheat: 1.2
reheat_max: 1.0            # the scale of |delta|: hotter, the operant update stops moving P
p_min: 0.001               # Theorem 1 bounds
p_max: 0.999
beta: 0.5                  # value-memory smoothing
v_init: 1.0                # optimistic: untried behaviours get tried
eta: 0.1                   # linear update only
delta_scale: 0.05          # linear update only
init_from: null            # path to a saved learner state JSON (warm start)
