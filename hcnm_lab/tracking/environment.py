"""MLflow's settings for this project's processes, put in the environment by
:func:`apply` where a process is about to use MLflow (every command line's ``main``, the
tracking helpers, and the functions that open a store or a writer). Importing any module
of the package changes nothing; a setting the environment already has wins.

- ``MLFLOW_DISABLE_TELEMETRY=true``: MLflow's anonymous usage telemetry off (a sweep of
  hundreds of jobs on cluster nodes should not call home from each of them);
  ``MLFLOW_DISABLE_TELEMETRY=false`` keeps it on. MLflow reads it when it is imported,
  so :func:`apply` runs before the first ``import mlflow`` of each of these paths.
- A tracking server that stops answering: MLflow's defaults retry a request 7 times with
  a backoff factor of 2 and a 120 s timeout, so a run whose server died crawled on for
  many minutes (one round in about 40 s, seen here) before failing. These fail a run in
  seconds when the server is gone (about 10 s: retries after 0, 2 and 4 s, each with up
  to 1 s of jitter) and still ride out a blip.
"""

from __future__ import annotations

import os

#: Variable -> the value this project's processes get unless the environment has one.
DEFAULTS = {
    "MLFLOW_DISABLE_TELEMETRY": "true",
    "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "3",
    "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR": "1",
    "MLFLOW_HTTP_REQUEST_TIMEOUT": "30",
}


def apply() -> None:
    """Put each of :data:`DEFAULTS` in ``os.environ`` where it is not set (the helper
    processes started afterwards inherit them)."""
    for key, value in DEFAULTS.items():
        os.environ.setdefault(key, value)


def setting(key: str) -> str:
    """The value MLflow will see for ``key``: the environment's, else :data:`DEFAULTS`'."""
    return os.environ.get(key, DEFAULTS[key])
