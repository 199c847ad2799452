"""MLflow's SQLite store written directly (hcnm_lab/tracking/mlflow_internals.py): the same
batch written by MLflow's client and by SqliteBatches gives the same rows in every table
it touches, and what MLflow refuses is refused; an MLflow whose schema moved fails here,
by name, and is written by MLflow's client until the module is checked against it."""

from __future__ import annotations

import math
import sqlite3
import time

import pytest
from mlflow.entities import Metric, Param
from mlflow.exceptions import MlflowException

from hcnm_lab.tracking import store
from hcnm_lab.tracking.mlflow_internals import (
    WRITTEN_FOR_SCHEMA,
    SqliteBatches,
    schema_revision,
    sqlite_batches,
)

#: Each test opens a real store (MLflow's import and a schema, about 3 s a worker).
pytestmark = pytest.mark.slow

#: Two batches of one run, as a run's writer sends them: the first with the awkward values
#: MLflow sanitizes (NaN, the infinities) and a metric repeated within the batch; the
#: second moving some keys' latest values on and logging an older step of another.
FIRST = [Metric("round/success", 1.0, 1000, 1), Metric("round/success", 0.0, 1001, 2),
         Metric("round/path_ratio", math.nan, 1000, 1),
         Metric("round/path_ratio", math.inf, 1001, 2),
         Metric("round/min_clearance_m", -math.inf, 1001, 2),
         Metric("round/collisions", 3.0, 1000, 1), Metric("round/collisions", 3.0, 1000, 1),
         Metric("learner/temperature", 0.5, 1002, 2), Metric("learner/temperature", 0.7, 1001, 2)]
SECOND = [Metric("round/success", 1.0, 2000, 3), Metric("round/path_ratio", 1.25, 2000, 3),
          Metric("round/collisions", 9.0, 900, 0), Metric("run/converged_round", 3.0, 2001, 3)]
PARAMS = [Param(f"learner.p{i:03d}", str(i * 0.5)) for i in range(130)]


@pytest.fixture
def client(tmp_path):
    return store.open_store(f"sqlite:///{tmp_path / 'mlflow.db'}")


def rows(db, run_id: str) -> dict[str, list[tuple]]:
    """Every row run ``run_id`` has in the tables a batch touches, without the run's id."""
    con = sqlite3.connect(db)
    try:
        got = {t: con.execute(f"SELECT {cols} FROM {t} WHERE run_uuid = ? ORDER BY {cols}",
                              (run_id,)).fetchall()
               for t, cols in [("metrics", "key, value, timestamp, step, is_nan"),
                               ("latest_metrics", "key, value, timestamp, step, is_nan"),
                               ("params", "key, value"), ("tags", "key, value")]}
        got["runs"] = con.execute("SELECT status, lifecycle_stage, end_time IS NOT NULL FROM "
                                  "runs WHERE run_uuid = ?", (run_id,)).fetchall()
    finally:
        con.close()
    return got


def write(writes, run_id: str) -> None:
    for i in range(0, len(PARAMS), 100):  # MLflow takes 100 params a batch
        writes.log_batch(run_id, params=PARAMS[i:i + 100])
    writes.log_batch(run_id, metrics=FIRST)
    writes.log_batch(run_id, metrics=SECOND)


def test_the_pinned_mlflows_sqlite_store_is_written_directly(client):
    got = schema_revision(client._tracking_client.store)
    assert got == WRITTEN_FOR_SCHEMA, (
        f"MLflow's SQL schema is at revision {got}, not {WRITTEN_FOR_SCHEMA}: check "
        "hcnm_lab/tracking/mlflow_internals.py against its tables (this module's tests), "
        "then set WRITTEN_FOR_SCHEMA")
    assert isinstance(sqlite_batches(client), SqliteBatches)


def test_a_batch_is_stored_as_mlflow_stores_it(client, tmp_path):
    exp = client.create_experiment("x")
    by_mlflow = client.create_run(exp, tags={"scene": "mixed"}, run_name="r").info.run_id
    direct = client.create_run(exp, tags={"scene": "mixed"}, run_name="r").info.run_id
    write(client, by_mlflow)
    writes = sqlite_batches(client)
    writes.client = None  # every row written here, none handed to MLflow's log_batch
    write(writes, direct)
    want, got = rows(tmp_path / "mlflow.db", by_mlflow), rows(tmp_path / "mlflow.db", direct)
    assert len(want["metrics"]) == len(FIRST) + len(SECOND) - 1  # the repeat kept once
    assert got == want
    for key in {m.key for m in FIRST + SECOND}:  # and read back through MLflow
        assert ([(m.step, m.timestamp, repr(m.value))  # repr: NaN equal to NaN
                 for m in client.get_metric_history(direct, key)]
                == [(m.step, m.timestamp, repr(m.value))
                    for m in client.get_metric_history(by_mlflow, key)]), key
    a, b = client.get_run(by_mlflow).data, client.get_run(direct).data
    assert b.params == a.params and len(b.params) == len(PARAMS)
    assert b.metrics == a.metrics and b.metrics["round/collisions"] == 3.0

    client.set_terminated(by_mlflow, "KILLED")
    writes.set_terminated(direct, "KILLED")
    want, got = rows(tmp_path / "mlflow.db", by_mlflow), rows(tmp_path / "mlflow.db", direct)
    assert got == want and got["runs"] == [("KILLED", "active", 1)]
    assert client.get_run(direct).info.end_time >= int(time.time() * 1000) - 60_000


def test_a_metric_logged_again_is_skipped_and_a_param_changed_is_refused(client, tmp_path):
    exp = client.create_experiment("x")
    run_id = client.create_run(exp).info.run_id
    writes = sqlite_batches(client)
    writes.log_batch(run_id, metrics=FIRST[:2], params=PARAMS[:1])
    writes.log_batch(run_id, metrics=FIRST[:3], params=PARAMS[:1])  # as MLflow: no error
    assert len(rows(tmp_path / "mlflow.db", run_id)["metrics"]) == 3
    with pytest.raises(MlflowException, match="Changing param values is not allowed"):
        writes.log_batch(run_id, params=[Param(PARAMS[0].key, "another")])


def test_what_mlflow_refuses_is_refused(client):
    exp = client.create_experiment("x")
    run_id = client.create_run(exp).info.run_id
    writes = sqlite_batches(client)
    with pytest.raises(MlflowException, match="Invalid value"):
        writes.log_batch(run_id, metrics=[Metric("round/x", "one", 1, 1)])
    with pytest.raises(MlflowException, match="params"):  # over MLflow's 100 a batch
        writes.log_batch(run_id, params=PARAMS[:101])
    with pytest.raises(Exception, match="Could not get run status"):  # as MLflow says it
        writes.set_terminated(run_id, "DONE")
    client.delete_run(run_id)
    with pytest.raises(MlflowException, match="must be in the 'active' state"):
        writes.log_batch(run_id, metrics=FIRST)
    with pytest.raises(MlflowException, match="must be in the 'active' state"):
        writes.set_terminated(run_id, "FINISHED")
    with pytest.raises(MlflowException, match="not found"):
        writes.log_batch("0" * 32, metrics=FIRST)


def test_another_schema_or_store_is_left_to_mlflow(client, tmp_path):
    con = sqlite3.connect(tmp_path / "mlflow.db")
    with con:
        con.execute("UPDATE alembic_version SET version_num = 'a0b1c2d3e4f5'")
    con.close()
    assert sqlite_batches(client) is None
    assert sqlite_batches(store.client("http://127.0.0.1:9")) is None


def test_the_other_internals_do_what_the_tracking_needs_of_them(client, tmp_path):
    import mlflow

    from hcnm_lab.tracking.mlflow_internals import (
        artifact_repository,
        sql_engines,
        tracking_uri_set,
    )

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    assert uri in sql_engines()  # the engine store.open_store's client opened
    before = mlflow.get_tracking_uri()
    with tracking_uri_set(uri):
        assert mlflow.get_tracking_uri() == uri
    assert mlflow.get_tracking_uri() == before
    run = client.create_run(client.create_experiment("x"))
    (tmp_path / "a.txt").write_text("a")
    artifact_repository(run.info.artifact_uri, uri).log_artifact(str(tmp_path / "a.txt"))
    assert [f.path for f in client.list_artifacts(run.info.run_id)] == ["a.txt"]


def test_nothing_else_imports_mlflows_internals():
    """Every Python file of the project: only mlflow_internals.py imports from MLflow's
    store, utils or protos modules, a module or name of MLflow's with a leading
    underscore, or reads the attributes it reads."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    files = [*(root / "hcnm_lab").rglob("*.py"), *(root / "hydra_plugins").rglob("*.py"),
             *(root / "plugins").glob("*/src/**/*.py")]
    inner = ("mlflow.store", "mlflow.utils", "mlflow.protos")
    found = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names if a.name.startswith("mlflow")]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("mlflow"):
                names = [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Attribute):
                names = ["mlflow." + node.attr] if node.attr in {"_engine_map",
                                                                  "_tracking_client"} else []
            else:
                continue
            if any(n.startswith(inner) or any(part.startswith("_") for part in n.split("."))
                   for n in names):
                found.add(path.relative_to(root).as_posix())
    assert found == {"hcnm_lab/tracking/mlflow_internals.py"}, found
