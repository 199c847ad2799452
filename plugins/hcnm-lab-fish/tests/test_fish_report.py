"""The report section ``fish_navigation``: Fig. 18 from a logged ``+experiment=fish`` sweep."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from hcnm_lab.core.registry import REPORT_SECTIONS

from hcnm_lab_fish.report_section import FIGURE, fish_navigation

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def python_m(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "HYDRA_FULL_ERROR": "0", "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_fish_sweep_report_ends_in_fig18(tmp_path, store_at):
    uri = store_at(tmp_path / "mlflow.db")
    sweep = python_m("hcnm_lab", "-m", "+experiment=fish", "seed=range(2)", "max_rounds=2",
                     "sim.round_time_limit_s=30", f"tracking.uri={uri}",
                     f"hydra.sweep.dir={tmp_path}/multirun", cwd=tmp_path)
    assert sweep.returncode == 0, sweep.stderr[-2000:]
    rep = python_m("hcnm_lab.report", "--experiment", "fish", "--tracking-uri", uri,
                   "--out", str(tmp_path / "report"), cwd=tmp_path)
    assert rep.returncode == 0, rep.stderr[-2000:]
    md = (tmp_path / "report" / "report.md").read_text()
    assert "## Fig. 18: navigation error (fish pond)" in md
    assert f"]({FIGURE})" in md
    # both robots kept (one scene and learner, two robots) with 2 seeds each
    assert "| evaluation, reached the goal |" in md  # the comparison on runs that navigate
    assert "| particle (robot=disk) | 2 |" in md
    assert "| robotic fish (robot=fish) | 2 |" in md
    assert "report section" not in md  # no section failed
    # the summary tables keep the robots apart too: one table each, 2 runs, never 4
    assert "### fishpond (disk)" in md and "### fishpond (fish)" in md
    assert "| HCNM | 4 |" not in md
    png = tmp_path / "report" / FIGURE
    assert png.read_bytes()[:8] == PNG_MAGIC and png.stat().st_size > 1000


def test_the_section_is_registered_and_silent_without_fishpond_runs(tmp_path):
    from hcnm_lab.config.plugins import load_plugins

    load_plugins()
    assert REPORT_SECTIONS.get("fish_navigation").obj is fish_navigation
    runs = pd.DataFrame({
        "run_id": ["a", "b"], "scene": ["static", "utrap"], "learner": ["hcnm", "hrlm"],
        "seed": [0, 0], "converged_round": [1.0, float("nan")],
        "config": [{"env.name": "static", "robot.name": "disk"},
                   {"env.name": "utrap", "robot.name": "disk"}]})
    assert fish_navigation(runs, tmp_path, None) == []
    assert fish_navigation(runs.iloc[0:0], tmp_path, None) == []
    assert not list(tmp_path.iterdir())  # nothing written, no store touched
