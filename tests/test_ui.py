"""What the MLflow UI opens on: new experiments are tagged so that it shows training
runs, grouped by learner, with the summary columns and per-round charts first; and, when
headless Chromium is installed (Debian: ``apt-get install chromium``), the UI itself is
opened on a real ``mlflow server`` and its page read back."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import time

import pytest
from mlflow.entities import Metric
from mlflow.tracking import MlflowClient
from test_tracking import mlflow_server  # noqa: F401  (a fixture)

from hcnm_lab import metrics
from hcnm_lab.tracking import store, ui

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def test_new_experiments_are_tagged_for_the_ui(tmp_path, store_at):
    from hcnm_lab.app import compose, run

    uri = store_at(tmp_path / "mlflow.db")
    run(compose(["max_rounds=1", "eval_rounds=0", "sim.round_time_limit_s=5",
                 f"tracking.uri={uri}", "tracking.experiment=by-a-run",
                 "tracking.progress=false", "tracking.artifacts=false"]))
    exp = MlflowClient(uri).get_experiment_by_name("by-a-run")
    assert exp.tags[ui.KIND_TAG] == ui.KIND  # a run's experiment is tagged
    c, eid = store.open_experiment(uri, "tagged", tags=ui.experiment_tags())
    tags = c.get_experiment(eid).tags
    assert tags[ui.KIND_TAG] == "custom_model_development"
    view = json.loads(tags[ui.VIEW_TAG_PREFIX + ui.VIEW_KEY])
    # the table shows the summary under its stored names (hcnm_lab.metrics owns them)
    assert "metrics.`run/success`" in view["selectedColumns"]
    assert "metrics.`eval_mean/success`" in view["selectedColumns"]
    assert metrics.stored_key("eval/collisions") in ui.TABLE_COLUMNS
    assert [ch["metricKey"] for ch in view["compareRunCharts"]] == ["round/success",
                                                                     "round/collisions"]
    assert view["groupBy"]["groupByKeys"] == [{"mode": "tag", "groupByData": "learner"}]


def test_an_older_experiment_can_be_tagged_afterwards(tmp_path, capsys, store_at):
    uri = store_at(tmp_path / "mlflow.db")
    c = store.open_store(uri)
    eid = c.create_experiment("old")
    assert ui.main(["--experiment", "old", "--tracking-uri", uri]) == 0
    assert ui.KIND_TAG in c.get_experiment(eid).tags
    out = capsys.readouterr().out
    assert f"#/experiments/{eid}/runs?viewStateShareKey=hcnm&compareRunsMode=TABLE" in out
    assert ui.main(["--experiment", "nope", "--tracking-uri", uri]) == 2
    assert capsys.readouterr().err.startswith("error: no experiment 'nope'")


def _page(url: str, screenshot=None) -> str:
    """The page's text once its scripts have run (and a screenshot, if asked)."""
    args = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
            "--window-size=1500,950", "--virtual-time-budget=20000"]
    if screenshot is not None:
        subprocess.run([*args, f"--screenshot={screenshot}", url], capture_output=True,
                       timeout=120)
    html = subprocess.run([*args, "--dump-dom", url], capture_output=True, text=True,
                          timeout=120).stdout
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))  # the page's text


@pytest.mark.server
@pytest.mark.browser
@pytest.mark.skipif(CHROMIUM is None, reason="no headless Chromium (apt-get install chromium)")
def test_the_ui_opens_on_the_learners_compared(tmp_path, mlflow_server):  # noqa: F811
    """Three learners' runs in a tagged experiment: the runs table opens in the Model
    training view with the runs grouped by learner and the summary columns; the charts
    open with the per-round comparison first. Screenshots are left in tmp_path."""
    c, eid = store.open_experiment(mlflow_server, "ui", tags=ui.experiment_tags())
    for learner in ("hcnm", "cnm", "hrlm"):
        r = c.create_run(eid, tags={"learner": learner, "scene": "mixed", "seed": "0"},
                         run_name=f"{learner}-mixed-s0")
        ts = int(time.time() * 1000)
        ms = [Metric(k, float(i % 2), ts, i) for i in range(1, 5)
              for k in ("round/success", "round/collisions")]
        ms += [Metric(k, 1.0, ts, 5) for k in ui.TABLE_COLUMNS]
        MlflowClient(mlflow_server).log_batch(r.info.run_id, metrics=ms)
        c.set_terminated(r.info.run_id)
    table = _page(ui.runs_url(mlflow_server, eid), tmp_path / "table.png")
    assert "Send your first trace" not in table  # not the GenAI view
    for learner in ("hcnm", "cnm", "hrlm"):
        assert f"Group: {learner}" in table
    for key in ("run/success", "eval_mean/collisions"):
        assert key in table, key
    charts = _page(ui.runs_url(mlflow_server, eid, charts=True), tmp_path / "charts.png")
    # the first section holds both per-round charts (no "round" section is made for
    # them); the summary's sections come after it
    first = charts.index("Learners compared: success and collisions per round (2)")
    assert first < charts.index(" run (3)") and first < charts.index(" eval_mean (3)")
    assert "Add chart round (" not in charts
    for png in ("table.png", "charts.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
