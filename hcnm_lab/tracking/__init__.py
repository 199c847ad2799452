"""Tracking writers: where a run's records go (console, MLflow, nowhere).

Writers are chosen by ``tracking.name`` from :data:`hcnm_lab.registry.TRACKERS` and
built at the edge (the app); the runner only calls ``log_round`` and ``log_summary``.

Importing this package turns MLflow's anonymous usage telemetry off unless the
environment already says otherwise (``MLFLOW_DISABLE_TELEMETRY=false`` keeps it on):
MLflow 3 starts a client on import that calls home from a thread and, at exit, waits up
to a second for each of its threads, about 0.7 s of every short job's wall time here.
"""

import os

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
