# Log nothing (quick trials, benchmarks).
name: none
uri: null
experiment: null
artifacts: false
figures: false
progress: false
background: false
