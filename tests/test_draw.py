"""Figures drawn after the run: a sweep's runs store none by default
(``tracking.figures: null``), and ``python -m hcnm_lab.draw`` draws them from what each
run stored, the same pixels a run that drew them live stored. Runs it cannot draw are
counted and named, and make it exit non-zero. Each sweep and each draw is a subprocess,
as a user would type it, into a real SQLite store."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pytest
from mlflow.tracking import MlflowClient
from PIL import Image

from hcnm_lab.tracking.spec import run_spec

pytestmark = [pytest.mark.xdist_group("draw"), pytest.mark.slow]  # slow: every test starts processes

SHORT = ["max_rounds=2", "sim.round_time_limit_s=60"]
FIGURES = ("paths.png", "path_probabilities.png")


def _sweep(d: Path, uri: str, experiment: str, *args: str) -> None:
    p = subprocess.run([sys.executable, "-m", "hcnm_lab", "-m", "learner=hcnm,cnm", "seed=1",
                        *SHORT, f"tracking.uri={uri}", f"tracking.experiment={experiment}",
                        f"hydra.sweep.dir={experiment}", *args], cwd=d, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr


def draw(d: Path, *args: str, process: bool = False) -> subprocess.CompletedProcess:
    """``python -m hcnm_lab.draw ARGS`` in ``d``: as a process (``process=True``: what a
    user types, once in this file), else its ``main`` in this process, its output captured
    (the same code on the same store, without importing MLflow again: about 4 s a call)."""
    if process:
        return subprocess.run([sys.executable, "-m", "hcnm_lab.draw", *args], cwd=d,
                              capture_output=True, text=True, timeout=300)
    import contextlib
    import io
    import os

    from hcnm_lab.draw import main

    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        os.chdir(d)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as e:  # argparse's usage errors
                code = e.code
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(["hcnm_lab.draw", *args], code, out.getvalue(),
                                       err.getvalue())


def children(c: MlflowClient, experiment: str) -> dict[str, object]:
    """The sweep's job runs by name (the parent run left out)."""
    exp = c.get_experiment_by_name(experiment)
    return {r.info.run_name: r for r in c.search_runs([exp.experiment_id])
            if r.data.tags.get("sweep_parent") != "true"}


def pixels(c: MlflowClient, run: object, name: str) -> np.ndarray:
    with tempfile.TemporaryDirectory() as tmp:
        return np.asarray(Image.open(c.download_artifacts(run.info.run_id,
                                                          f"figures/{name}", tmp)))


@pytest.fixture(scope="module")
def stored(tmp_path_factory, store_at):
    """A store with the same two-job sweep twice: by default (``later``) and with
    ``tracking.figures=true`` (``live``); and its two runs with ``tracking.artifacts=false``
    (``bare``)."""
    d = tmp_path_factory.mktemp("draw")
    uri = store_at(d / "mlflow.db")
    _sweep(d, uri, "later")
    _sweep(d, uri, "live", "tracking.figures=true")
    # the same two jobs with tracking.artifacts=false, run here (a third sweep's
    # processes would import MLflow again, for nothing draw reads)
    from hcnm_lab.app import run
    from hcnm_lab.config.composition import compose

    for learner in ("hcnm", "cnm"):
        run(compose([f"learner={learner}", "seed=1", *SHORT, f"tracking.uri={uri}",
                     "tracking.experiment=bare", "tracking.artifacts=false",
                     "tracking.background=false", "tracking.progress=false"]))
    return d, uri


def test_figures_are_drawn_for_single_runs_and_not_in_sweeps_unless_asked():
    from hcnm_lab.config.composition import compose
    from hcnm_lab.config.settings import settings_from

    def figures(*overrides: str, job: dict | None = None) -> bool:
        cfg = compose(list(overrides))
        return run_spec(settings_from(cfg), cfg, job).figures

    assert figures() is True
    assert figures(job={"sweep_id": "s"}) is False
    assert figures("tracking.figures=true", job={"sweep_id": "s"}) is True
    assert figures("tracking.figures=false") is False


def test_draw_gives_a_sweeps_runs_the_figures_a_live_run_stores(stored):
    d, uri = stored
    c = MlflowClient(uri)
    later, live = children(c, "later"), children(c, "live")
    assert sorted(later) == sorted(live) == ["cnm-mixed-s1-j1", "hcnm-mixed-s1-j0"]
    for r in later.values():
        assert not c.list_artifacts(r.info.run_id, "figures")
        assert "round_states.json" in {a.path for a in c.list_artifacts(r.info.run_id)}
    for r in live.values():
        assert {Path(a.path).name for a in c.list_artifacts(r.info.run_id, "figures")} == \
            set(FIGURES)

    p = draw(d, "--experiment", "later", "--tracking-uri", uri, process=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("drew the figures of 2 runs; 0 had figures, 0 stored no "
                               "trajectory ("), p.stdout
    assert "draw: 2 of 2 runs looked at, 2 drawn" in p.stderr
    for name, r in later.items():
        for f in FIGURES:
            same = np.array_equal(pixels(c, r, f), pixels(c, live[name], f))
            assert same, (name, f)

    p = draw(d, "--experiment", "later", "--tracking-uri", uri)
    assert p.returncode == 0 and p.stdout.startswith(
        "drew the figures of 0 runs; 2 had figures (--force draws them again)"), p.stdout
    one = later["hcnm-mixed-s1-j0"].info.run_id
    p = draw(d, "--run", one, "--force", "--tracking-uri", uri)
    assert p.returncode == 0 and p.stdout.startswith("drew the figures of 1 run;"), p.stdout
    same = np.array_equal(pixels(c, later["hcnm-mixed-s1-j0"], FIGURES[0]),
                          pixels(c, live["hcnm-mixed-s1-j0"], FIGURES[0]))
    assert same
    # one sweep's runs: the two of this one, none of another
    sweep_id = later["cnm-mixed-s1-j1"].data.tags["sweep_id"]
    p = draw(d, "--experiment", "later", "--sweep", sweep_id, "--force", "--tracking-uri", uri)
    assert p.returncode == 0 and p.stdout.startswith("drew the figures of 2 runs;"), p.stdout
    p = draw(d, "--experiment", "later", "--sweep", "20000101-000000-000000", "--tracking-uri",
             uri)
    assert p.returncode == 0 and p.stdout.startswith("drew the figures of 0 runs; 0 had"), \
        p.stdout


def test_a_warm_started_run_is_drawn_without_the_state_it_started_from(stored):
    """A transfer phase's config names the learner state it started from, a file a
    sweep does not keep: the figures need only the learner's behaviour paths."""
    d, uri = stored
    c = MlflowClient(uri)
    run, live = children(c, "later")["hcnm-mixed-s1-j0"], children(c, "live")["hcnm-mixed-s1-j0"]
    config = Path(unquote(urlparse(run.info.artifact_uri).path)) / "config.yaml"
    kept = config.read_text()
    assert "init_from: null" in kept
    config.write_text(kept.replace("init_from: null", f"init_from: {d / 'gone.json'}"))
    try:
        p = draw(d, "--run", run.info.run_id, "--force", "--tracking-uri", uri)
    finally:
        config.write_text(kept)
    assert p.returncode == 0 and p.stdout.startswith("drew the figures of 1 run;"), p.stderr
    for f in FIGURES:
        same = np.array_equal(pixels(c, run, f), pixels(c, live, f))
        assert same, f


def test_draw_names_the_runs_it_could_not_draw_and_fails(stored):
    d, uri = stored
    c = MlflowClient(uri)
    bad = children(c, "later")["cnm-mixed-s1-j1"]
    # a trajectory file the store holds, broken on disk
    broken = Path(unquote(urlparse(bad.info.artifact_uri).path)) / "trajectories" / \
        "round_002.parquet"
    kept = broken.read_bytes()
    broken.write_bytes(b"not parquet")
    try:
        p = draw(d, "--experiment", "later", "--experiment", "bare", "--force",
                 "--tracking-uri", uri)
    finally:
        broken.write_bytes(kept)
    assert p.returncode == 1, p.stderr
    warnings = [ln for ln in p.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warnings) == 1, p.stderr
    assert warnings[0].startswith(f"warning: run {bad.info.run_id} (cnm-mixed-s1-j1): "
                                  "figures not stored: ")
    assert p.stdout.startswith("drew the figures of 1 run; 0 had figures, 2 stored no "
                               "trajectory, 1 failed (warnings above)"), p.stdout

    p = draw(d, "--experiment", "nope", "--tracking-uri", uri)
    assert p.returncode == 2
    assert p.stderr.strip() == ("error: no experiment 'nope' in the store; experiments "
                                "there: Default, bare, later, live")
    p = draw(d, "--tracking-uri", uri)
    assert p.returncode == 2 and "name the runs: --experiment NAME and/or --run RUN_ID" in \
        p.stderr
    p = draw(d, "--experiment", "later", "--tracking-uri", f"sqlite:///{d}/typo.db")
    assert p.returncode == 2 and p.stderr.startswith("error: no MLflow store at "), p.stderr
    assert not (d / "typo.db").exists()
