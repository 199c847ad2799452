# Written by python -m hcnm_lab.tune learner=hrlm search=sensing: trial 5 of 20, better than the reference (trial 0) on validation seeds 200000-200049: converged share +0.225 [0.147, 0.300] (Newcombe 95%); study objective 0.9591 on seeds 100000-100019.
# Converged share there: mixed 0.92, dynamic 0.88, static 0.82, utrap 1.00.
# Journal: docs/tuning/hrlm-sensing.jsonl; setup and every trial in docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.
d_near_static: 0.6938284901364232
d_near_dynamic: 1.8376595011731196
