# Print one line per round to the terminal; store nothing.
name: console
uri: null
experiment: null
artifacts: false
figures: false
progress: true
background: false
flush_interval_s: 1.0     # unused without a store (conf/tracking/mlflow.yaml)
