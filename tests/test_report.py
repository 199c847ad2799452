"""The report on a small real sweep (made here, in tmp_path), end to end: what is read
from the store, the files and figures written, the command line. The claims, tables and
verdicts are tested on an in-memory table of runs in tests/test_report_claims.py, the
statistics against published values and scipy in tests/test_report_stats.py.

The sweep is 2 learners x 2 scenes x 3 seeds, 3 rounds of at most 40 s, with the goal
moved next to the start so that some runs converge and some do not: every number the
report shows comes from these runs, none is written by hand.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from hcnm_lab.report import stats

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parent.parent
PNG = b"\x89PNG\r\n\x1a\n"
SCENES, LEARNERS, SEEDS = ("static", "dynamic"), ("hcnm", "cnm"), (0, 1, 2)
VERDICTS = {stats.HOLDS, stats.DOES_NOT_HOLD, stats.CANNOT_TELL}


def _run(args: list[str], cwd: Path, env: dict | None = None, timeout: float = 240):
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, **(env or {})})


@pytest.fixture(scope="module")
def sweep(tmp_path_factory, store_at):
    """A real multirun logged to SQLite in a temporary folder, and its report."""
    tmp = tmp_path_factory.mktemp("sweep")
    uri = store_at(tmp / "mlflow.db")
    p = _run(["-m", "hcnm_lab", "-m", f"learner={','.join(LEARNERS)}",
              f"env={','.join(SCENES)}", f"seed={','.join(map(str, SEEDS))}",
              "max_rounds=3", "sim.round_time_limit_s=40", "env.goal.x=2.3", "env.goal.y=2.4",
              f"tracking.uri={uri}", "tracking.experiment=t", "tracking.figures=false",
              f"hydra.sweep.dir={tmp / 'multirun'}"], cwd=tmp)
    assert p.returncode == 0, p.stderr[-2000:]
    from hcnm_lab.report.report import write_report

    out = tmp / "report"
    analysis = write_report("t", out, uri)
    return {"tmp": tmp, "uri": uri, "out": out, "analysis": analysis}


# -- the report on real runs -----------------------------------------------------------
def test_summary_has_one_row_per_scene_and_learner(sweep):
    s = pd.read_csv(sweep["out"] / "summary.csv")
    assert len(s) == len(SCENES) * len(LEARNERS)
    assert set(zip(s["scene"], s["learner"], strict=True)) == \
        {(sc, le) for sc in SCENES for le in LEARNERS}
    assert (s["runs"] == len(SEEDS)).all()  # the sweep's parent run is not counted


def test_success_counts_match_the_store(sweep):
    """The summary's successes equal a direct count in MLflow (not via the report)."""
    from mlflow.tracking import MlflowClient

    c = MlflowClient(tracking_uri=sweep["uri"])
    exp = c.get_experiment_by_name("t")
    runs = [r for r in c.search_runs([exp.experiment_id]) if "learner" in r.data.tags]
    s = pd.read_csv(sweep["out"] / "summary.csv").set_index(["scene", "learner"])
    for (scene, learner), row in s.iterrows():
        mine = [r for r in runs if r.data.tags["scene"] == scene
                and r.data.tags["learner"] == learner]
        assert len(mine) == row["runs"]
        assert sum(r.data.metrics["run/success"] == 1 for r in mine) == row["successes"]
        conv = [v for r in mine
                if not math.isnan(v := r.data.metrics.get("run/convergence_time_s", math.nan))]
        assert row["converged_n"] == len(conv)
        if conv:
            assert row["convergence_time_mean"] == pytest.approx(np.mean(conv))


def test_the_report_files_hold_the_tables_claims_and_verdicts(sweep):
    """End to end on the real store: the CSVs and report.md are written, one claim per
    row with a verdict; the statistics and claims themselves are tested on an in-memory
    table (tests/test_report_claims.py)."""
    from hcnm_lab.report.claims import CLAIMS

    claims = pd.read_csv(sweep["out"] / "claims.csv")
    assert list(claims["id"]) == [c.id for c in CLAIMS]
    assert set(claims["verdict"]) <= VERDICTS
    # the scenes this sweep lacks are reported as not measured, not guessed
    assert (claims.loc[claims["scene"].isin(["mixed", "utrap"]), "verdict"]
            == stats.CANNOT_TELL).all()
    comp = pd.read_csv(sweep["out"] / "comparisons.csv")
    assert len(comp) == len(SCENES)  # HCNM vs CNM in each scene
    md = (sweep["out"] / "report.md").read_text()
    assert "## The paper's claims" in md and "94% vs 80%" in md


def test_every_figure_is_a_valid_png(sweep):
    figs = sweep["analysis"].figures
    expected = {"convergence_time", "success_rate", "converged_rounds", "profiles"}
    expected |= {f"{k}_{sc}_{le}" for k in ("paths", "probabilities")
                 for sc in SCENES for le in LEARNERS}
    assert set(figs) == expected, sweep["analysis"].problems
    md = (sweep["out"] / "report.md").read_text()
    for name, path in figs.items():
        assert path.read_bytes()[:8] == PNG, name
        with Image.open(path) as im:
            im.verify()
        assert f"]({path.name})" in md


def test_the_report_reads_the_field_measures_the_runs_stored(sweep):
    # from a real sweep's store: SPL and the outcome split per scene and learner, the
    # learners over the paper's scenes, and the power line
    a = sweep["analysis"]
    s = a.summary
    assert (s["eval_spl_n"] == s["runs"]).all() and (s["eval_outcome_n"] == s["runs"]).all()
    split = s[[f"eval_outcome_{o}_rate" for o in ("success", "collision", "timeout")]]
    np.testing.assert_allclose(split.sum(axis=1), 1.0)
    runs = a.runs
    for _, r in s.iterrows():  # the table's mean is the mean over that group's seeds
        g = runs[(runs["scene"] == r["scene"]) & (runs["learner"] == r["learner"])]
        assert r["eval_spl_mean"] == pytest.approx(g["eval_spl"].mean(), abs=1e-12)
    assert set(a.across["set"]) == {"paper scenes"} and len(a.across) == len(LEARNERS) * 2
    md = (sweep["out"] / "report.md").read_text()
    for head in ("## The field's measures", "## Across scenes", "## How many seeds"):
        assert head in md, head
    assert (sweep["out"] / "across_scenes.csv").is_file()


def test_sweep_filter_and_one_line_errors(sweep):
    from mlflow.tracking import MlflowClient

    from hcnm_lab.report.runs import load_runs

    c = MlflowClient(tracking_uri=sweep["uri"])
    exp = c.get_experiment_by_name("t")
    parent = [r for r in c.search_runs([exp.experiment_id])
              if r.data.tags.get("sweep_parent") == "true"]
    assert len(parent) == 1
    sid = parent[0].data.tags["sweep_id"]
    assert len(load_runs("t", sweep["uri"], sweep=sid)) == 12
    out = sweep["tmp"] / "nothing"
    p = _run(["-m", "hcnm_lab.report", "--experiment", "nope", "--tracking-uri", sweep["uri"],
              "--out", str(out)], cwd=sweep["tmp"], timeout=60)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), p.stderr
    assert "'nope'" in lines[0] and "'t'" not in lines[0] and "t" in lines[0]
    assert not out.exists()


def test_a_report_the_disk_cannot_take_leaves_the_earlier_one_whole(sweep, tmp_path,
                                                                      request, capsys):
    """A real full disk: a report without figures is written on a tmpfs, which is then
    left with room for less than the report with its figures. That one exits 1 in one
    line and leaves the folder as it was, file for file. (Before, it rewrote the CSVs,
    left a figure written in part and the earlier report.md beside them, and ended in a
    traceback.)"""
    import shutil

    from hcnm_lab.report.__main__ import main
    from hcnm_lab.testing import resize, small_disk

    d = small_disk(tmp_path / "disk", "8m", request)
    out = d / "report"
    # the command's main in this process (``python -m hcnm_lab.report`` as a process:
    # test_sweep_filter_and_one_line_errors), its stderr captured
    cmd = ["--experiment", "t", "--tracking-uri", sweep["uri"], "--out", str(out)]
    assert main([*cmd, "--no-figures"]) == 0, capsys.readouterr().err
    before = {f.relative_to(out): f.read_bytes() for f in out.rglob("*") if f.is_file()}
    assert Path("report.md") in before and not list(out.glob("*.png"))
    figures = sum(f.stat().st_size for f in sweep["out"].glob("*.png"))
    assert figures > 256 << 10  # the figures need more than the room left below
    resize(d, f"{shutil.disk_usage(d).used // 1024 + 128}k")
    capsys.readouterr()
    assert main(cmd) == 1
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: report: the report not written (No space left on "
                               "device"), lines[0]
    assert lines[0].endswith(f"{out} is left as it was"), lines[0]
    after = {f.relative_to(out): f.read_bytes() for f in out.rglob("*") if f.is_file()}
    assert after == before
    assert not list(out.glob(".report-partial-*"))


def test_empty_sweep_is_one_line(sweep, capsys):
    from hcnm_lab.report.__main__ import main

    out = sweep["tmp"] / "nothing"
    assert main(["--experiment", "t", "--sweep", "nope", "--tracking-uri", sweep["uri"],
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: sweep 'nope' has no runs"), err
    assert "Traceback" not in "".join(err)


def test_runs_of_another_configuration_are_not_pooled(sweep):
    """A later run of one group with a changed setting (as when a learner is tuned
    between two sweeps) must not be counted as more seeds of the same condition."""
    p = _run(["-m", "hcnm_lab", "env=dynamic", "learner=hcnm", "seed=0", "max_rounds=3",
              "sim.round_time_limit_s=40", "env.goal.x=2.3", "env.goal.y=2.4",
              "learner.beta=0.4", f"tracking.uri={sweep['uri']}", "tracking.experiment=t2",
              "tracking.figures=false", "tracking.progress=false",
              f"hydra.run.dir={sweep['tmp'] / 'single'}"], cwd=sweep["tmp"], timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    from hcnm_lab.report.report import load

    runs = load(["t", "t2"], sweep["uri"])
    g = runs[(runs["scene"] == "dynamic") & (runs["learner"] == "hcnm")]
    assert len(g) == 1 and runs.attrs["n_other_config"] == len(SEEDS)
    assert any("dynamic/hcnm" in m and "learner.beta" in m for m in runs.attrs["problems"])
    assert len(runs) == len(SCENES) * len(LEARNERS) * len(SEEDS) - len(SEEDS) + 1


def test_render_animates_a_round(sweep, capsys):
    from hcnm_lab.render import main

    a = sweep["analysis"]
    run = a.runs[(a.runs["scene"] == "dynamic") & (a.runs["learner"] == "hcnm")].iloc[0]
    gif = sweep["tmp"] / "round1.gif"
    assert main(["--run", run["run_id"], "--round", "1", "--out", str(gif),
                 "--tracking-uri", sweep["uri"], "--max-frames", "6"]) == 0
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with Image.open(gif) as im:
        assert im.n_frames == 6
    capsys.readouterr()
    assert main(["--run", run["run_id"], "--round", "99", "--out", str(gif),
                 "--tracking-uri", sweep["uri"]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "round 99" in err[0]


def test_notebook_runs_headless(sweep, monkeypatch):
    import nbclient
    import nbformat

    path = REPO / "notebooks" / "compare_learners.ipynb"
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") and c.get("execution_count") is None
               for c in nb.cells if c.cell_type == "code"), "clear the notebook's outputs"
    monkeypatch.setenv("HCNM_REPORT_URI", sweep["uri"])
    monkeypatch.setenv("HCNM_REPORT_EXPERIMENT", "t")
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}}).execute()
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if "image/png" in o.get("data", {})]
    # the study's figures, the profiles, and one seed per learner
    assert len(images) == 3 + 1 + 2 * len(LEARNERS)


def test_registered_sections_are_appended_and_a_failing_one_is_a_warning(sweep, tmp_path):
    from hcnm_lab.core.registry import REPORT_SECTIONS
    from hcnm_lab.report.report import write_report
    from hcnm_lab.report.sections import Section

    seen = {}

    def extra(runs, out_dir, context):
        """Test section."""
        seen.update(n=len(runs), uri=context.uri, out=out_dir)
        png = out_dir / "extra.png"
        png.write_bytes(PNG)
        return [Section("Extra section", "some text", [png])]

    def broken(runs, out_dir, context):
        """Test section that fails."""
        raise RuntimeError("boom")

    REPORT_SECTIONS.register("zz_test_extra", extra)
    REPORT_SECTIONS.register("zz_test_broken", broken)
    try:
        a = write_report("t", tmp_path, sweep["uri"], figures=False)
    finally:
        REPORT_SECTIONS.unregister("zz_test_extra")
        REPORT_SECTIONS.unregister("zz_test_broken")
    md = (tmp_path / "report.md").read_text()
    out = seen.pop("out")  # the folder the report is written into, inside the report's
    assert seen == {"n": len(a.runs), "uri": a.runs.attrs["uri"]}
    assert out.parent == tmp_path and not out.exists()  # its files moved in, it removed
    assert md.rstrip().endswith("![Extra section](extra.png)")
    assert a.sections[0].figures == [tmp_path / "extra.png"]
    assert (tmp_path / "extra.png").read_bytes() == PNG
    assert "## Extra section\n\nsome text" in md
    assert "report section 'zz_test_broken' (hcnm_lab) failed: RuntimeError: boom" in md
    assert [s.title for s in a.sections] == ["Extra section"]
