# Log every round to MLflow. uri null -> sqlite:///<directory you ran from>/mlflow.db;
# set tracking.uri=http://127.0.0.1:5000 for a tracking server.
name: mlflow
uri: null
experiment: null     # null -> derived: the experiment preset's name, else hcnm-<scene>
artifacts: true
# The two figures of a run (paths.png, path_probabilities.png). null -> drawn for single
# runs, not in a sweep's jobs (a fifth of the paper sweep's CPU); python -m hcnm_lab.draw
# draws stored runs' figures later, the same pixels (docs/tracking.md).
figures: null
progress: null       # null -> on for single runs, off in sweeps
# true: a helper process does the logging while the run simulates (one per Python
# process, reused by its runs); false: the run's own thread waits for every store call.
background: true
# With background: the helper stores a run's rounds (metrics, then trajectories) at most
# this many seconds after they end, together: one store call for several rounds (0: each
# round at once). A run that fails or is interrupted stores what it had first.
flush_interval_s: 1.0
