# Written by python -m hcnm_lab.tune learner=cnm: trial 12 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.145 [0.073, 0.216] (Newcombe 95%); study objective 0.2141 on seeds 100000-100019.
# Converged share there: mixed 0.40, dynamic 0.04, static 0.32, utrap 0.18.
# Journal: docs/tuning/readings/sides_behind/cnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: subtasks.side_deg=180
steps_per_temperature: 1
kb_t0: 35.61507977537984
cooling: 0.9786681158206529
t_min: 0.17922487026923892
collision_reheat: 1.0897027058312094
