"""The MLflow UI, opened on the comparison of learners: ``python -m hcnm_lab.tracking.ui``.

MLflow 3's UI opens an experiment in its GenAI view ("Send your first trace") and its
runs page on whatever charts sort first. This module makes it open where a researcher
looks first:

- **The experiment's tags** (set when this package creates an experiment, and by the
  command for one made before): ``mlflow.experimentKind = custom_model_development``
  (training runs) and ``mlflow.sharedViewState.hcnm``, a saved view of the runs page
  (MLflow's "shared view", opened with ``viewStateShareKey=hcnm``): runs grouped by
  learner, the learner, scene and seed tags and the summary as the table's columns
  (:data:`TAG_COLUMNS`, :data:`TABLE_COLUMNS`), and first among the charts the per-round
  success, SPL, collisions and simulated time, one line per learner
  (:data:`CHART_METRICS`).
- **One colour per learner.** MLflow colours a group by a hash of its id,
  ``tag.<key>.<value>`` (``getStableColorForRun`` in its UI, over a palette of 29). Under
  the ``learner`` tag the single CNM's navy is hard to tell from HCNM's blue, so the
  view groups by the tag :data:`GROUP_TAG`, which every run carries with its learner's
  name, and under which HCNM, the single CNM and HRLM are blue, rust and green
  (:func:`group_colour`; ``tests/test_ui.py`` reads the colours off the rendered page).
- **No run counted twice.** An experiment can hold a sweep and single runs made before
  it, or two sweeps; the address filters the runs to one sweep's (children of its parent
  run; the latest sweep unless told), so each learner's group is that sweep's seeds.

:func:`main` starts ``mlflow ui`` on a local store (or uses the tracking server the
store is), tags the experiment while the server boots, and prints the address once both
are done; ``docs/tracking.md`` says more.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from dataclasses import dataclass
from typing import Any

from hcnm_lab.core import metrics
from hcnm_lab.core.errors import UserError, one_line_errors
from hcnm_lab.tracking import store

KIND_TAG = "mlflow.experimentKind"
#: MLflow's name for an experiment of training runs.
KIND = "custom_model_development"
#: The key of the saved view; the tag is ``mlflow.sharedViewState.<key>``.
VIEW_KEY = "hcnm"
VIEW_TAG_PREFIX = "mlflow.sharedViewState."
#: The tag the view groups runs by: the run's learner (see the module docstring).
GROUP_TAG = "compare"
#: Tags shown as columns: what tells runs apart.
TAG_COLUMNS = ("learner", "scene", "seed")
#: Summary metrics shown as columns, as stored (``eval/success`` is stored as
#: ``eval_mean/success``).
TABLE_COLUMNS = tuple(metrics.stored_key(metrics.REPORT_COLUMNS[c]) for c in (
    "success", "converged_round", "convergence_time_s", "eval_success", "eval_collisions",
    "eval_spl"))
#: Per-round metrics charted first, one line per learner (averaged over its runs).
CHART_METRICS = ("round/success", metrics.SPL, "round/collisions", "round/sim_time_s")
SECTION = "hcnm-comparison"
SECTION_NAME = "Learners compared, round by round"
#: MLflow's UI palette, in its order (``RUNS_COLOR_PALETTE``, MLflow 3.18).
PALETTE = ("#a6630c", "#c83243", "#b45091", "#8a63bf", "#434a93", "#137dae", "#04867d",
           "#308613", "#facb66", "#1f272d", "#445461", "#5f7281", "#8396a5", "#93320b",
           "#be501e", "#de7921", "#f2be88", "#115026", "#277c43", "#3ba65e", "#8ddda8",
           "#9e102c", "#c82d4c", "#e65b77", "#f792a6", "#0e538b", "#2272b4", "#4299e0",
           "#8acaff")


def group_colour(value: str, key: str = GROUP_TAG) -> str:
    """The colour MLflow's UI gives the group of runs whose tag ``key`` is ``value``
    (its ``getStableColorForRun`` of the group id ``tag.<key>.<value>``)."""
    a = b = 0
    for ch in f"tag.{key}.{value}":
        a = (a + ord(ch)) % 255
        b = (b + a) % 255
    return PALETTE[(a | (b << 8)) % len(PALETTE)]


def _column(kind: str, key: str) -> str:
    """A column of the runs table as the UI names it: ``metrics.`run/success```."""
    return f"{kind}.`{key}`"


def _line_chart(key: str) -> dict[str, Any]:
    return {"type": "LINE", "uuid": f"hcnm-{key.replace('/', '-')}", "metricKey": key,
            "selectedMetricKeys": [key], "xAxisKey": "step", "scaleType": "linear",
            "xAxisScaleType": "linear", "lineSmoothness": 0, "range": {}, "deleted": False,
            "isGenerated": False, "metricSectionId": SECTION, "useGlobalXaxisKey": False,
            "useGlobalLineSmoothing": False}


def view_state(search: str | None = None) -> dict[str, Any]:
    """The saved view of the runs page (the shape MLflow's UI stores its own in), of the
    runs the MLflow filter ``search`` selects (all without)."""
    columns = [_column("tags", t) for t in TAG_COLUMNS] + [_column("metrics", m)
                                                          for m in TABLE_COLUMNS]
    state = {
        "selectedColumns": columns,
        "columnOrder": columns,  # what tells runs apart first
        "orderByKey": _column("metrics", TABLE_COLUMNS[0]),
        "orderByAsc": False,
        "groupBy": {"groupByKeys": [{"mode": "tag", "groupByData": GROUP_TAG}],
                    "aggregateFunction": "average"},
        "useGroupedValuesInCharts": True,
        # one chart a row: its legend then holds every learner in one line (three to a row
        # left room for two entries of three)
        "compareRunSections": [{"uuid": SECTION, "name": SECTION_NAME, "display": True,
                                "isReordered": True, "deleted": False,
                                "isGenerated": False, "columns": 1, "cardHeight": 320}],
        "compareRunCharts": [_line_chart(m) for m in CHART_METRICS],
        "isAccordionReordered": True,
    }
    if search:  # MLflow's UI takes a shared view's search facets from the view itself
        state["searchFilter"] = search
    return state


def experiment_tags() -> dict[str, str]:
    """The tags a new experiment gets."""
    return {KIND_TAG: KIND, VIEW_TAG_PREFIX + VIEW_KEY: json.dumps(view_state())}


def runs_url(server: str, experiment_id: str, charts: bool = False,
             key: str = VIEW_KEY) -> str:
    """The address of an experiment's runs page in the saved view ``key``: the table, or
    with ``charts`` the charts. (A search facet in the address, ``searchFilter=...``,
    would make the UI skip the saved view: a view of some runs carries its own filter.)"""
    mode = "CHART" if charts else "TABLE"
    return (f"{server.rstrip('/')}/#/experiments/{experiment_id}/runs?viewStateShareKey="
            f"{key}&compareRunsMode={mode}&workflowType=machine_learning")


def run_url(server: str, experiment_id: str, run_id: str) -> str:
    """The address of one run's page."""
    return f"{server.rstrip('/')}/#/experiments/{experiment_id}/runs/{run_id}"


def children_filter(parent_run_id: str) -> str:
    """The MLflow filter of a sweep's runs: the children of its parent run."""
    return f"tags.`mlflow.parentRunId` = '{parent_run_id}'"


def command(run_id: str | None = None, sweep_id: str | None = None,
            uri: str | None = None) -> str:
    """The command that opens the UI on a run or a sweep (``uri`` named unless it is the
    default store of the directory the command is typed in)."""
    cmd = "python -m hcnm_lab.tracking.ui"
    if sweep_id:
        cmd += f" --sweep {sweep_id}"
    elif run_id:
        cmd += f" --run {run_id}"
    if uri and uri != store.default_uri():
        cmd += f" --tracking-uri {uri}"
    return cmd


def where_line(what: str, experiment: str, uri: str, run_id: str | None = None,
               sweep_id: str | None = None) -> str:
    """The line a run or a sweep ends with: what was stored where, and how to look."""
    return (f"stored: {what} in experiment {experiment!r} at {uri}; look at it: "
            f"{command(run_id, sweep_id, uri)}")


@dataclass
class Target:
    """What the UI is opened on: an experiment, and either one run or a sweep's runs."""

    experiment_id: str
    experiment: str
    run_id: str | None = None
    parent_run_id: str | None = None
    sweep_id: str | None = None

    @property
    def search(self) -> str | None:
        """The MLflow filter of the runs shown (None: every run of the experiment)."""
        return children_filter(self.parent_run_id) if self.parent_run_id else None

    @property
    def view_key(self) -> str:
        """The saved view's key: one for the whole experiment, one per sweep."""
        return f"{VIEW_KEY}-{self.sweep_id or self.parent_run_id}" if self.parent_run_id \
            else VIEW_KEY

    def url(self, server: str, charts: bool = True) -> str:
        if self.run_id:
            return run_url(server, self.experiment_id, self.run_id)
        return runs_url(server, self.experiment_id, charts=charts, key=self.view_key)

    def describe(self) -> str:
        if self.run_id:
            return f"run {self.run_id} of experiment {self.experiment!r}"
        if self.sweep_id:
            return (f"the runs of sweep {self.sweep_id} in experiment {self.experiment!r}, "
                    f"grouped by learner")
        return f"every run of experiment {self.experiment!r}, grouped by learner"


def _latest_sweep(c: Any, experiment_ids: list[str], sweep_id: str | None = None) -> Any:
    """The newest sweep parent run (of ``sweep_id`` if given) in the experiments."""
    where = "tags.sweep_parent = 'true'" + (f" and tags.sweep_id = '{sweep_id}'"
                                             if sweep_id else "")
    runs = c.search_runs(experiment_ids, where, max_results=1,
                         order_by=["attributes.start_time DESC"])
    return runs[0] if runs else None


def find_target(c: Any, experiment: str | None = None, run_id: str | None = None,
                sweep_id: str | None = None) -> Target:
    """What to open: ``run_id``'s run (its sweep's runs if it is a sweep's parent run),
    ``sweep_id``'s runs, the latest sweep of ``experiment`` (all its runs if it holds no
    sweep), or, given none, the latest sweep or run of the store.

    Raises:
        UserError: No such run, sweep or experiment, or an empty store (one line).
    """
    exps = {e.experiment_id: e.name for e in c.search_experiments()}
    if run_id:
        return _run_target(c, exps, run_id)
    ids = _experiment_ids(exps, experiment)
    parent = _latest_sweep(c, ids, sweep_id) if ids else None
    if sweep_id and parent is None:
        raise UserError(f"--sweep {sweep_id}: no such sweep in this store")
    if parent is not None:
        eid = parent.info.experiment_id
        return Target(eid, exps[eid], parent_run_id=parent.info.run_id,
                      sweep_id=parent.data.tags.get("sweep_id"))
    if experiment:
        return Target(ids[0], experiment)
    return _latest_run_target(c, exps, ids)


def _run_target(c: Any, exps: dict[str, str], run_id: str) -> Target:
    """``run_id``'s run, or its sweep's runs if it is a sweep's parent run."""
    from mlflow.exceptions import MlflowException

    try:
        r = c.get_run(run_id)
    except MlflowException:
        raise UserError(f"--run {run_id}: no such run in this store") from None
    eid = r.info.experiment_id
    if r.data.tags.get("sweep_parent") == "true":
        return Target(eid, exps.get(eid, eid), parent_run_id=run_id,
                      sweep_id=r.data.tags.get("sweep_id"))
    return Target(eid, exps.get(eid, eid), run_id=run_id)


def _experiment_ids(exps: dict[str, str], experiment: str | None) -> list[str]:
    """The ids of the experiments to look in: ``experiment``'s, or, given none, all."""
    if not experiment:
        return list(exps)
    match = [k for k, v in exps.items() if v == experiment]
    if not match:
        known = ", ".join(sorted(exps.values())) or "none"
        raise UserError(f"--experiment {experiment!r}: no such experiment; there are: "
                        f"{known}")
    return match


def _latest_run_target(c: Any, exps: dict[str, str], ids: list[str]) -> Target:
    """The experiment of the newest run in the experiments ``ids``."""
    runs = c.search_runs(ids, max_results=1, order_by=["attributes.start_time DESC"]) \
        if ids else []
    if not runs:
        raise UserError("no runs in this store yet: run python -m hcnm_lab first")
    eid = runs[0].info.experiment_id
    return Target(eid, exps[eid])


def prepare(c: Any, target: Target) -> None:
    """Tag the experiment for the view, and give the runs shown that were stored before
    the :data:`GROUP_TAG` tag existed their learner under it."""
    for k, v in experiment_tags().items():
        c.set_experiment_tag(target.experiment_id, k, v)
    if target.run_id:
        return
    if target.parent_run_id:
        c.set_experiment_tag(target.experiment_id, VIEW_TAG_PREFIX + target.view_key,
                             json.dumps(view_state(target.search)))
    for r in c.search_runs([target.experiment_id], target.search or "", max_results=5000):
        learner = r.data.tags.get("learner")
        if learner and GROUP_TAG not in r.data.tags:
            c.set_tag(r.info.run_id, GROUP_TAG, learner)


def _port_free(host: str, port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex((host, port)) != 0


@dataclass
class Server:
    """An ``mlflow ui`` process and its log: an unnamed file (a line per request), not a
    pipe nobody reads, which would fill and stall the server."""

    proc: subprocess.Popen
    log: Any


def start(uri: str, host: str, port: int) -> Server:
    """Start ``mlflow ui`` on the SQLite store ``uri`` (this interpreter's MLflow) and
    return at once; :func:`wait_up` waits until it answers.

    Raises:
        UserError: The port is taken (one line; nothing started).
    """
    if not _port_free(host, port):
        raise UserError(f"--port {port}: something already listens on {host}:{port}; "
                        "choose another port, or --no-serve to print the address only")
    # one worker and no job runner: a UI for one person (MLflow's default, 4 workers and
    # two job consumers, took 25 s to start on 2 cores; this, 14 s); in a session of its
    # own, so that stop() ends its workers with it
    # (and this project's MLflow settings, its telemetry off too, where not set)
    from hcnm_lab.tracking.environment import DEFAULTS

    env = {**DEFAULTS, **os.environ, "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false"}
    log = tempfile.TemporaryFile("w+")  # noqa: SIM115 (lives as long as the server)
    proc = subprocess.Popen([sys.executable, "-m", "mlflow", "ui", "--backend-store-uri", uri,
                             "--host", host, "--port", str(port), "--workers", "1"],
                            stdout=subprocess.DEVNULL, stderr=log, env=env,
                            start_new_session=True)
    return Server(proc, log)


def wait_up(server: Server, host: str, port: int, timeout_s: float = 120.0) -> None:
    """Return once the ``mlflow ui`` that :func:`start` started answers.

    Raises:
        UserError: It exited, or did not answer within ``timeout_s`` (one line).
    """
    proc = server.proc
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            server.log.seek(0)
            err = server.log.read().strip().splitlines()
            raise UserError(f"mlflow ui exited ({proc.returncode}): "
                            f"{err[-1] if err else 'no message'}")
        try:
            with urllib.request.urlopen(f"http://{host}:{port}/health", timeout=2):
                return
        except (urllib.error.URLError, OSError):
            time.sleep(0.3)
    raise UserError(f"mlflow ui did not answer on {host}:{port} within {timeout_s:.0f} s")


def stop(server: Server) -> None:
    """End ``mlflow ui`` and every process it started (its session's group)."""
    proc = server.proc
    try:
        for sig, wait in ((signal.SIGTERM, 20.0), (signal.SIGKILL, 10.0)):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, sig)
            try:
                proc.wait(timeout=wait)
                return
            except subprocess.TimeoutExpired:
                continue
    finally:
        server.log.close()


def _sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    """``python -m hcnm_lab.tracking.ui [--run ID | --sweep ID | --experiment NAME]
    [--tracking-uri URI] [--port 5000] [--no-serve]``: open MLflow on a run or on a
    comparison of learners (the latest sweep by default), and print its address."""
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.tracking.ui",
                                description=main.__doc__)
    what = p.add_mutually_exclusive_group()
    what.add_argument("--run", help="one run's page (a sweep's parent run: its runs)")
    what.add_argument("--sweep", help="a sweep's runs, grouped by learner")
    p.add_argument("--experiment", help="the latest sweep of this experiment (default: of "
                   "the store), or all its runs if it holds no sweep")
    p.add_argument("--tracking-uri", help="default: sqlite:///<cwd>/mlflow.db")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=5000)
    p.add_argument("--no-serve", action="store_true",
                   help="print the address only (a local store: for an mlflow ui you run)")
    a = p.parse_args(argv)
    uri = store.resolve_uri(a.tracking_uri)
    path = store.sqlite_path(uri)
    if path is not None and not path.is_file():
        raise UserError(f"no MLflow store at {path}: run python -m hcnm_lab there first, or "
                        "give --tracking-uri")
    store.check_reachable(uri)
    remote = uri.startswith(("http://", "https://"))
    server = uri if remote else f"http://{a.host}:{a.port}"
    if remote or a.no_serve:
        target = _prepared(uri, a)
        print(f"{target.describe()}:\n{target.url(server)}", flush=True)
        return 0
    signal.signal(signal.SIGTERM, _sigterm)  # kill, a scheduler: stop the UI with this
    # The server boots (mostly its imports: 6-8 s on 2 cores) while this process imports
    # MLflow and tags the experiment; the address is printed once both are done.
    ui = start(uri, a.host, a.port)
    try:
        target = _prepared(uri, a)
        wait_up(ui, a.host, a.port)
        print(f"MLflow UI on {target.describe()} (Ctrl-C stops it):\n{target.url(server)}",
              flush=True)
        return ui.proc.wait()
    except KeyboardInterrupt:
        return 0
    finally:
        stop(ui)


def _prepared(uri: str, a: argparse.Namespace) -> Target:
    """What the command opens (``--run``, ``--sweep``, ``--experiment`` or the latest
    sweep), its experiment tagged for the UI (:func:`prepare`)."""
    c = store.open_store(uri)
    target = find_target(c, a.experiment, a.run, a.sweep)
    prepare(c, target)
    return target


if __name__ == "__main__":
    raise SystemExit(main())
