# Log nothing (quick trials, benchmarks).
name: none
uri: null
experiment: null
artifacts: false
figures: false
progress: false
background: false
flush_interval_s: 1.0     # unused without a store (conf/tracking/mlflow.yaml)
