# Written by python -m hcnm_lab.tune learner=hcnm: trial 0 of 20, the reference (trial 0): none of the 4 other trials validated on seeds 200000-200049 converged more often by a Newcombe 95% interval above 0; study objective 0.0635 on seeds 100000-100019.
# Converged share there: mixed 0.14, dynamic 0.06, static 0.06, utrap 0.02.
# Journal: docs/tuning/readings/recovery_end/hcnm.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
# Overrides for every run: sim.recovery=end
steps_per_temperature: 1
kb_t0: 10000.0
cooling: 0.9
t_min: 0.05
collision_reheat: 1.2
