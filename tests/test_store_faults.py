"""Nothing lost: a store that cannot take a run's records stops the run before its first
tick, a store that fails mid-run ends it FAILED, runs started together never lose each
other, and every bad input is one line.

Every case runs ``python -m hcnm_lab`` as a user would, against real parts: SQLite files
made corrupt, read-only or unreachable, an artifact folder made unwritable mid-run, a
disk that fills up (a file-size limit, and a small tmpfs where one can be mounted), a
helper process killed, two processes started together, real Hydra calls. Cases that do
not depend on each other are started together (the suite stays fast on two cores). What
the store holds afterwards is checked with SQLite's integrity check and the MLflow
client: no run left RUNNING, no run missing.
"""

from __future__ import annotations

import json
import os
import re
import resource
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mlflow.tracking import MlflowClient

from hcnm_lab.core.errors import UserError
from hcnm_lab.testing import processes, small_disk, wait_for, within

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

# Figures off: these cases are about the store and the disk; drawing a run's two figures
# cost each run about 2 s (they are tested in test_tracking.py and test_draw.py).
SHORT = ["max_rounds=2", "sim.round_time_limit_s=30", "tracking.figures=false"]
# interrupted long before the end: a run that reached its end before the helper, some
# hundreds of rounds behind, reported a fault raised it at its close instead (1000 rounds
# were not always enough once rounds carried the field's measures, about 22 KiB each)
LONG = ["max_rounds=100000", "sim.round_time_limit_s=30",
        "tracking.figures=false"]


# -- helpers ------------------------------------------------------------------------------
def start(*args: str, cwd: Path, env: dict | None = None,
          file_limit: int | None = None) -> subprocess.Popen:
    """``python -m hcnm_lab <args>`` in ``cwd``, started (not waited for). With
    ``file_limit`` (bytes), the process and its helpers may not write a file beyond that
    size (``RLIMIT_FSIZE``): what a full disk does to a file that must grow."""
    cwd.mkdir(parents=True, exist_ok=True)

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, file_limit))

    return subprocess.Popen([sys.executable, "-m", "hcnm_lab", *args], cwd=cwd,
                            env={**os.environ, "HYDRA_FULL_ERROR": "0", **(env or {})},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=limit if file_limit is not None else None)


def finish(procs: dict[str, subprocess.Popen], timeout: float = 120) -> dict[str, tuple]:
    """(exit status, stderr lines, seconds from now to the end) of each process, once its
    stderr is closed: by it and by any helper process it started."""
    t0, out = time.monotonic(), {}
    for name, p in procs.items():
        try:
            _, err = p.communicate(timeout=max(1.0, timeout - (time.monotonic() - t0)))
        finally:
            if p.poll() is None:
                p.kill()
        out[name] = (p.returncode, [ln for ln in err.splitlines() if ln.strip()],
                     time.monotonic() - t0)
    return out


def fault_mid_run(tmp_path: Path, template: Path, fault, *args: str) -> tuple[tuple, str]:
    """A long run into a copy of the ``template`` store; ``fault(path)`` once round 2's
    trajectory file is stored. Returns :func:`finish`'s (exit status, stderr lines,
    seconds) and the store's URI."""
    shutil.copy(template, tmp_path / "mlflow.db")
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    proc = start(*LONG, f"tracking.uri={uri}", "tracking.progress=false",
                 "hydra.run.dir=out", *args, cwd=tmp_path)
    try:
        fault(wait_for("mlruns/*/*/artifacts/trajectories/round_002.parquet", tmp_path, proc))
        (result,) = finish({"run": proc}, timeout=60).values()
    finally:
        if proc.poll() is None:
            proc.kill()
    return result, uri


def helpers_in(d: Path) -> list[int]:
    """Tracking helper processes still alive that work in ``d``."""
    return processes("hcnm_lab.tracking.helper", cwd_under=d)


def integrity(db: Path) -> str:
    with sqlite3.connect(db) as con:
        return con.execute("PRAGMA integrity_check").fetchone()[0]


def all_runs(uri: str) -> list:
    c = MlflowClient(uri)
    exps = [e.experiment_id for e in c.search_experiments()]
    return c.search_runs(exps, max_results=1000) if exps else []


def steps(uri: str, run_id: str, key: str = "round/success") -> list[int]:
    return [m.step for m in MlflowClient(uri).get_metric_history(run_id, key)]


def make_read_only(path: Path, request: pytest.FixtureRequest) -> None:
    """Make ``path`` read-only for this process, undone at the end of the test. Root
    ignores permission bits, so as root the file (or folder) is made immutable."""
    if os.geteuid() == 0:
        if shutil.which("chattr") is None or subprocess.run(
                ["chattr", "+i", str(path)], capture_output=True).returncode != 0:
            pytest.skip("running as root without chattr +i: cannot make a file read-only")
        request.addfinalizer(lambda: subprocess.run(["chattr", "-i", str(path)]))
    else:
        mode = path.stat().st_mode
        path.chmod(0o555 if path.is_dir() else 0o444)
        request.addfinalizer(lambda: path.chmod(mode))


@pytest.fixture(scope="session")
def template(tmp_path_factory, store_at) -> Path:
    """A store MLflow created and migrated (:func:`hcnm_lab.testing.store_at`), copied
    where a test needs an existing one."""
    db = tmp_path_factory.mktemp("template") / "mlflow.db"
    store_at(db)
    return db


# -- a store that cannot take the records: one line, before the first tick ---------------
def _corrupt(d: Path, template: Path, request) -> tuple[str, list[str]]:
    db = d / "mlflow.db"
    db.write_bytes(np.random.default_rng(0).bytes(8192))
    return f"sqlite:///{db}", []


def _read_only(d: Path, template: Path, request) -> tuple[str, list[str]]:
    db = d / "mlflow.db"
    shutil.copy(template, db)
    make_read_only(db, request)
    return f"sqlite:///{db}", []


def _on_procfs(d: Path, template: Path, request) -> tuple[str, list[str]]:
    return "sqlite:////proc/hcnm-lab-mlflow.db", []


def _old_schema(d: Path, template: Path, request) -> tuple[str, list[str]]:
    """A store an older MLflow made: MLflow itself refuses it (in the helper process)."""
    db = d / "mlflow.db"
    shutil.copy(template, db)
    with sqlite3.connect(db) as con:
        con.execute("UPDATE alembic_version SET version_num = '451aebb31d03'")
    return f"sqlite:///{db}", []


def _artifacts_unwritable(d: Path, template: Path, request) -> tuple[str, list[str]]:
    """A sound database whose experiment keeps artifacts in a folder nobody may write."""
    db = d / "mlflow.db"
    shutil.copy(template, db)
    art = d / "artifacts"
    art.mkdir()
    MlflowClient(f"sqlite:///{db}").create_experiment("locked", artifact_location=str(art))
    make_read_only(art, request)
    return f"sqlite:///{db}", ["tracking.experiment=locked"]


# (name, setup, what the line says, background modes). The SQLite probe runs in the
# run's process before a writer exists, so one mode covers it for the read-only and procfs
# files; the corrupt file (which once failed differently in each mode) and what only
# MLflow finds (old schema, artifact store) are run in both.
FAULTS = [
    ("corrupt", _corrupt, "not an SQLite database", ("true", "false")),
    ("read_only", _read_only, "read-only", ("true",)),
    ("procfs", _on_procfs, "cannot create files in '/proc'", ("true",)),
    ("old_schema", _old_schema, "out-of-date database schema", ("true", "false")),
    ("artifacts", _artifacts_unwritable, "config.yaml", ("true", "false")),
]
CASES = [(name, bg) for name, _, _, modes in FAULTS for bg in modes]


@pytest.fixture(scope="module")
def faults(tmp_path_factory, template, request):
    """Every fault case, each in its own folder, all started together."""
    root = tmp_path_factory.mktemp("faults")
    setups = {name: setup for name, setup, _, _ in FAULTS}
    procs, info = {}, {}
    for name, bg in CASES:
        d = root / f"{name}-{bg}"
        d.mkdir()
        uri, extra = setups[name](d, template, request)
        before = (Path(uri[len("sqlite:///"):]).read_bytes()
                  if name == "corrupt" else None)
        info[name, bg] = (d, uri, before)
        procs[name, bg] = start(*SHORT, f"tracking.uri={uri}", f"tracking.background={bg}",
                                "tracking.progress=true", "hydra.run.dir=out", *extra, cwd=d)
    return finish(procs), info


@pytest.mark.parametrize(("name", "background"), CASES, ids=[f"{n}-bg_{b}" for n, b in CASES])
def test_a_store_that_cannot_take_records_stops_the_run_before_its_first_tick(
        faults, name, background):
    results, info = faults
    code, lines, elapsed = results[name, background]
    d, uri, before = info[name, background]
    fragment = next(f for n, _, f, _ in FAULTS if n == name)
    assert code == 2, lines
    assert len(lines) == 1, "\n".join(lines)
    assert lines[0].startswith(f"error: tracking store {uri}: "), lines[0]
    assert fragment in lines[0], lines[0]
    assert elapsed < within(60)  # MLflow's own retries took ~109 s on procfs
    assert helpers_in(d) == []
    assert not list((d / "out").glob("mlflow_artifacts/*/trajectories/*"))  # no round played
    if name == "corrupt":
        assert Path(uri[len("sqlite:///"):]).read_bytes() == before  # left as it was
    elif name in ("read_only", "old_schema"):
        assert integrity(d / "mlflow.db") == "ok"
        with sqlite3.connect(d / "mlflow.db") as con:
            assert con.execute("SELECT count(*) FROM runs").fetchone()[0] == 0
    elif name == "artifacts":  # the run existed before its first tick: it ended FAILED
        assert integrity(d / "mlflow.db") == "ok"
        [r] = all_runs(uri)
        assert r.info.status == "FAILED"
        assert steps(uri, r.info.run_id) == []


def test_a_directory_as_the_sqlite_file_is_one_line(tmp_path):
    """(A missing directory: tests/test_tracking.py.)"""
    from hcnm_lab.core.errors import StoreError
    from hcnm_lab.tracking import store

    db = tmp_path / "mlflow.db"
    db.mkdir()
    with pytest.raises(StoreError) as e:
        store.check_reachable(f"sqlite:///{db}")
    assert str(e.value) == (f"tracking store sqlite:///{db}: '{db}' is a directory, not an "
                            "SQLite file")


# -- runs started together ---------------------------------------------------------------
def test_two_runs_started_together_into_a_fresh_store_are_both_stored(tmp_path):
    """Both processes create and migrate the same new SQLite file at once, in Hydra's
    default output folders (which, started in the same second, used to be one)."""
    db = tmp_path / "mlflow.db"
    procs = {seed: start(*SHORT, f"seed={seed}", "tracking.progress=false", cwd=tmp_path)
             for seed in (1, 2)}
    results = finish(procs, timeout=180)
    for seed, (code, lines, _) in results.items():
        assert code == 0, (seed, "\n".join(lines))
    assert helpers_in(tmp_path) == []
    assert integrity(db) == "ok"
    uri = f"sqlite:///{db}"
    runs = {r.data.tags["seed"]: r for r in all_runs(uri)}
    assert sorted(runs) == ["1", "2"]
    c = MlflowClient(uri)
    for seed, r in runs.items():
        assert r.info.status == "FINISHED", seed
        assert steps(uri, r.info.run_id) == [1, 2]
        overrides = Path(c.download_artifacts(r.info.run_id, "hydra/overrides.yaml",
                                              str(tmp_path / f"dl{seed}"))).read_text()
        assert f"seed={seed}" in overrides and f"seed={3 - int(seed)}" not in overrides
    folders = {p.parent.parent for p in (tmp_path / "outputs").glob("*/*/.hydra/overrides.yaml")}
    assert len(folders) == 2


# -- a store that fails in the middle of a run ---------------------------------------------
@pytest.mark.parametrize("background", ["true", "false"])
def test_a_store_failing_mid_run_ends_it_failed_with_every_stored_round(
        tmp_path, template, request, background):
    """The artifact folder stops taking files after round 2: the run ends FAILED at
    once, in one line, with rounds 1..k stored and the rest of its artifacts on disk."""
    (code, lines, elapsed), uri = fault_mid_run(
        tmp_path, template, lambda round_2: make_read_only(round_2.parent, request),
        f"tracking.background={background}")
    assert code == 2, lines
    assert len(lines) == 1, "\n".join(lines)
    assert re.match(rf"error: tracking store {re.escape(uri)}: the trajector(y of round|ies of "
                    r"rounds) ", lines[0]), lines
    assert "not stored" in lines[0]
    assert elapsed < within(30)
    assert helpers_in(tmp_path) == []
    assert integrity(tmp_path / "mlflow.db") == "ok"
    [r] = all_runs(uri)
    assert r.info.status == "FAILED"
    done = steps(uri, r.info.run_id)
    assert len(done) >= 2 and done == list(range(1, len(done) + 1))
    kept = tmp_path / "out" / "mlflow_artifacts" / r.info.run_id
    assert (kept / "error.txt").is_file() and (kept / "learner_state.json").is_file()


@pytest.mark.parametrize("background", ["true", "false"])
def test_a_database_turning_read_only_mid_run_ends_in_its_error_line_with_every_round_kept(
        tmp_path, template, request, background):
    """The SQLite file stops taking writes after round 2: the run exits 2 with its error
    line last, naming the store, and before it at most one warning that the final status
    could not be stored either (MLflow's own log of the failed statement, about a hundred
    lines with its traceback, is not printed); rounds 1..k stay stored."""
    (code, lines, elapsed), uri = fault_mid_run(
        tmp_path, template, lambda _round_2: make_read_only(tmp_path / "mlflow.db", request),
        f"tracking.background={background}")
    assert code == 2, lines
    assert 1 <= len(lines) <= 2, "\n".join(lines)
    assert lines[-1].startswith(f"error: tracking store {uri}: the metrics of step"), lines
    assert "not stored" in lines[-1]
    assert all(w.startswith(f"warning: tracking store {uri}: ") and "may be left RUNNING" in w
               for w in lines[:-1]), lines
    assert elapsed < within(60)
    assert helpers_in(tmp_path) == []
    after = tmp_path / "after.db"  # a writable copy: MLflow's client writes when it opens
    shutil.copy(tmp_path / "mlflow.db", after)
    [r] = all_runs(f"sqlite:///{after}")
    done = steps(f"sqlite:///{after}", r.info.run_id)
    assert len(done) >= 2 and done == list(range(1, len(done) + 1))


def test_a_helper_that_dies_mid_run_fails_the_run_and_leaves_nothing_running(
        tmp_path, template):
    def kill_the_helper(_round_2: Path) -> None:
        [helper] = helpers_in(tmp_path)
        os.kill(helper, signal.SIGKILL)

    (code, lines, elapsed), uri = fault_mid_run(tmp_path, template, kill_the_helper)
    assert code == 2, lines
    assert len(lines) == 1, "\n".join(lines)
    assert lines[0] == (f"error: tracking store {uri}: the tracking helper process ended "
                        "unexpectedly (exit status -9)")
    assert elapsed < within(30)
    assert integrity(tmp_path / "mlflow.db") == "ok"
    [r] = all_runs(uri)
    assert r.info.status == "FAILED"  # ended by the run's own process
    done = steps(uri, r.info.run_id)
    assert len(done) >= 2 and done == list(range(1, len(done) + 1))


def test_rounds_held_back_that_the_store_refuses_at_the_end_fail_a_finished_run(
        tmp_path, template, request):
    """The helper's writer holds every round (flush interval longer than the run); the
    artifact store stops taking files before the run ends: closing it FINISHED raises one
    line, the rounds' metrics are stored, the run ends FAILED, the trajectory stays on disk."""
    from types import SimpleNamespace

    from hcnm_lab.core.errors import StoreError
    from hcnm_lab.tracking.mlflow_writer import MlflowWriter
    from hcnm_lab.tracking.spec import RunSpec

    shutil.copy(template, tmp_path / "mlflow.db")
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    spec = RunSpec(uri=uri, experiment="held", experiment_id=None, run_name="held", tags={},
                   config={"seed": 0}, dt=0.1, output_dir=str(tmp_path / "out"),
                   figures=False, flush_interval_s=3600.0, steps=[(1, False), (2, False)],
                   cwd=str(tmp_path))
    w = MlflowWriter(spec, defer=True)  # as the helper process makes it
    w.open()
    w.start()
    traj = np.array([[0, 1.0, 1.0, 0.0, 0, 0], [1, 1.1, 1.0, 0.0, 0, 0]], dtype=float)
    for step in (1, 2):
        w.log_round(step, {"round/success": 1.0},
                    SimpleNamespace(trajectory=traj, decisions=[(0, "target", "a3", 0.1)]))
    assert w.pending and w.flush_due_in() > 3000
    c = MlflowClient(uri)
    assert c.get_metric_history(w.run_id, "round/success") == []  # nothing stored yet
    art = Path(c.get_run(w.run_id).info.artifact_uri.removeprefix("file://"))
    make_read_only(art, request)
    with pytest.raises(StoreError) as e:
        w.close("FINISHED")
    assert "the trajectories of rounds 1-2 not stored" in str(e.value) and "\n" not in str(e.value)
    assert "ended FAILED" in str(e.value)
    r = c.get_run(w.run_id)
    assert r.info.status == "FAILED"
    assert [m.step for m in c.get_metric_history(w.run_id, "round/success")] == [1, 2]
    kept = tmp_path / "out" / "mlflow_artifacts" / w.run_id / "trajectories"
    assert sorted(p.name for p in kept.iterdir()) == ["round_001.parquet", "round_002.parquet"]


def test_a_sweep_job_whose_store_fails_makes_the_sweep_fail(tmp_path, template):
    shutil.copy(template, tmp_path / "mlflow.db")
    bad = tmp_path / "bad.db"
    bad.write_bytes(b"not a database" * 100)
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    p = start("-m", f"tracking.uri={uri},sqlite:///{bad}", "max_rounds=1",
              "sim.round_time_limit_s=20", "hydra.sweep.dir=sweep", cwd=tmp_path)
    (code, lines, _), = finish({"sweep": p}, timeout=180).values()
    assert code == 1, lines
    assert "1 of 2 jobs failed" in lines[-1], lines
    assert any(f"tracking store sqlite:///{bad}: the file is not an SQLite database" in ln
               for ln in lines), lines
    assert bad.read_bytes() == b"not a database" * 100
    assert integrity(tmp_path / "mlflow.db") == "ok"
    runs = all_runs(uri)
    parent = next(r for r in runs if r.data.tags.get("sweep_parent") == "true")
    jobs = {r.data.tags["job_num"]: r.info.status for r in runs if r is not parent}
    assert parent.info.status == "FAILED" and jobs == {"0": "FINISHED", "1": "FAILED"}


# -- a full disk --------------------------------------------------------------------------------
@pytest.mark.parametrize("made_by", ["copy", "mlflow"])
def test_a_fresh_store_the_disk_cannot_take_is_one_line_and_leaves_no_broken_store(
        tmp_path, monkeypatch, made_by):
    """A fresh store is copied from the one kept in the cache (``copy``), or made by
    MLflow's migrations when none is kept (``mlflow``); a disk that cannot take it stops
    either half-way. The run exits 2 in one line before its first tick, and leaves no
    part of a store behind: the same command with room again makes the store anew and
    finishes (before, the part left refused every later run as corrupt)."""
    from hcnm_lab.core.compiled import cache_dir
    from hcnm_lab.tracking import store

    cache = tmp_path / "cache"
    # the compiled kernels stay where they are (a fresh numba cache costs each run ~20 s
    # of compiling); the kept store moves to this test's cache, read by the children
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache_dir().parent))
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    if made_by == "copy":
        store.open_store(f"sqlite:///{tmp_path / 'first.db'}")  # made by MLflow, and kept
        assert store.schema_cache().is_file()
    kept = store.schema_cache().read_bytes() if made_by == "copy" else None
    db = tmp_path / "run" / "mlflow.db"
    uri = f"sqlite:///{db}"
    args = (*SHORT, f"tracking.uri={uri}", "tracking.progress=false", "hydra.run.dir=out")
    (code, lines, _), = finish({"full": start(*args, cwd=db.parent,
                                              file_limit=256 << 10)}).values()
    assert code == 2, lines
    assert len(lines) == 1, "\n".join(lines)
    assert lines[0].startswith(f"error: tracking store {uri}: "), lines[0]
    if made_by == "copy":
        assert f"the fresh store not made (File too large: '{db}')" in lines[0], lines[0]
        assert store.schema_cache().read_bytes() == kept  # the kept store is untouched
    assert not db.exists() or db.stat().st_size == 0  # nothing, or the probe's empty file
    assert not list(db.parent.glob(".mlflow.db.*.tmp"))
    (code, lines, _), = finish({"room": start(*args, cwd=db.parent)}).values()
    assert code == 0, lines
    assert integrity(db) == "ok"
    [r] = all_runs(uri)
    assert r.info.status == "FINISHED" and steps(uri, r.info.run_id) == [1, 2]


@pytest.mark.parametrize("background", ["true", "false"])
def test_a_store_whose_disk_fills_up_mid_run_ends_it_failed_with_every_stored_round(
        tmp_path, template, background):
    """The store's file may grow 1 MiB past the migrated store and no more: a long run
    stores its params and its first rounds (about 22 KiB a round; rounds held back are
    written 1,000 metrics, some 20 rounds, a call), then SQLite cannot grow the file. The
    run exits 2, its error line last, naming the metrics not stored; rounds 1..k stay,
    and the line names the steps from k + 1."""
    db = tmp_path / "mlflow.db"
    shutil.copy(template, db)
    uri = f"sqlite:///{db}"
    p = start(*LONG, f"tracking.uri={uri}", "tracking.progress=false", "hydra.run.dir=out",
              f"tracking.background={background}", cwd=tmp_path,
              file_limit=db.stat().st_size + (1 << 20))
    (code, lines, elapsed), = finish({"run": p}, timeout=120).values()
    assert code == 2, lines
    assert 1 <= len(lines) <= 2, "\n".join(lines)
    assert lines[-1].startswith(f"error: tracking store {uri}: the metrics of step"), lines
    assert "not stored" in lines[-1]
    assert elapsed < within(90)
    assert helpers_in(tmp_path) == []
    assert integrity(db) == "ok"
    [r] = all_runs(uri)
    done = steps(uri, r.info.run_id)
    assert len(done) >= 1 and done == list(range(1, len(done) + 1))
    said = re.search(r"the metrics of steps? (\d+)", lines[-1])
    # the first step not stored: the next one, or the last stored if a call split it
    assert said and len(done) <= int(said.group(1)) <= len(done) + 1, (lines[-1], len(done))
    assert r.info.status in ("FAILED", "RUNNING")  # ending it needs no room: FAILED
    assert r.info.status == "FAILED" or "may be left RUNNING" in "\n".join(lines)


def test_artifacts_the_staging_folder_cannot_take_are_store_failures_that_name_them(
        tmp_path, template, capsys):
    """A trajectory and the learner's state that cannot be written to the run's staging
    folder (a directory stands where each file goes: the write fails as on a full disk)
    fail the run in one line naming what was not stored, not as a bug of the tracking
    helper; the round's metrics are still stored, and the run ends FAILED. An
    ``error.txt`` that cannot be written is a warning: it is written while the run's own
    error is on its way."""
    from types import SimpleNamespace

    from hcnm_lab.core.errors import StoreError
    from hcnm_lab.tracking.mlflow_writer import MlflowWriter
    from hcnm_lab.tracking.spec import RunSpec

    shutil.copy(template, tmp_path / "mlflow.db")
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    spec = RunSpec(uri=uri, experiment="staging", experiment_id=None, run_name="staging",
                   tags={}, config={"seed": 0}, dt=0.1, output_dir=str(tmp_path / "out"),
                   figures=False, flush_interval_s=0.0, steps=[(1, False)], cwd=str(tmp_path))
    w = MlflowWriter(spec, defer=True)  # as the helper process makes it
    w.open()
    w.start()
    (w.staging / "trajectories" / "round_001.parquet").mkdir(parents=True)
    (w.staging / "learner_state.json").mkdir()
    (w.staging / "error.txt").mkdir()
    traj = np.array([[0, 1.0, 1.0, 0.0, 0, 0], [1, 1.1, 1.0, 0.0, 0, 0]], dtype=float)
    with pytest.raises(StoreError) as e:
        w.log_round(1, {"round/success": 1.0},
                    SimpleNamespace(trajectory=traj, decisions=[(0, "target", "a3", 0.1)]))
    assert str(e.value).startswith(f"tracking store {uri}: the trajectory of round 1 not "
                                   "stored ("), str(e.value)
    assert "round_001.parquet" in str(e.value) and "Is a directory" in str(e.value)
    with pytest.raises(StoreError) as e:
        w.log_learner_state({"learner": "hcnm"})
    assert "learner_state.json not stored (Is a directory: " in str(e.value)
    w.log_error("Traceback ...")  # the run's own error is on its way: never one in its place
    with pytest.raises(StoreError) as e:
        w.close("FINISHED")
    assert "error.txt not written (Is a directory: " in capsys.readouterr().err
    msg = str(e.value)
    assert "\n" not in msg and "the trajectory of round 1 not stored" in msg
    assert "ended FAILED" in msg
    c = MlflowClient(uri)
    assert c.get_run(w.run_id).info.status == "FAILED"
    assert [m.step for m in c.get_metric_history(w.run_id, "round/success")] == [1]


def test_a_sweep_job_whose_status_file_cannot_be_written_still_says_its_error(
        tmp_path, template):
    """Job 1's store is refused and its status file cannot be written (a directory stands
    where it goes, as a full disk would refuse it): the job's error line is printed all
    the same, then one warning; the sweep counts the job from the store, ends its parent
    run FAILED and exits 1 (before, the write's exception reached Hydra, the job's error
    was never printed, and the sweep ended as if interrupted). The sweep's
    ``failed_jobs.txt`` cannot be written either: its last line says so, and the parent
    run is ended all the same."""
    shutil.copy(template, tmp_path / "mlflow.db")
    bad = tmp_path / "bad.db"
    bad.write_bytes(b"not a database" * 100)
    (tmp_path / "sweep" / "1" / "hcnm_status.json").mkdir(parents=True)
    (tmp_path / "sweep" / "failed_jobs.txt").mkdir()  # nor can the sweep's list of them
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    p = start("-m", f"tracking.uri={uri},sqlite:///{bad}", "max_rounds=1",
              "sim.round_time_limit_s=20", "hydra.sweep.dir=sweep", cwd=tmp_path)
    (code, lines, _), = finish({"sweep": p}, timeout=180).values()
    assert code == 1, lines
    text = "\n".join(lines)
    assert "Traceback" not in text and "interrupted" not in text, text
    assert any(ln.startswith("error: job 1 (") and f"tracking store sqlite:///{bad}: the file "
               "is not an SQLite database" in ln for ln in lines), text
    assert any(ln.startswith("warning: job 1 (") and "its FAILED status file not written "
               "(Is a directory: " in ln for ln in lines), text
    assert "1 of 2 jobs failed; failed_jobs.txt not written (Is a directory: " in lines[-1], lines
    runs = all_runs(uri)
    parent = next(r for r in runs if r.data.tags.get("sweep_parent") == "true")
    jobs = {r.data.tags["job_num"]: r.info.status for r in runs if r is not parent}
    assert parent.info.status == "FAILED" and jobs == {"0": "FINISHED", "1": "FAILED"}


def test_a_file_hydra_cannot_write_is_one_line_and_exit_1(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / ".hydra").write_text("a file where Hydra puts its folder")
    p = start("tracking=none", "max_rounds=1", "hydra.run.dir=out", cwd=tmp_path)
    (code, lines, _), = finish({"run": p}).values()
    assert code == 1, lines
    assert lines == [f"error: a file could not be written (File exists: "
                     f"'{tmp_path / 'out' / '.hydra'}')"]


@pytest.fixture
def disk(tmp_path, request):
    """A 1.3 MB tmpfs: room for a fresh store and little more."""
    return small_disk(tmp_path / "disk", "1300k", request)


@pytest.mark.parametrize("background", ["true", "false"])
def test_a_run_on_a_disk_that_fills_up_fails_in_one_line_saying_what_was_not_stored(
        disk, template, background):
    """A real full disk: the store (migrated already, so the run starts as it would in a
    store in use) and the run's folder on a tmpfs that fills up during the run. It exits
    non-zero with one error line (no traceback) naming what was not stored, and what the
    store holds is sound."""
    shutil.copy(template, disk / "mlflow.db")
    uri = f"sqlite:///{disk / 'mlflow.db'}"
    p = start("env=static", "max_rounds=6", f"tracking.uri={uri}", "tracking.progress=false",
              f"tracking.background={background}", "hydra.run.dir=out", cwd=disk)
    (code, lines, _), = finish({"run": p}, timeout=120).values()
    assert code in (1, 2), lines
    text = "\n".join(lines)
    assert "Traceback" not in text, text
    errors = [ln for ln in lines if ln.startswith("error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0], text
    assert "not stored" in errors[0] or "could not be written" in errors[0], errors[0]
    assert "No space left on device" in errors[0] or "disk is full" in errors[0], errors[0]
    assert helpers_in(disk) == []
    if (disk / "mlflow.db").exists():
        assert integrity(disk / "mlflow.db") == "ok"


# -- every bad input is one line -------------------------------------------------------------
BROKEN_SCENE = "name: broken\nkind: literal\narena: [10.0, 6.0\nstart: {x: 1.0, y: 1.0}\n"

# (name, overrides, what the one line holds)
BAD_INPUT = [
    ("unknown_key", ["foo=1"], ["error: foo: no such key", "+foo=..."]),
    ("nested_close_key", ["sim.dtt=0.1"], ["did you mean 'sim.dt'?"]),
    ("group_option", ["env=mixd"], ["error: env=mixd: unknown option 'mixd'",
                                    "did you mean 'mixed'?", "options: "]),
    ("yaml_syntax", ["env=broken"], ["{conf}/env/broken.yaml:4:6: YAML syntax error: ",
                                     "expected ',' or ']'"]),
    ("not_utf8", ["env=latin"], ["{conf}/env/latin.yaml: not UTF-8 text"]),
    ("non_ascii", ["env=café"], ["error: env=café: ", "env='café'", "quote"]),
    ("grammar", ["seed=range("], ["error: seed=range(: ", "override grammar"]),
    ("interpolation", ["seed=${nope}"], ["Interpolation key 'nope' not found"]),
    ("init_from_list", ["learner.init_from={state}"], ["learner.init_from: ",
                                                       "holds an array, not an object"]),
]


def fill_in(text: str, fill: dict[str, str]) -> str:
    """``text`` with ``{conf}`` and ``{state}`` replaced (``${...}`` stays as it is)."""
    for k, v in fill.items():
        text = text.replace("{" + k + "}", v)
    return text


@pytest.fixture(scope="module")
def bad_inputs(tmp_path_factory):
    """Each bad input on the command line, all started together."""
    root = tmp_path_factory.mktemp("bad_input")
    conf = root / "conf"
    (conf / "env").mkdir(parents=True)
    (conf / "env" / "broken.yaml").write_text(BROKEN_SCENE)
    (conf / "env" / "latin.yaml").write_bytes("name: caf\xe9\n".encode("latin-1"))
    state = root / "state.json"
    state.write_text("[1, 2, 3]")
    fill = {"conf": str(conf), "state": str(state)}
    base = [f"hydra.searchpath=[file://{conf}]", "tracking=none", "max_rounds=1",
            "eval_rounds=0", "sim.round_time_limit_s=5", "hydra.run.dir=out"]
    procs = {name: start(*[fill_in(o, fill) for o in ovs], *base, cwd=root / name)
             for name, ovs, _ in BAD_INPUT}
    procs["full_error"] = start("env=mixd", *base, cwd=root / "full_error",
                                env={"HYDRA_FULL_ERROR": "1"})
    return finish(procs), fill


@pytest.mark.parametrize(("name", "overrides", "fragments"), BAD_INPUT,
                         ids=[c[0] for c in BAD_INPUT])
def test_bad_input_is_one_line_and_exit_2(bad_inputs, name, overrides, fragments):
    results, fill = bad_inputs
    code, lines, _ = results[name]
    assert code == 2, lines
    assert len(lines) == 1, "\n".join(lines)
    assert lines[0].startswith("error: ")
    for f in fragments:
        assert fill_in(f, fill) in lines[0], lines[0]


def test_hydra_full_error_keeps_hydras_whole_message(bad_inputs):
    code, lines, _ = bad_inputs[0]["full_error"]
    assert code != 0
    text = "\n".join(lines)
    assert "Traceback" in text and "MissingConfigException" in text
    assert "Available options in 'env'" in text


def test_the_quoting_the_line_suggests_works(tmp_path):
    conf = tmp_path / "conf" / "env"
    conf.mkdir(parents=True)
    scene = (Path(__file__).resolve().parent.parent / "conf" / "env" / "static.yaml").read_text()
    (conf / "café.yaml").write_text(scene.replace("name: static", "name: café"))
    p = start(f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "env='café'",
              "tracking=console", "max_rounds=1", "eval_rounds=0",
              "sim.round_time_limit_s=5", "hydra.run.dir=out", cwd=tmp_path)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert out.splitlines()[-1].startswith("summary:"), out


# -- learner.init_from: what the file must hold --------------------------------------------
@pytest.fixture(scope="module")
def hcnm():
    """An HCNM learner (loads that fail must leave it as it was: the tests share it)."""
    from hcnm_lab.config.assemble import assemble

    return assemble(["learner=hcnm", "env=static"], path_ratio=False)[1].learner


def _state(learner) -> dict:
    return json.loads(json.dumps(learner.state_dict()))


BAD_STATES = [
    ("list", lambda s: [1, 2, 3], "holds an array, not an object"),
    ("number", lambda s: 3, "holds a number, not an object"),
    ("no_arrays", lambda s: {k: v for k, v in s.items() if k != "arrays"},
     "has arrays None, not ['P', 'V', 'tried']"),
    ("missing_key", lambda s: {**s, "arrays": {"P": s["arrays"]["P"]}},
     "has arrays ['P'], not ['P', 'V', 'tried']"),
    ("too_few", lambda s: {**s, "arrays": {**s["arrays"], "V": s["arrays"]["V"][:-1]}},
     "'V' arrays, not"),
    ("wrong_shape", lambda s: {**s, "arrays": {**s["arrays"],
                                               "P": [[0.5]] + s["arrays"]["P"][1:]}},
     "has P[0] of shape (1,), not"),
    ("not_numbers", lambda s: {**s, "arrays": {**s["arrays"],
                                               "tried": [["x"]] + s["arrays"]["tried"][1:]}},
     "has a tried[0] that is not an array of numbers"),
    ("scalars", lambda s: {**s, "scalars": [1]}, "'scalars' that are not an object"),
]


@pytest.mark.parametrize(("name", "spoil", "fragment"), BAD_STATES,
                         ids=[c[0] for c in BAD_STATES])
def test_init_from_of_the_wrong_shape_says_what_the_file_should_hold(
        hcnm, tmp_path, name, spoil, fragment):
    path = tmp_path / "state.json"
    path.write_text(json.dumps(spoil(_state(hcnm))))
    before = {k: [a.copy() for a in v] for k, v in hcnm.arrays().items()}
    with pytest.raises(UserError) as e:
        hcnm.load(path)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"learner.init_from: '{path}' ")
    assert fragment in msg, msg
    assert "it must hold a learner state as a run saves it" in msg
    for k, arrs in hcnm.arrays().items():  # checked whole before anything changed
        assert all(np.array_equal(a, b) for a, b in zip(arrs, before[k], strict=True)), k


@pytest.mark.parametrize(("name", "make", "fragment"), [
    ("directory", lambda p: p.mkdir(), "is a directory, not a learner state"),
    ("not_utf8", lambda p: p.write_bytes(b"\xff\xfe{}"), "is not UTF-8 text (invalid start "
                                                          "byte: byte 0xff at offset 0)"),
    ("not_json", lambda p: p.write_text("{\n  'P': 1}"), "is not JSON (Expecting property "
                                                         "name enclosed in double quotes "
                                                         "at line 2, column 3)"),
], ids=["directory", "not_utf8", "not_json"])
def test_init_from_files_that_cannot_be_read_are_one_line(hcnm, tmp_path, name, make,
                                                          fragment):
    path = tmp_path / "state.json"
    make(path)
    with pytest.raises(UserError, match="learner.init_from") as e:
        hcnm.load(path)
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_a_saved_state_still_loads(hcnm, tmp_path):
    path = hcnm.save(tmp_path / "state.json")
    hcnm.load(path)
    with pytest.raises(UserError, match="cannot save the learner state"):
        hcnm.save(tmp_path / "missing" / "state.json")
