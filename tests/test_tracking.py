"""MLflow tracking of single runs, against real stores: a fresh SQLite file per test, and a
real ``mlflow server`` on a free loopback port. Runs are short (few rounds, short time
limits); subprocesses run ``python -m hcnm_lab`` exactly as a user would."""

from __future__ import annotations

import contextlib
import math
import os
import re
import select
import signal
import socket
import subprocess
import sys
import textwrap
import time
import urllib.request
from pathlib import Path

import matplotlib
import numpy as np
import pyarrow.parquet as pq
import pytest
from matplotlib.figure import Figure
from mlflow.tracking import MlflowClient

from hcnm_lab.app import run
from hcnm_lab.config.composition import compose
from hcnm_lab.core import metrics
from hcnm_lab.core.files import FileRefused
from hcnm_lab.figures.run import path_figure, probability_figure
from hcnm_lab.report.runs import path_history
from hcnm_lab.testing import wait_for, within
from hcnm_lab.tracking import store
from hcnm_lab.tracking.environment import DEFAULTS, setting
from hcnm_lab.tracking.mlflow_writer import write_trajectory

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parent.parent
SHORT = ["max_rounds=2", "sim.round_time_limit_s=30"]
#: A learning round's trajectory in a run's artifacts: stored means the helper wrote it.
STORED = "mlruns/*/*/artifacts/trajectories/round_{:03d}.parquet"


def compose_cfg(*overrides: str):
    """The app's config with ``overrides`` (no Hydra job, no output folder)."""
    return compose(overrides)


def free_port() -> int:
    """A loopback port nothing listens on (bound and released): the address of a server
    that is not there. A server of a test binds port 0 itself (:func:`served`)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def app(*args: str, cwd: Path, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    """``python -m hcnm_lab <args>`` in ``cwd``."""
    return subprocess.run([sys.executable, "-m", "hcnm_lab", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, **kw)


def only_run(uri: str, experiment: str):
    c = MlflowClient(uri)
    exp = c.get_experiment_by_name(experiment)
    assert exp is not None, f"experiment {experiment!r} missing in {uri}"
    runs = c.search_runs([exp.experiment_id])
    assert len(runs) == 1
    return c, runs[0]


# -- the pieces --------------------------------------------------------------------------
def test_flatten_and_param_values():
    flat = store.flatten({"a": {"b": [1, {"c": None}], "d": True}, "e": [], "f": {}})
    assert flat == {"a.b": [1, {"c": None}], "a.d": True, "e": [], "f": {}}
    assert store.param_value(flat["a.b"]) == '[1, {"c": null}]'
    # a list whose JSON is longer than MLflow takes: one param per index
    long = [{"points": [[0.5] * 2] * 100}] * 20
    flat = store.flatten({"obstacles": long})
    assert list(flat) == [f"obstacles.{i}.points" for i in range(20)]
    assert all(len(store.param_value(v)) <= store.MAX_PARAM_CHARS for v in flat.values())
    assert [store.param_value(v) for v in (None, True, 0.5, [])] == ["null", "true", "0.5", "[]"]
    assert store.metric_key("paths/static/a1>x") == "paths/static/a1_x"


def test_path_history_reads_the_table_and_an_older_runs_path_metrics(tmp_path):
    """A run's path probabilities come from ``path_probabilities.parquet``; a run stored
    before it kept them as ``paths/*`` metrics (their keys mangled by the store, its
    evaluation rounds after ``max_rounds``), and reads back the same."""
    import pyarrow as pa
    from mlflow.entities import Metric, Param

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    c = MlflowClient(uri)
    exp = c.create_experiment("paths", artifact_location=str(tmp_path / "art"))
    rows = [(1, "static", "a1>x", 0.25), (1, "static", "a2", 0.75), (1, "target", "t1", 1.0),
            (2, "static", "a1>x", 0.5), (2, "static", "a2", 0.5)]
    want = ([1, 2], [{"static": {"a1>x": 0.25, "a2": 0.75}, "target": {"t1": 1.0}},
                     {"static": {"a1>x": 0.5, "a2": 0.5}}])
    new = c.create_run(exp).info.run_id
    pq.write_table(pa.table(dict(zip(["step", "subtask", "path", "p"], zip(*rows, strict=True),
                                     strict=True))), tmp_path / metrics.PATHS_TABLE)
    c.log_artifact(new, str(tmp_path / metrics.PATHS_TABLE))
    old = c.create_run(exp).info.run_id
    c.log_batch(old, params=[Param("max_rounds", "2")], metrics=[
        Metric(store.metric_key(metrics.path_key(sub, p)), q, 0, step)
        for step, sub, p, q in [*rows, (3, "static", "a2", 0.9)]])  # 3: evaluation
    for run_id in (new, old):
        layout = {"static": ["a1>x", "a2"], "target": ["t1"]}
        assert path_history(run_id, uri, layout) == want, run_id
        assert path_history(run_id, uri, {"static": ["a2"]}) == (
            [1, 2], [{"static": {"a2": 0.75}}, {"static": {"a2": 0.5}}]), run_id
    assert path_history(old, uri)[1][0]["static"] == {"a1_x": 0.25, "a2": 0.75}  # as stored
    assert path_history(new, uri) == want
    # a table without its columns (a store handed on) is one line naming run, file, column
    bad = c.create_run(exp).info.run_id
    pq.write_table(pa.table({"step": [1], "subtask": ["static"], "path": ["a2"]}),
                   tmp_path / metrics.PATHS_TABLE)
    c.log_artifact(bad, str(tmp_path / metrics.PATHS_TABLE))
    with pytest.raises(FileRefused, match=f"run {bad}.*{metrics.PATHS_TABLE}: has no column p "
                       r"\(a path-probability table has step, subtask, path, p\)"):
        path_history(bad, uri)


@pytest.mark.parametrize("scene", ["static", "dynamic", "mixed", "utrap", "heldout_timed_door"])
def test_a_config_read_back_from_its_params_is_the_config(scene):
    """A run without its config artifact is rebuilt from its params (the report's
    fallback): every value as logged comes back, a scene description that reads like
    YAML ("Fig. 4: five static obstacles") as its string."""
    from omegaconf import OmegaConf

    from hcnm_lab.report.runs import unflatten

    cfg = OmegaConf.to_container(compose([f"env={scene}"]), resolve=True)
    params = {k: store.param_value(v) for k, v in store.flatten(cfg).items()}
    back = unflatten(params)
    assert back["env"] == cfg["env"]
    assert back["subtasks"] == cfg["subtasks"] and back["learner"] == cfg["learner"]


def test_a_run_logged_with_a_param_per_list_item_is_the_same_condition():
    """Before 2026-12-17 each list item was a param of its own (``env.obstacles.0.shape``);
    the report reads such a run and a run of the same config logged now as one
    condition, and a changed value as another."""
    from omegaconf import OmegaConf

    from hcnm_lab.report.runs import canonical

    def per_item(d, prefix=""):
        if isinstance(d, dict) and d:
            return {k: v for key, sub in d.items() for k, v in per_item(sub, f"{prefix}{key}.").items()}
        if isinstance(d, list) and d:
            return {k: v for i, sub in enumerate(d) for k, v in per_item(sub, f"{prefix}{i}.").items()}
        return {prefix[:-1]: d}

    cfg = OmegaConf.to_container(compose(["env=utrap", "learner=hcnm"]), resolve=True)
    now = {k: store.param_value(v) for k, v in store.flatten(cfg).items()}
    before = {k: store.param_value(v) for k, v in per_item(cfg).items()}
    assert len(before) > len(now) and "env.obstacles.0.shape" in before
    assert canonical(before) == canonical(now) == now
    before["behaviours.subtasks.static.0.turn_deg"] = "-21"
    assert canonical(before) != canonical(now)


@pytest.fixture
def ctrl_c_raises():
    """SIGINT raises KeyboardInterrupt here, and a run started from here can be stopped
    with it: as in a terminal. A suite started in the background by a shell without job
    control (``cmd &`` in a script) inherits SIGINT ignored, and so would every run it
    starts (exec keeps an ignored signal ignored, and Python then installs no handler)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_a_signal_during_a_message_to_the_helper_is_raised_after_it(ctrl_c_raises):
    """Ctrl-C while a message goes down the helper's pipe must not tear it: the helper
    would read a broken message and die with the rounds it held. With another thread
    alive (a run's process has three, its libraries'), the kernel hands a blocked signal
    to that thread and Python runs the handler in the main thread anyway, so the
    message is guarded by the handler, not the signal mask."""
    import threading

    from hcnm_lab.tracking.background import _uninterrupted

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers run only in the main thread")
    inside, sent = threading.Event(), threading.Event()

    def ctrl_c_while_inside() -> None:  # synchronized on events, not on sleeps
        if inside.wait(30):
            os.kill(os.getpid(), signal.SIGINT)
            sent.set()

    other = threading.Thread(target=ctrl_c_while_inside)
    other.start()
    whole = []
    with pytest.raises(KeyboardInterrupt), _uninterrupted():
        inside.set()  # the message, half sent: no handler may raise here
        assert sent.wait(30)
        whole.append(True)
    other.join()
    assert whole == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_config_hash_ignores_where_a_run_is_logged():
    a = {"seed": 1, "resume": False, "tracking": {"uri": "x"}}
    b = {"seed": 1, "resume": True, "tracking": {"uri": "y"}}
    assert store.config_hash(a) == store.config_hash(b)
    assert store.config_hash(a) != store.config_hash({**a, "seed": 2})


def test_resolve_uri_makes_sqlite_paths_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert store.resolve_uri(None) == f"sqlite:///{tmp_path.resolve() / 'mlflow.db'}"
    assert store.resolve_uri("sqlite:///rel/m.db") == f"sqlite:///{tmp_path.resolve()}/rel/m.db"
    assert store.resolve_uri(None, "http://h:1") == "http://h:1"
    assert store.resolve_uri("http://a:2", "http://h:1") == "http://a:2"


@pytest.mark.parametrize(("given", "expected"), [(None, "true"), ("false", "false")])
def test_mlflow_telemetry_is_off_unless_the_environment_says_otherwise(given, expected,
                                                                       tmp_path):
    # the first MLflow import of a process that opens a store (here, a client)
    env = {k: v for k, v in os.environ.items() if k not in DEFAULTS}
    if given is not None:
        env["MLFLOW_DISABLE_TELEMETRY"] = given
    code = ("import os, sys; from hcnm_lab.tracking import store; "
            "assert 'mlflow' not in sys.modules; store.client(sys.argv[1]); "
            "import mlflow.telemetry.utils as u; "
            "print(os.environ['MLFLOW_DISABLE_TELEMETRY'], u.is_telemetry_disabled())")
    out = subprocess.run([sys.executable, "-c", code, f"sqlite:///{tmp_path / 'm.db'}"],
                         env=env, capture_output=True, text=True, timeout=120,
                         check=True).stdout.split()
    assert out[0] == expected
    if expected == "true":  # (MLflow itself also stays quiet under pytest and CI)
        assert out[1] == "True"


def test_importing_the_package_changes_nothing_in_the_environment():
    # every module of hcnm_lab imported: os.environ as it was (MLflow's settings are put
    # there where MLflow is about to be used: hcnm_lab/tracking/environment.py)
    env = {k: v for k, v in os.environ.items() if k not in DEFAULTS}
    code = ("import os, pkgutil, importlib, hcnm_lab; before = dict(os.environ); "
            "names = [m.name for m in pkgutil.walk_packages(hcnm_lab.__path__, 'hcnm_lab.') "
            "if not m.name.endswith('__main__')]; "
            "[importlib.import_module(n) for n in names]; "
            "changed = set(os.environ.items()) ^ set(before.items()); "
            # gymnasium (hcnm_lab.gym's) hides pygame's banner so on import, not ours
            "print(len(names), sorted(k for k, _ in changed "
            "if k != 'PYGAME_HIDE_SUPPORT_PROMPT'))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout.strip()
    count, changed = out.split(" ", 1)
    assert int(count) > 40 and changed == "[]", out


def test_every_writer_has_the_whole_protocol():
    """A writer missing one call would fail only on the path that makes it (``ready``
    after a store error, say): each of them has every call of the protocol."""
    import inspect

    from hcnm_lab.tracking.background import BackgroundWriter
    from hcnm_lab.tracking.console import ConsoleWriter
    from hcnm_lab.tracking.mlflow_writer import MlflowWriter
    from hcnm_lab.tracking.writer import FanOut, NullWriter, Writer

    calls = [n for n, v in vars(Writer).items() if inspect.isfunction(v) and n[0] != "_"]
    assert len(calls) == 8  # a writer writes and closes; resuming asks the store
    for cls in (NullWriter, ConsoleWriter, FanOut, MlflowWriter, BackgroundWriter):
        missing = [n for n in calls if not callable(getattr(cls, n, None))]
        assert not missing, f"{cls.__name__} lacks {missing}"
        params = {n: list(inspect.signature(getattr(cls, n)).parameters) for n in calls}
        assert params == {n: list(inspect.signature(getattr(Writer, n)).parameters)
                          for n in calls}, cls.__name__


def test_console_and_store_are_two_writers_fanned_out(tmp_path, store_at):
    """``tracking=mlflow`` with progress is the MLflow writer and the console side by
    side, neither inheriting from the other; a writer that fails to close does not keep
    the others from closing."""
    import io

    from hcnm_lab.config.settings import settings_from
    from hcnm_lab.core.registry import TRACKERS
    from hcnm_lab.tracking.console import ConsoleWriter
    from hcnm_lab.tracking.mlflow_writer import MlflowWriter
    from hcnm_lab.tracking.writer import FanOut, NullWriter

    cfg = compose_cfg(f"tracking.uri={store_at(tmp_path / 'm.db')}", "tracking.progress=true",
                      "tracking.background=false")
    w = TRACKERS.get("mlflow").obj(settings_from(cfg), cfg, {})
    assert isinstance(w, FanOut)
    assert [type(x) for x in w.writers] == [MlflowWriter, ConsoleWriter]
    assert not issubclass(MlflowWriter, ConsoleWriter)
    w.close()  # nothing started: nothing stored

    closed = []

    class Failing(NullWriter):
        def close(self, status="FINISHED"):
            closed.append("failing")
            raise RuntimeError("no")

    class Kept(NullWriter):
        def close(self, status="FINISHED"):
            closed.append(status)

    out = io.StringIO()
    fan = FanOut([Failing(), ConsoleWriter(out), Kept()])
    fan.log_summary({"run/converged_round": 2.0, "run/convergence_time_s": 3.0})
    assert out.getvalue().startswith("summary: converged in round 2")
    with pytest.raises(RuntimeError, match="no"):
        fan.close("KILLED")
    assert closed == ["failing", "KILLED"]


def test_trajectory_parquet_joins_decisions(tmp_path):
    # tick, x, y, heading, decision index, collision
    traj = np.array([[0, 1.0, 1.0, 0.0, -1, 0], [1, 1.1, 1.0, 0.0, 0, 0],
                     [2, 1.2, 1.0, 0.1, 0, 1], [3, 1.3, 1.1, 0.2, 1, 0]])
    decisions = [(0, "target", "a1/a311", 0.1), (2, "static", "a3", -0.2)]
    write_trajectory(tmp_path / "t.parquet", traj, decisions, 0.1)
    t = pq.read_table(tmp_path / "t.parquet").to_pydict()
    assert list(t) == ["time_s", "x", "y", "heading", "subtask", "behaviour", "collision"]
    assert t["subtask"] == ["", "target", "target", "static"]
    assert t["behaviour"] == ["", "a1/a311", "a1/a311", "a3"]
    assert t["collision"] == [False, False, True, False]
    assert t["time_s"][3] == pytest.approx(0.3)


def test_figures_are_plain_figures(tmp_path):
    from hcnm_lab.config.assemble import assemble

    scene = assemble(["env=mixed"], path_ratio=False)[1].engine.scene
    t = np.array([[0, 1.5, 1.5, 0, -1, 0], [1, 2.0, 2.5, 0, 0, 1], [2, 3.0, 3.0, 0, 0, 0]])
    fig = path_figure(scene, [t, {"x": [1.5, 4.0], "y": [1.5, 4.0], "collision": [0, 0]}],
                      evaluation=[False, True], title="two rounds")
    probs = [{"static": {"a1": 0.5, "a2": 0.5}}, {"static": {"a1": 0.8, "a2": 0.2},
                                                 "target": {"a3": 1.0}}]
    fig2 = probability_figure(probs, states=[{}, {"static": "s_f=N"}])
    assert isinstance(fig, Figure) and isinstance(fig2, Figure)
    assert len(fig2.axes) == 2
    fig.savefig(tmp_path / "p.png")
    fig2.savefig(tmp_path / "q.png")
    assert (tmp_path / "p.png").stat().st_size > 1000


def _pixels(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGBA"))


def test_run_figures_draw_the_plain_figures_pixel_for_pixel(tmp_path):
    """Drawn in stages while a run goes (and on a layout reused from an earlier run),
    the figures are the plain renders of the same data; a run that ends early is drawn
    the plain way."""
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.core.layout import run_layout
    from hcnm_lab.figures.run import RunFigures

    _, world = assemble(["env=mixed"], path_ratio=False)
    layout = run_layout(world)
    scene, paths = layout.scene, layout.paths
    rng = np.random.default_rng(0)
    steps = [(1, False), (2, False), (3, True)]

    def rounds(shift):
        out = []
        for step, ev in steps:
            n = 40
            t = np.column_stack([np.arange(n), 1.5 + shift + np.cumsum(rng.random(n)) * 0.2,
                                 1.5 + np.cumsum(rng.random(n)) * 0.2, np.zeros(n),
                                 np.zeros(n), rng.random(n) < 0.1])
            probs = None if ev else {sub: {p: float(rng.random()) for p in ps}
                                     for sub, ps in paths.items()}
            out.append((step, ev, t, probs, None if ev else {"static": f"state {step}"}))
        return out

    for run_no, shift in enumerate((0.0, 1.0)):  # the second run reuses the layout
        data = rounds(shift)
        figs = RunFigures(scene, paths, steps, title=f"run {run_no}")
        for step, ev, t, probs, states in data:
            figs.add(step, ev, t, probs, states)
        out = tmp_path / f"staged{run_no}"
        assert [f.name for f in figs.save(out)] == ["paths.png", "path_probabilities.png"]
        path_figure(scene, [t for _, _, t, _, _ in data], labels=["round 1", "round 2",
                    "eval 3"], evaluation=[False, False, True],
                    title=f"run {run_no}").savefig(tmp_path / "plain_paths.png", dpi=80)
        hist = [d for d in data if not d[1]]
        probability_figure([d[3] for d in hist], rounds=[1, 2], states=[d[4] for d in hist],
                           title=f"run {run_no}").savefig(tmp_path / "plain_probs.png", dpi=80)
        assert np.array_equal(_pixels(out / "paths.png"), _pixels(tmp_path / "plain_paths.png"))
        assert np.array_equal(_pixels(out / "path_probabilities.png"),
                              _pixels(tmp_path / "plain_probs.png"))
    short = RunFigures(scene, paths, steps, title="cut short")
    step, ev, t, probs, states = rounds(0.0)[0]
    short.add(step, ev, t, probs, states)
    files = short.save(tmp_path / "short")
    path_figure(scene, [t], title="cut short").savefig(tmp_path / "plain_short.png", dpi=80)
    assert np.array_equal(_pixels(files[0]), _pixels(tmp_path / "plain_short.png"))


def test_a_fresh_store_copied_from_the_kept_schema_is_the_store_mlflow_makes(
        tmp_path, monkeypatch):
    """The first fresh store is made by MLflow and kept (without its Default experiment);
    the next starts as a copy: the same tables at the same revision, its own Default
    experiment where its own artifacts go, and the same ids for what is created in it.
    An unwritable cache only means MLflow makes every store."""
    import sqlite3

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    kept = store.schema_cache()
    assert kept.is_relative_to(tmp_path / "cache") and not kept.exists()

    def made(name: str) -> tuple[list, list, str]:
        db = tmp_path / name / "mlflow.db"
        db.parent.mkdir()
        monkeypatch.chdir(db.parent)  # MLflow's artifact root: ./mlruns where it runs
        c = store.open_store(f"sqlite:///{db}")
        exp = c.create_experiment("x")
        c.create_run(exp)
        con = sqlite3.connect(db)
        try:
            # each statement's clauses as a set: MLflow's own migrations order a table's
            # constraints differently when they run a second time in one process
            schema = [(t, n, sorted(line.strip().rstrip(",") for line in (sql or "").splitlines()))
                      for t, n, sql in con.execute(
                          "SELECT type, name, sql FROM sqlite_master ORDER BY name")]
            rows = con.execute("SELECT experiment_id, name, artifact_location FROM experiments "
                               "ORDER BY experiment_id").fetchall()
            [(rev,)] = con.execute("SELECT version_num FROM alembic_version").fetchall()
        finally:
            con.close()
        return schema, rows, rev

    by_mlflow = made("first")
    assert kept.is_file()
    con = sqlite3.connect(kept)
    assert con.execute("SELECT count(*) FROM experiments").fetchone() == (0,)
    con.close()
    copied = made("second")
    assert copied[0] == by_mlflow[0] and copied[2] == by_mlflow[2]
    for rows, name in ((by_mlflow[1], "first"), (copied[1], "second")):
        assert [(i, n) for i, n, _ in rows] == [(0, "Default"), (1, "x")]
        assert rows[0][2].endswith(f"/{name}/mlruns/0"), rows
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "file"))  # no cache can be made
    assert made("third")[0] == by_mlflow[0]


# -- one run into a fresh SQLite store ----------------------------------------------------
def test_run_logs_params_tags_rounds_summary_and_artifacts(tmp_path):
    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    cfg = compose_cfg("env=mixed", "learner=hcnm", "seed=3", *SHORT, f"tracking.uri={uri}",
                      "tracking.progress=false")
    result = run(cfg, {"overrides": "seed=3"})
    summary = result.summary
    c, r = only_run(uri, "hcnm-mixed")
    assert r.info.status == "FINISHED" and result.run_id == r.info.run_id
    t = r.data.tags
    assert (t["learner"], t["scene"], t["seed"], t["overrides"]) == ("hcnm", "mixed", "3", "seed=3")
    assert t["version"] and len(t["config_hash"]) == 20
    assert r.data.params["env.name"] == "mixed"
    assert r.data.params["sim.round_time_limit_s"] == "30"
    assert r.data.params["learner.init_from"] == "null"
    rounds = 2 + 1  # learning rounds + one evaluation round
    assert [m.step for m in c.get_metric_history(r.info.run_id, "round/success")] == [1, 2]
    assert [m.step for m in c.get_metric_history(r.info.run_id, "eval/success")] == [rounds]
    for key in ("round/collisions", "round/sim_time_s", "round/path_length_m",
                "round/decisions", "round/min_clearance_m", "learner/temperature"):
        assert len(c.get_metric_history(r.info.run_id, key)) == 2, key
    # the path probabilities are a table, one row per learning round, sub-task and path
    assert not any(k.startswith(metrics.PATHS) for k in r.data.metrics)
    steps, probs = path_history(r.info.run_id, uri)
    assert steps == [1, 2]
    for by_sub in probs:
        assert by_sub and set(by_sub) <= {"static", "dynamic", "target"}
        for ps in by_sub.values():  # Eq. 4 over a state's behaviour paths
            assert len(ps) > 1 and math.isclose(sum(ps.values()), 1.0, abs_tol=1e-9), ps
    assert r.data.metrics["run/rounds"] == 2
    assert r.data.metrics["run/success"] == summary["run/success"]
    assert "eval_mean/success" in r.data.metrics
    art = {a.path for a in c.list_artifacts(r.info.run_id)}
    assert {"config.yaml", "learner_state.json", "round_states.json", "figures",
            "trajectories", metrics.PATHS_TABLE} <= art
    figs = {a.path for a in c.list_artifacts(r.info.run_id, "figures")}
    assert figs == {"figures/paths.png", "figures/path_probabilities.png"}
    trajs = sorted(a.path for a in c.list_artifacts(r.info.run_id, "trajectories"))
    assert trajs == ["trajectories/eval_003.parquet", "trajectories/round_001.parquet",
                     "trajectories/round_002.parquet"]
    local = c.download_artifacts(r.info.run_id, "trajectories/round_001.parquet", str(tmp_path))
    table = pq.read_table(local)
    assert table.column_names == ["time_s", "x", "y", "heading", "subtask", "behaviour",
                                  "collision"]
    assert set(table.column("subtask").to_pylist()) <= {"", "static", "dynamic", "target"}


def test_background_and_inline_writers_store_the_same_run(tmp_path, store_at):
    """The helper process changes when the store calls happen, not what is stored."""
    uri = store_at(tmp_path / "mlflow.db")
    runs = {}
    for background in ("true", "false"):
        cfg = compose_cfg("env=mixed", "seed=5", *SHORT, f"tracking.uri={uri}",
                          "tracking.progress=false", f"tracking.experiment=bg-{background}",
                          f"tracking.background={background}")
        run(cfg)
        runs[background] = only_run(uri, f"bg-{background}")
    (c, a), (_, b) = runs["true"], runs["false"]
    assert a.info.status == b.info.status == "FINISHED"

    def results(metrics):  # wall times differ from run to run; NaN is NaN
        return {k: "nan" if math.isnan(v) else v for k, v in metrics.items()
                if "wall_time" not in k}

    assert results(a.data.metrics) == results(b.data.metrics)
    assert len(a.data.metrics) > 40
    differ = ("tracking.background", "tracking.experiment")
    assert {k: v for k, v in a.data.params.items() if k not in differ} == \
        {k: v for k, v in b.data.params.items() if k not in differ}
    ha = [(m.step, m.value) for m in c.get_metric_history(a.info.run_id, "round/collisions")]
    assert ha == [(m.step, m.value)
                  for m in c.get_metric_history(b.info.run_id, "round/collisions")]
    assert path_history(a.info.run_id, uri) == path_history(b.info.run_id, uri)

    def files(r, path=None):
        out = set()
        for f in c.list_artifacts(r.info.run_id, path):
            out |= files(r, f.path) if f.is_dir else {f.path}
        return out

    assert files(a) == files(b) and "figures/paths.png" in files(a)


def test_the_helper_works_where_the_run_does(tmp_path, monkeypatch, store_at):
    """One helper serves the runs of its process wherever each was started: the default
    store and MLflow's ./mlruns artifact root follow the run's working directory."""
    for name in ("first", "second"):
        d = tmp_path / name
        store_at(d / "mlflow.db")  # the default store, where the run starts
        monkeypatch.chdir(d)
        run(compose_cfg("max_rounds=1", "sim.round_time_limit_s=20", "tracking.progress=false"))
        c, r = only_run(f"sqlite:///{d / 'mlflow.db'}", "hcnm-mixed")
        assert r.info.status == "FINISHED"
        assert r.info.artifact_uri.removeprefix("file://").startswith(str(d / "mlruns"))
    (tmp_path / "first").rename(tmp_path / "gone")  # a helper must not need it any more
    monkeypatch.chdir(tmp_path / "second")
    run(compose_cfg("max_rounds=1", "sim.round_time_limit_s=20", "tracking.progress=false",
                    "seed=1"))


def long_run(uri: str, cwd: Path, *overrides: str) -> subprocess.Popen:
    """``python -m hcnm_lab`` of 1000 rounds into ``uri`` (to be stopped long before its
    end), started in ``cwd``, without figures and, unless an override says otherwise,
    without progress lines; its stderr a pipe."""
    return subprocess.Popen(
        [sys.executable, "-m", "hcnm_lab", "max_rounds=1000", "sim.round_time_limit_s=30",
         "tracking.figures=false", f"tracking.uri={uri}", "tracking.progress=false",
         *overrides, "hydra.run.dir=out"],
        cwd=cwd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)


def test_a_killed_process_leaves_its_helper_to_end_the_run(tmp_path, store_at):
    """SIGKILL cannot be caught by the run; its helper process sees the pipe close and
    ends the MLflow run as KILLED, with every round it was sent."""
    uri = store_at(tmp_path / "mlflow.db")
    proc = long_run(uri, tmp_path, "tracking.progress=true")
    try:
        wait_for(STORED.format(3), tmp_path, proc)  # round 3 is in the store
        proc.kill()
        proc.wait(timeout=30)
        # the helper holds the stderr pipe too: its end (EOF) means it is done
        rest, deadline = "", time.monotonic() + 60
        while time.monotonic() < deadline:
            ready, _, _ = select.select([proc.stderr], [], [], 1.0)
            chunk = proc.stderr.readline() if ready else None
            if chunk == "":
                break
            rest += chunk or ""
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "ended as KILLED" in rest, rest[-2000:]
    c, r = only_run(uri, "hcnm-mixed")
    assert r.info.status == "KILLED"
    steps = [m.step for m in c.get_metric_history(r.info.run_id, "round/success")]
    assert len(steps) >= 3 and steps == list(range(1, len(steps) + 1))
    trajs = {a.path for a in c.list_artifacts(r.info.run_id, "trajectories")}
    assert {f"trajectories/round_{i:03d}.parquet" for i in (1, 2, 3)} <= trajs


def test_rounds_the_helper_holds_back_are_stored_when_the_run_is_killed(tmp_path, store_at):
    """With a flush interval longer than the run, the helper holds every round it was
    sent (nothing is in the store yet); a SIGKILL of the run still stores them all."""
    uri = store_at(tmp_path / "mlflow.db")
    proc = long_run(uri, tmp_path, "tracking.flush_interval_s=3600")
    try:
        # the helper has round 3: its trajectory is staged, not uploaded
        wait_for("out/mlflow_artifacts/*/trajectories/round_003.parquet", tmp_path, proc)
        c, r = only_run(uri, "hcnm-mixed")
        assert c.get_metric_history(r.info.run_id, "round/success") == []
        assert not list(tmp_path.glob(STORED.format(1)))
        proc.kill()
        proc.wait(timeout=30)
        proc.stderr.read()  # EOF: the helper, which holds the pipe too, is done
    finally:
        if proc.poll() is None:
            proc.kill()
    c, r = only_run(uri, "hcnm-mixed")
    assert r.info.status == "KILLED"
    steps = [m.step for m in c.get_metric_history(r.info.run_id, "round/success")]
    assert len(steps) >= 3 and steps == list(range(1, len(steps) + 1))
    trajs = {a.path for a in c.list_artifacts(r.info.run_id, "trajectories")}
    assert {f"trajectories/round_{i:03d}.parquet" for i in range(1, len(steps) + 1)} <= trajs


@pytest.mark.parametrize("background", ["true", "false"])
def test_resume_skips_an_identical_finished_run(tmp_path, capsys, store_at, background):
    """Asked of the store: through the run's helper (background) or here."""
    uri = store_at(tmp_path / "mlflow.db")
    base = ["max_rounds=1", "sim.round_time_limit_s=20", f"tracking.uri={uri}",
            "tracking.progress=false", "tracking.figures=false",
            f"tracking.background={background}"]
    first = run(compose_cfg(*base))
    again = run(compose_cfg(*base, "resume=true"))
    c, r = only_run(uri, "hcnm-mixed")
    assert again.resumed_from == again.run_id == first.run_id == r.info.run_id
    # the same summary, key for key and value for value, as the run it stands in for
    assert sorted(again.summary) == sorted(first.summary)
    assert {k for k in first.summary if k.startswith("eval/")}  # (an evaluation round)
    same = {k: math.isnan(v) and math.isnan(first.summary[k]) or v == first.summary[k]
            for k, v in again.summary.items()}
    assert all(same.values()), same
    assert first.resumed_from is None and first.rounds and not again.rounds
    assert "resume: skipped" in capsys.readouterr().err
    run(compose_cfg(*base, "resume=true", "seed=1"))  # another config: runs
    assert len(c.search_runs([r.info.experiment_id])) == 2


def test_a_skipped_run_asks_its_helper_and_never_loads_mlflow_itself(tmp_path, store_at):
    """resume=true with the default background writer: the question, and the learner
    state a next phase needs, go to the helper, which has MLflow loaded; the run's own
    process never imports it."""
    uri = store_at(tmp_path / "mlflow.db")
    base = ["max_rounds=1", "sim.round_time_limit_s=20", f"tracking.uri={uri}",
            "tracking.progress=false", "tracking.figures=false"]
    first = run(compose_cfg(*base))
    code = textwrap.dedent(f"""
        import sys
        from hcnm_lab.app import run
        from hcnm_lab.config.composition import compose
        r = run(compose({[*base, "resume=true"]!r}), save_state="state.json")
        print(r.resumed_from, open("state.json").read()[:1], "mlflow" in sys.modules)
    """)
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == [first.run_id, "{", "False"], p.stdout


# -- from the command line ----------------------------------------------------------------
def test_unreachable_server_fails_fast_before_any_simulation(tmp_path):
    uri = f"http://127.0.0.1:{free_port()}"
    t0 = time.perf_counter()
    p = app("max_rounds=50", f"tracking.uri={uri}", "hydra.run.dir=out", cwd=tmp_path)
    elapsed = time.perf_counter() - t0
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and uri in lines[0] and "unreachable" in lines[0], p.stderr
    assert "round" not in p.stdout + p.stderr  # no round was played
    assert not (tmp_path / "out" / "mlflow_artifacts").exists()
    assert elapsed < within(30)


def test_unreachable_server_stops_a_sweep_before_its_jobs(tmp_path):
    uri = f"http://127.0.0.1:{free_port()}"
    p = app("-m", "seed=0,1", f"tracking.uri={uri}", "hydra.sweep.dir=sweep", cwd=tmp_path)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [p.stderr.strip()]
    assert uri in p.stderr
    assert not (tmp_path / "sweep" / "0").exists()


def test_unusable_sqlite_path_is_one_line_user_error(tmp_path):
    from hcnm_lab.core.errors import UserError

    uri = f"sqlite:///{tmp_path / 'missing' / 'mlflow.db'}"
    with pytest.raises(UserError, match="does not exist") as e:
        run(compose_cfg("max_rounds=1", f"tracking.uri={uri}"))
    assert uri in str(e.value) and "\n" not in str(e.value)


def test_interrupted_runs_are_killed_and_keep_finished_rounds(tmp_path, store_at,
                                                              ctrl_c_raises):
    """Ctrl-C (SIGINT) and SIGTERM, each to its own run (run side by side), sent once two
    rounds are stored: each run ends KILLED, long before its 1000 rounds, with every round
    it finished stored (the helper drains what it was sent: on a loaded machine that can
    be dozens of rounds and several seconds, so no wall-clock bound is asserted)."""
    procs = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        d = tmp_path / sig.name
        d.mkdir()
        procs[sig] = (d, long_run(store_at(d / "mlflow.db"), d, "tracking.progress=true"))
    try:
        for sig, (d, proc) in procs.items():
            wait_for(STORED.format(2), d, proc)  # two finished rounds are in the store
            proc.send_signal(sig)
        errs = {sig: proc.communicate(timeout=60)[1] for sig, (_, proc) in procs.items()}
    finally:
        for _, proc in procs.values():
            if proc.poll() is None:
                proc.kill()
    for sig, (d, proc) in procs.items():
        assert proc.returncode == 130, (sig.name, errs[sig])
        assert "ended as KILLED" in errs[sig]
        c, r = only_run(f"sqlite:///{d / 'mlflow.db'}", "hcnm-mixed")
        assert r.info.status == "KILLED", sig.name
        steps = [m.step for m in c.get_metric_history(r.info.run_id, "round/success")]
        assert len(steps) >= 2 and steps == list(range(1, len(steps) + 1))
        assert len(steps) < 1000, sig.name  # it stopped; it did not play the run out
        assert "run/success" not in r.data.metrics  # the run never finished
        trajs = {a.path for a in c.list_artifacts(r.info.run_id, "trajectories")}
        assert {"trajectories/round_001.parquet", "trajectories/round_002.parquet"} <= trajs
        assert "learner_state.json" in {a.path for a in c.list_artifacts(r.info.run_id)}


# -- a real tracking server ---------------------------------------------------------------
@contextlib.contextmanager
def served(tmp_path: Path, store_at):
    """``mlflow server`` on loopback (its store ``server.db``, its artifacts in
    ``server-artifacts``), bound to a port it chose itself (``--port 0``: no other
    process can take the port between a choice and the bind) and read from its log; yields
    (URI, process), stopped (its whole process group) at the end."""
    env = {**os.environ, "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false"}
    log_path = tmp_path / "server.log"
    log = open(log_path, "w")  # noqa: SIM115 (closed in the finalizer)
    proc = subprocess.Popen(
        [sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", "0",
         "--workers", "1",
         "--backend-store-uri", store_at(tmp_path / "server.db"),
         "--artifacts-destination", str(tmp_path / "server-artifacts")],
        stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        uri = None
        while True:
            if uri is None:
                bound = re.search(r"running on (http://127\.0\.0\.1:\d+)", log_path.read_text())
                uri = bound.group(1) if bound else None
            try:
                if uri is not None:
                    with urllib.request.urlopen(uri + "/health", timeout=2):
                        break
            except OSError:
                pass
            assert proc.poll() is None, log_path.read_text()
            assert time.monotonic() < deadline, "mlflow server did not start"
            time.sleep(0.3)
        yield uri, proc
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()


@pytest.fixture(scope="module")
def tracking_server(tmp_path_factory, store_at):
    """A real tracking server (:func:`served`) shared by this module's tests: booting
    one takes several seconds. Yields a function giving (folder, URI, process) of a live
    one, started again where a test killed the last (the dying server's test, which runs
    after the test of a job against it)."""
    with contextlib.ExitStack() as stack:
        live: list[tuple[Path, str, subprocess.Popen]] = []

        def server() -> tuple[Path, str, subprocess.Popen]:
            if not live or live[-1][2].poll() is not None:
                d = tmp_path_factory.mktemp("server")
                live.append((d, *stack.enter_context(served(d, store_at))))
            return live[-1]

        yield server


def test_a_request_out_of_retries_is_said_in_a_few_words(monkeypatch):
    from mlflow.exceptions import MlflowException

    monkeypatch.setenv("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "3")  # as a run's process has

    e = MlflowException(
        "API request to http://127.0.0.1:5077/api/2.0/mlflow/runs/log-batch failed with "
        "exception HTTPConnectionPool(host='127.0.0.1', port=5077): Max retries exceeded "
        "with url: /api/2.0/mlflow/runs/log-batch (Caused by NewConnectionError(\"HTTP"
        "Connection(host='127.0.0.1', port=5077): Failed to establish a new connection: "
        "[Errno 111] Connection refused\"))")
    retries = "3"
    assert store.first_line(e) == ("MlflowException: the tracking server did not answer "
                                   f"(Connection refused, after {retries} retries)")
    assert store.first_line(ValueError("one\ntwo")) == "ValueError: one"


def test_a_write_sqlalchemy_made_on_autoflush_says_why_it_failed():
    """SQLAlchemy puts a note on when it wrote (an autoflush) before the reason; the
    line is the reason. MLflow wraps the error's text as it is."""
    import sqlite3

    import sqlalchemy.exc
    from mlflow.exceptions import MlflowException

    e = sqlalchemy.exc.OperationalError("INSERT INTO metrics VALUES (?)", [(1,)],
                                        sqlite3.OperationalError("database or disk is full"))
    e.add_detail("raised as a result of Query-invoked autoflush; consider using a "
                 "session.no_autoflush block if this flush is occurring prematurely")
    assert str(e).startswith("(raised as a result of Query-invoked autoflush")  # as MLflow sees it
    assert store.first_line(MlflowException(str(e))) == (
        "MlflowException: (sqlite3.OperationalError) database or disk is full")


@pytest.mark.server
def test_job_against_a_real_tracking_server(tmp_path, tracking_server):
    _, mlflow_server, _ = tracking_server()
    p = app("env=static", "learner=hrlm", *SHORT, f"tracking.uri={mlflow_server}",
            "tracking.experiment=served", "hydra.run.dir=out", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    c, r = only_run(mlflow_server, "served")
    assert r.info.status == "FINISHED"
    assert (r.data.tags["learner"], r.data.tags["scene"]) == ("hrlm", "static")
    assert [m.step for m in c.get_metric_history(r.info.run_id, "round/success")] == [1, 2]
    assert not math.isnan(r.data.metrics["run/rounds"])
    art = {a.path for a in c.list_artifacts(r.info.run_id)}
    assert {"config.yaml", "hydra", "trajectories", "figures", "learner_state.json"} <= art
    hydra = {a.path for a in c.list_artifacts(r.info.run_id, "hydra")}
    assert "hydra/overrides.yaml" in hydra
    # its figures drawn again from what the server holds: the same pixels
    live = _pixels(c.download_artifacts(r.info.run_id, "figures/paths.png", str(tmp_path)))
    from test_draw import draw  # its main, here (tests/test_draw.py runs its process)

    p = draw(tmp_path, "--run", r.info.run_id, "--force", "--tracking-uri", mlflow_server)
    assert p.returncode == 0 and p.stdout.startswith("drew the figures of 1 run;"), p.stderr
    again = c.download_artifacts(r.info.run_id, "figures/paths.png", str(tmp_path / "again"))
    assert np.array_equal(_pixels(again), live)


@pytest.mark.server
def test_a_tracking_server_that_dies_mid_run_fails_the_run_in_seconds(tmp_path,
                                                                     tracking_server):
    """The server is killed once round 2 is stored: the run exits 2 with one error line
    within seconds (MLflow's own retry defaults kept it crawling for many minutes), and
    every round the server took before it died is in its store."""
    served_from, uri, server = tracking_server()
    # the run's experiment made first, so that its round 2 is told from another test's
    eid = MlflowClient(uri).create_experiment("hcnm-mixed")
    proc = long_run(uri, tmp_path)
    try:
        wait_for(f"server-artifacts/{eid}/*/artifacts/trajectories/round_002.parquet",
                 served_from, proc)
        os.killpg(server.pid, signal.SIGKILL)
        server.wait()
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=180)
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 2, err[-2000:]
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and errors == [err.strip().splitlines()[-1]], err[-2000:]
    assert errors[0].startswith(f"error: tracking store {uri}: "), errors[0]
    retries = setting("MLFLOW_HTTP_REQUEST_MAX_RETRIES")  # the run's (the project's default)
    assert f"the tracking server did not answer (Connection refused, after {retries} " \
        "retries)" in errors[0], errors[0]
    assert elapsed < within(60), elapsed
    c = MlflowClient(f"sqlite:///{served_from / 'server.db'}")  # the dead server's own store
    [r] = c.search_runs([eid])
    done = [m.step for m in c.get_metric_history(r.info.run_id, "round/success")]
    assert len(done) >= 2 and sorted(done) == list(range(1, len(done) + 1))
    assert (tmp_path / "out" / "mlflow_artifacts" / r.info.run_id).is_dir()  # kept locally


def test_a_store_opened_before_is_not_probed_again_while_it_is_the_same_file(tmp_path):
    """A helper serves its sweep job's runs one after another: the store it opened for
    the first is reused, not locked and probed again, while the SQLite file is the one it
    opened; a store deleted since is made anew, and a file put in its place is probed
    (and refused, if it is no store)."""
    import sqlite3

    db = tmp_path / "mlflow.db"
    uri = f"sqlite:///{db}"
    first = store.open_store(uri)
    first.create_experiment("x")
    assert store.open_store(uri) is first
    db.unlink()
    again = store.open_store(uri)
    assert again is not first and db.stat().st_size > 0
    # the new file, not the deleted one MLflow's pooled connection had open (it went on
    # reading that one, and its first write failed: "attempt to write a readonly database")
    assert "x" not in [e.name for e in again.search_experiments()]
    again.create_experiment("y")
    con = sqlite3.connect(db)
    assert con.execute("SELECT name FROM experiments").fetchall() == [("y",)]
    con.close()
    db.unlink()
    db.write_bytes(b"not a store, " * 1000)  # another file at that path
    with pytest.raises(store.StoreError, match="not an SQLite database|file is not a database"):
        store.open_store(uri)
