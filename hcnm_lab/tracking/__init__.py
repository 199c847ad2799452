"""Tracking writers: where a run's records go (console, MLflow, nowhere).

Writers are chosen by ``tracking.name`` from :data:`hcnm_lab.registry.TRACKERS` and
built at the edge (the app); the runner only calls ``log_round`` and ``log_summary`` of
the protocol in ``writer`` (which also holds the null writer and the fan-out of several
writers). ``console`` prints rows; ``mlflow_writer`` logs one run to MLflow, by default
from a helper process (``background`` is the run's side, ``helper`` the helper's);
``spec`` describes the run for it as plain data; ``store`` names and finds runs; ``ui``
tags experiments for MLflow's UI; ``sweep`` is the multirun callback (the parent run,
progress, the failure count). Writers see plain data only (records, a
:class:`~hcnm_lab.layout.RunLayout`, a learner's state dict).

Importing this package turns MLflow's anonymous usage telemetry off unless the
environment already says otherwise (``MLFLOW_DISABLE_TELEMETRY=false`` keeps it on): a
sweep of hundreds of jobs on cluster nodes should not call home from each of them. (It
is not a speed-up: fresh 10-round runs took 4.74 s with it off and 4.75 s with it on,
measured before the helper process.)
"""

import os

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
# A tracking server that stops answering: MLflow's defaults retry a request 7 times with
# a backoff factor of 2 and a 120 s timeout, so a run whose server died crawled on for
# many minutes (one round in about 40 s, seen here) before failing. These fail a run in
# seconds when the server is gone (about 10 s: retries after 0, 2 and 4 s, each with up
# to 1 s of jitter) and still ride out a blip; the environment's own values win.
for _key, _value in (("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "3"),
                     ("MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR", "1"),
                     ("MLFLOW_HTTP_REQUEST_TIMEOUT", "30")):
    os.environ.setdefault(_key, _value)
