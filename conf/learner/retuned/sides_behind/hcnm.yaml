# Written by python -m hcnm_lab.tune learner=hcnm: trial 0 of 20, the reference (trial 0): none of the 4 other trials validated on seeds 200000-200049 converged more often by a Newcombe 95% interval above 0; study objective 0.8197 on seeds 100000-100019.
# Converged share there: mixed 0.46, dynamic 0.86, static 0.90, utrap 0.98.
# Journal: docs/tuning/readings/sides_behind/hcnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: subtasks.side_deg=180
steps_per_temperature: 1
kb_t0: 10000.0
cooling: 0.9
t_min: 0.05
collision_reheat: 1.2
