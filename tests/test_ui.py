"""What the MLflow UI opens on: the README's command (``python -m hcnm_lab.tracking.ui``)
tags the experiment, starts ``mlflow ui`` and prints an address; in headless Chromium
(Debian: ``apt-get install chromium``) that address shows one sweep's runs, grouped by
learner without double counting, with the learner, scene and seed as columns, and charts
per round with every learner in the legend, each in a colour of its own."""

from __future__ import annotations

import json
import re
import shutil
import socket
import subprocess
import sys
import time
from itertools import combinations

import pytest
from mlflow.entities import Metric
from mlflow.tracking import MlflowClient
from test_tracking import free_port

from hcnm_lab.core import metrics
from hcnm_lab.testing import processes
from hcnm_lab.tracking import store, ui

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
LEARNERS = ("hcnm", "cnm", "hrlm")


def test_new_runs_and_experiments_are_tagged_for_the_ui(tmp_path, store_at):
    from hcnm_lab.app import run
    from hcnm_lab.config.composition import compose

    uri = store_at(tmp_path / "mlflow.db")
    result = run(compose(["max_rounds=1", "eval_rounds=0", "sim.round_time_limit_s=5",
                          f"tracking.uri={uri}", "tracking.experiment=by-a-run",
                          "tracking.progress=false", "tracking.artifacts=false"]))
    c = MlflowClient(uri)
    exp = c.get_experiment_by_name("by-a-run")
    assert exp.tags[ui.KIND_TAG] == ui.KIND  # a run's experiment is tagged
    assert c.get_run(result.run_id).data.tags[ui.GROUP_TAG] == "hcnm"  # its group
    assert result.where == (f"stored: run {result.run_id} in experiment 'by-a-run' at {uri}; "
                            f"look at it: python -m hcnm_lab.tracking.ui --run "
                            f"{result.run_id} --tracking-uri {uri}")
    view = json.loads(exp.tags[ui.VIEW_TAG_PREFIX + ui.VIEW_KEY])
    # the table shows the summary under its stored names (hcnm_lab.core.metrics owns them)
    assert "metrics.`run/success`" in view["selectedColumns"]
    assert "metrics.`eval_mean/success`" in view["selectedColumns"]
    assert view["columnOrder"][:3] == ["tags.`learner`", "tags.`scene`", "tags.`seed`"]
    assert metrics.stored_key("eval/collisions") in ui.TABLE_COLUMNS
    assert [ch["metricKey"] for ch in view["compareRunCharts"]] == list(ui.CHART_METRICS)
    assert view["groupBy"]["groupByKeys"] == [{"mode": "tag", "groupByData": ui.GROUP_TAG}]
    assert "searchFilter" not in view  # the experiment's own view: every run


def test_each_learner_has_a_colour_of_its_own():
    """MLflow's hash of ``tag.learner.<name>`` gives HCNM and the single CNM two blues;
    under the group tag the three are blue, rust and green."""
    assert ui.group_colour("hcnm", "learner") == "#137dae"  # MLflow's own choice, by hand
    assert ui.group_colour("cnm", "learner") == "#434a93"
    colours = [ui.group_colour(n) for n in LEARNERS]
    assert colours == ["#0e538b", "#93320b", "#308613"]


def _log(c: MlflowClient, eid: str, learner: str, seed: int, tags: dict, ts: int) -> str:
    r = c.create_run(eid, tags={"learner": learner, "scene": "mixed", "seed": str(seed),
                                **tags}, run_name=f"{learner}-mixed-s{seed}")
    ms = [Metric(k, float((i + seed) % 2), ts, i) for i in range(1, 5)
          for k in ui.CHART_METRICS]
    ms += [Metric(k, 1.0, ts, 5) for k in ui.TABLE_COLUMNS]
    c.log_batch(r.info.run_id, metrics=ms)
    c.set_terminated(r.info.run_id)
    return r.info.run_id


def sweep_store(tmp_path, store_at) -> tuple[str, str]:
    """A store with a single HCNM run, then a sweep of the three learners over two seeds
    (one of its runs stored before runs carried the group tag); returns (uri, sweep id)."""
    uri = store_at(tmp_path / "mlflow.db")
    c, eid = store.open_experiment(uri, "ui", tags=ui.experiment_tags())
    c = MlflowClient(uri)
    ts = int(time.time() * 1000)
    _log(c, eid, "hcnm", 0, {ui.GROUP_TAG: "hcnm"}, ts)  # an earlier single run
    sweep = "20261223-000000-abcdef"
    parent = c.create_run(eid, tags={"sweep_id": sweep, "sweep_parent": "true"},
                          run_name=f"sweep-{sweep}").info.run_id
    for learner in LEARNERS:
        for seed in (0, 1):
            group = {} if (learner, seed) == ("cnm", 1) else {ui.GROUP_TAG: learner}
            _log(c, eid, learner, seed, {"sweep_id": sweep, "mlflow.parentRunId": parent,
                                          **group}, ts)
    c.set_terminated(parent)
    return uri, sweep


def test_the_command_finds_the_latest_sweep_and_names_what_it_opens(tmp_path, store_at,
                                                                    capsys):
    uri, sweep = sweep_store(tmp_path, store_at)
    assert ui.main(["--tracking-uri", uri, "--no-serve", "--port", "5999"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"the runs of sweep {sweep} in experiment 'ui', grouped by learner:"
    assert out[1].startswith("http://127.0.0.1:5999/#/experiments/")
    assert f"viewStateShareKey=hcnm-{sweep}&compareRunsMode=CHART" in out[1]
    c = MlflowClient(uri)
    exp = c.get_experiment_by_name("ui")
    view = json.loads(exp.tags[f"{ui.VIEW_TAG_PREFIX}hcnm-{sweep}"])
    assert view["searchFilter"].startswith("tags.`mlflow.parentRunId` = ")
    # the run stored before the group tag now has it; the single run is not in the view
    runs = c.search_runs([exp.experiment_id], view["searchFilter"])
    assert sorted(r.data.tags[ui.GROUP_TAG] for r in runs) == sorted(LEARNERS * 2)
    for bad, line in ((["--experiment", "nope"], "error: --experiment 'nope': no such "
                       "experiment; there are: "), (["--sweep", "nope"], "error: --sweep "
                       "nope: no such sweep in this store"),
                      (["--run", "0" * 32], f"error: --run {'0' * 32}: no such run")):
        assert ui.main(["--tracking-uri", uri, "--no-serve", *bad]) == 2
        assert capsys.readouterr().err.startswith(line)
    with socket.socket() as taken:  # a port in use: one line, and no server started
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert ui.main(["--tracking-uri", uri, "--port", str(port)]) == 2
        assert capsys.readouterr().err.startswith(f"error: --port {port}: something "
                                                   "already listens")
    empty = tmp_path / "none.db"
    assert ui.main(["--tracking-uri", f"sqlite:///{empty}", "--no-serve"]) == 2
    assert capsys.readouterr().err.startswith(f"error: no MLflow store at {empty}")


@pytest.mark.server
def test_a_target_that_is_not_there_stops_the_server_started_for_it(tmp_path, store_at):
    """The server boots while the command looks for what to open: a ``--run`` that is
    not in the store is still one line and exit 2, and the ``mlflow ui`` started for it
    is gone when the command ends."""
    uri, _ = sweep_store(tmp_path, store_at)
    port = free_port()
    p = subprocess.run([sys.executable, "-m", "hcnm_lab.tracking.ui", "--tracking-uri", uri,
                        "--port", str(port), "--run", "0" * 32],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    assert p.stderr.strip().splitlines() == [
        f"error: --run {'0' * 32}: no such run in this store"], p.stderr
    assert processes("mlflow", "ui", "--port", str(port)) == []


def _page(url: str, profile, screenshot=None) -> str:
    """The page's DOM once its scripts have run (and a screenshot, if asked), in a
    browser profile of its own (the UI keeps choices per browser)."""
    args = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
            "--window-size=1500,950", "--virtual-time-budget=25000", "--no-first-run",
            "--disable-background-networking", "--disable-component-update",
            "--disable-sync", f"--user-data-dir={profile}"]
    if screenshot is not None:
        subprocess.run([*args, f"--screenshot={screenshot}", url], capture_output=True,
                       timeout=180)
    return subprocess.run([*args, "--dump-dom", url], capture_output=True, text=True,
                          timeout=180).stdout


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


#: A chart's legend entry: its line's colour, then its label.
LEGEND = re.compile(r'stroke: rgb\((\d+), (\d+), (\d+)\);"></path></svg><span[^>]*>'
                    r'(\w+) \(round/success\)</span>')


@pytest.mark.server
@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="no headless Chromium (apt-get install chromium)")
def test_the_readme_command_opens_the_learners_compared(tmp_path, store_at):
    """README's command on a store with a single run and a sweep: it serves the UI and
    its address opens the sweep's runs only, a group of two seeds per learner (the
    single run not counted again), learner, scene and seed as columns, and the per-round
    charts first, every learner in the legend in a colour far from the others'.
    The charts' screenshot is left in tmp_path."""
    uri, _ = sweep_store(tmp_path, store_at)
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "hcnm_lab.tracking.ui", "--tracking-uri",
                             uri, "--port", str(port)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        said = [proc.stdout.readline() for _ in range(2)]
        assert said[1].startswith(f"http://127.0.0.1:{port}/#/"), (said, proc.stderr.read()
                                                                   if proc.poll() else "")
        charts_url = said[1].strip()
        charts = _page(charts_url, tmp_path / "profile-charts", tmp_path / "charts.png")
        table = _text(_page(charts_url.replace("compareRunsMode=CHART",
                                               "compareRunsMode=TABLE"),
                            tmp_path / "profile-table"))
    finally:
        proc.terminate()  # SIGTERM: the command ends, and the server it started with it
        proc.wait(timeout=60)
    with socket.socket() as s:
        assert s.connect_ex(("127.0.0.1", port)) != 0, "mlflow ui still serves"
    text = _text(charts)
    assert "Send your first trace" not in text  # not the GenAI view
    for learner in LEARNERS:  # one group each, of the sweep's two seeds
        assert f"Group: {learner} 2" in text, learner
    assert "6 matching runs" in text and "Additional runs" not in text
    first = text.index(f"{ui.SECTION_NAME} ({len(ui.CHART_METRICS)})")
    assert first < text.index(" round (")  # the comparison is the first section
    legend = {name: tuple(map(int, rgb)) for *rgb, name in LEGEND.findall(charts)}
    assert sorted(legend) == sorted(LEARNERS), legend
    for a, b in combinations(legend.values(), 2):  # far apart in RGB, not two blues
        assert sum((x - y) ** 2 for x, y in zip(a, b, strict=True)) ** 0.5 > 120, legend
    for column in ("learner", "scene", "seed", "run/success"):  # (the grid draws the
        # columns in view: the others are in the saved view, checked above)
        assert f" {column} " in table, column
    for learner in LEARNERS:
        assert f"Group: {learner} 2" in table
    assert (tmp_path / "charts.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
