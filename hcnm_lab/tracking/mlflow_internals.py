"""Every part of MLflow's private API the tracking uses, in one place.

The tracking reaches past MLflow's public API in four places, all here: where a
process's SQL engines are kept (:func:`sql_engines`), how to set the tracking URI for a
block only (:func:`tracking_uri_set`), a run's artifact repository from its URI
(:func:`artifact_repository`), and the SQLite store's tables (:class:`SqliteBatches`).
``tests/test_mlflow_internals.py`` checks each against the installed MLflow, and that no
other module imports MLflow's internals.

MLflow's SQL store writes a ``log_batch`` through its ORM, row by row: a run's 335 metric
rows and 81 params took 73 ms (a micro-benchmark, 2026-12-25), the largest part of what
a paper sweep's logging costs. :class:`SqliteBatches` writes the same rows into the same
tables of an SQLite store with SQLAlchemy Core, in one transaction (17 ms), after MLflow's
own checks of the batch, and ends a run with one ``UPDATE``. It is used only where it is
known to write what MLflow would: an SQLite store (the default) whose schema is at
:data:`WRITTEN_FOR_SCHEMA`, the revision it was checked against. Any other store (a
tracking server, another database, a schema MLflow has migrated) is written by MLflow's
client, as before. ``tests/test_mlflow_internals.py`` writes the same batch both ways and
compares every row, and fails, by name, on an MLflow whose schema moved.

Written for MLflow 3.18 (the version pinned in constraints.txt); MLflow's table models
(``SqlMetric``, ``SqlLatestMetric``, ``SqlParam``, ``SqlRun``), its checks of a batch
(``mlflow.utils.validation``) and its value sanitizing are used as they are, so that only
the way rows reach the tables is this module's.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from contextlib import AbstractContextManager
from typing import Any

#: The alembic revision of MLflow's SQL schema :class:`SqliteBatches` writes: what
#: ``alembic_version`` holds in a store made by the pinned MLflow.
WRITTEN_FOR_SCHEMA = "f4a9b2c7d1e6"


def sql_engines() -> dict[str, Any]:
    """MLflow's SQLAlchemy engines in this process, by database URI
    (``SqlAlchemyStore._engine_map``: one per URI, kept for the process)."""
    from mlflow.store.tracking.sqlalchemy_store import SqlAlchemyStore

    return dict(SqlAlchemyStore._engine_map)


def tracking_uri_set(uri: str) -> AbstractContextManager[None] | None:
    """A context that sets MLflow's tracking URI to ``uri`` and puts the last one back
    (``mlflow.tracking._tracking_service.utils._use_tracking_uri``); None for an MLflow
    without it."""
    try:
        from mlflow.tracking._tracking_service.utils import _use_tracking_uri
    except ImportError:
        return None
    return _use_tracking_uri(uri)


def artifact_repository(artifact_uri: str, tracking_uri: str) -> Any:
    """The artifact repository of a run whose artifacts live at ``artifact_uri``
    (MLflow's registry of repositories; the client would load the whole run from the
    store to find it at every upload)."""
    from mlflow.store.artifact.artifact_repository_registry import get_artifact_repository

    return get_artifact_repository(artifact_uri, tracking_uri=tracking_uri)


def sqlite_batches(client: Any) -> SqliteBatches | None:
    """A :class:`SqliteBatches` for ``client``'s store, or None where MLflow's client
    must write (not an SQLite store, or its schema is not at :data:`WRITTEN_FOR_SCHEMA`)."""
    from mlflow.store.tracking.sqlalchemy_store import SqlAlchemyStore

    st = getattr(getattr(client, "_tracking_client", None), "store", None)
    if not isinstance(st, SqlAlchemyStore) or st.engine.dialect.name != "sqlite":
        return None
    return SqliteBatches(client, st) if schema_revision(st) == WRITTEN_FOR_SCHEMA else None


def schema_revision(st: Any) -> str | None:
    """The alembic revision of an SQL store's schema (None if it has none)."""
    import sqlalchemy

    with st.engine.connect() as conn:
        try:
            return conn.execute(sqlalchemy.text("SELECT version_num FROM alembic_version")
                                ).scalar()
        except sqlalchemy.exc.OperationalError:
            return None


class SqliteBatches:
    """``log_batch`` and ``set_terminated`` of :class:`mlflow.tracking.MlflowClient`, for
    an SQLite store, each one transaction of SQLAlchemy Core statements on MLflow's
    tables. What MLflow checks, this checks with MLflow's functions: the batch's keys,
    values and sizes, that the run is active. A batch holding a metric the run already
    has (MLflow skips those) is handed to MLflow's own ``log_batch``."""

    def __init__(self, client: Any, st: Any) -> None:
        """``client``, an :class:`mlflow.tracking.MlflowClient`, and ``st``, its SQLite
        store (:func:`sqlite_batches` finds both)."""
        from mlflow.store.tracking.dbmodels.models import (
            SqlLatestMetric,
            SqlMetric,
            SqlParam,
            SqlRun,
        )

        self.client = client
        self.store = st
        self.metrics = SqlMetric.__table__
        self.latest = SqlLatestMetric.__table__
        self.params = SqlParam.__table__
        self.runs = SqlRun.__table__

    def log_batch(self, run_id: str, metrics: Sequence[Any] = (),
                  params: Sequence[Any] = ()) -> None:
        """Store ``metrics`` (:class:`mlflow.entities.Metric`) and ``params``
        (:class:`mlflow.entities.Param`) of run ``run_id``, as
        ``MlflowClient.log_batch`` would: a metric's row in ``metrics`` (NaN and the
        infinities sanitized as MLflow does, a repeated one once), each key's latest
        (by step, timestamp, value) in ``latest_metrics``, a param's row in ``params``."""
        import sqlalchemy
        from mlflow.utils.validation import (
            _validate_batch_log_data,
            _validate_batch_log_limits,
            _validate_param_keys_unique,
            _validate_run_id,
        )

        _validate_run_id(run_id)
        metrics, params, _ = _validate_batch_log_data(list(metrics), list(params), [])
        _validate_batch_log_limits(metrics, params, [])
        _validate_param_keys_unique(params)
        rows, latest = self._metric_rows(run_id, metrics)
        try:
            with self.store.engine.begin() as conn:
                self._check_active(conn, run_id)
                if params:
                    conn.execute(sqlalchemy.insert(self.params),
                                 [{"key": p.key, "value": p.value, "run_uuid": run_id}
                                  for p in params])
                if rows:
                    conn.execute(sqlalchemy.insert(self.metrics), rows)
                    conn.execute(self._upsert_latest(), latest)
        except sqlalchemy.exc.IntegrityError:
            # a row the run already has (a metric logged again, a param set before):
            # MLflow's own path skips or refuses it
            self.client.log_batch(run_id, metrics=metrics, params=params)

    def _metric_rows(self, run_id: str, metrics: list[Any]
                     ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """The batch's rows of ``metrics`` (each distinct one once, as MLflow keeps them)
        and, per key, the latest of them for ``latest_metrics``."""
        rows: dict[tuple[Any, ...], dict[str, Any]] = {}
        latest: dict[str, dict[str, Any]] = {}
        for m in metrics:
            is_nan, value = self.store.sanitize_metric_value(m.value)
            row = {"key": m.key, "value": value, "timestamp": m.timestamp, "step": m.step,
                   "is_nan": is_nan, "run_uuid": run_id}
            rows.setdefault((m.key, value, m.timestamp, m.step, is_nan), row)
            was = latest.get(m.key)
            if was is None or ((m.step, m.timestamp, value)
                               > (was["step"], was["timestamp"], was["value"])):
                latest[m.key] = row
        return list(rows.values()), list(latest.values())

    def _upsert_latest(self) -> Any:
        """A key's ``latest_metrics`` row inserted, or replaced where the new one is more
        recent by (step, timestamp, value), MLflow's order."""
        import sqlalchemy
        from sqlalchemy.dialects.sqlite import insert

        t = self.latest
        new = insert(t)
        return new.on_conflict_do_update(
            index_elements=[t.c.key, t.c.run_uuid],
            set_={k: new.excluded[k] for k in ("value", "timestamp", "step", "is_nan")},
            where=(sqlalchemy.tuple_(new.excluded.step, new.excluded.timestamp,
                                     new.excluded.value)
                   > sqlalchemy.tuple_(t.c.step, t.c.timestamp, t.c.value)))

    def set_terminated(self, run_id: str, status: str = "FINISHED",
                       end_time: int | None = None) -> None:
        """End run ``run_id`` with ``status`` at ``end_time`` (ms; now if None), as
        ``MlflowClient.set_terminated`` does."""
        import sqlalchemy
        from mlflow.entities import RunStatus

        status = RunStatus.to_string(RunStatus.from_string(status))  # MLflow's check
        end = int(time.time() * 1000) if end_time is None else end_time
        with self.store.engine.begin() as conn:
            self._check_active(conn, run_id)
            conn.execute(sqlalchemy.update(self.runs)
                         .where(self.runs.c.run_uuid == run_id)
                         .values(status=status, end_time=end))

    def _check_active(self, conn: Any, run_id: str) -> None:
        """MLflow's refusal of a write to a run that is missing or deleted."""
        import sqlalchemy
        from mlflow.exceptions import MlflowException
        from mlflow.protos.databricks_pb2 import INVALID_STATE, RESOURCE_DOES_NOT_EXIST

        stage = conn.execute(sqlalchemy.select(self.runs.c.lifecycle_stage)
                             .where(self.runs.c.run_uuid == run_id)).scalar()
        if stage is None:
            raise MlflowException(f"Run with id={run_id} not found",
                                  RESOURCE_DOES_NOT_EXIST)
        if stage != "active":
            raise MlflowException(f"The run {run_id} must be in the 'active' state. "
                                  f"Current state is {stage}.", INVALID_STATE)
