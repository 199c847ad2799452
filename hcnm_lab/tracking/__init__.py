"""Tracking writers: where a run's records go (console, MLflow, nowhere).

Writers are chosen by ``tracking.name`` from :data:`hcnm_lab.core.registry.TRACKERS` and
built at the edge (the app); the runner only calls ``log_round`` and ``log_summary`` of
the protocol in ``writer`` (which also holds the null writer and the fan-out of several
writers). ``console`` prints rows; ``mlflow_writer`` logs one run to MLflow, by default
from a helper process (``background`` is the run's side, ``helper`` the helper's);
``spec`` describes the run for it as plain data; ``store`` names and finds runs; ``ui``
tags experiments for MLflow's UI; ``sweep`` is the multirun callback (the parent run,
progress, the failure count). Writers see plain data only (records, a
:class:`~hcnm_lab.core.layout.RunLayout`, a learner's state dict).

Importing this package, or any module of it, changes nothing in the environment: MLflow's
settings for this project's processes (telemetry off, a dead server failing a run in
seconds) are put there by :func:`hcnm_lab.tracking.environment.apply` where MLflow is
about to be used.
"""
