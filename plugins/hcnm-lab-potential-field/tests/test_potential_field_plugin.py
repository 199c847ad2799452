"""The potential-field plugin through the app, and its absence."""

from __future__ import annotations

import subprocess
import sys

import pytest


@pytest.mark.slow
def test_cli_runs_the_potential_field(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "hcnm_lab", "env=static",
                           "learner=potential_field", "max_rounds=1", "eval_rounds=0",
                           "tracking=console"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "converged in round 1" in proc.stderr + proc.stdout


@pytest.mark.slow
def test_without_the_plugin_the_known_learners_are_listed(run_without_plugin):
    code = "import runpy\nrunpy.run_module('hcnm_lab', run_name='__main__')"
    proc = run_without_plugin(code, "learner=potential_field",
                              "tracking=none")
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("error: learner=potential_field: unknown option "
                                   "'potential_field' of config group 'learner'; options: "
                                   "cnm, hcnm, hrlm")
    proc = run_without_plugin(code, "learner.name=potential_field",
                              "tracking=none")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1].startswith(
        "error: learner.name: unknown learner 'potential_field'; known: cnm, hcnm, hrlm")
