"""The readings study (docs/readings.md): a reading is a set of overrides every phase of
``+experiment=readings`` takes, for all learners or one; the grid measures each claim
under each reading with the report's one evaluator; a killed study resumes, a resumed
phase handing its stored learner state to the next."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from mlflow.tracking import MlflowClient
from omegaconf import OmegaConf

from hcnm_lab.config.composition import compose
from hcnm_lab.config.experiments import phase_configs, reading_overrides
from hcnm_lab.config.settings import settings_from
from hcnm_lab.core.errors import ConfigError
from hcnm_lab.report import stats
from hcnm_lab.report.readings import (
    DEFAULT,
    MEASURE_READINGS,
    as_study,
    grid_markdown,
    measured_by,
    robust,
)
from hcnm_lab.tracking import store


def _readings_cfg(*overrides: str):
    return compose(["+experiment=readings", "tracking=none", *overrides])


def test_every_reading_is_one_documented_override_set_of_keys_that_exist():
    """Each reading composes for each learner it names (a reading of a key a learner lacks
    would fail its jobs), and docs/readings.md and docs/choices.md name every reading."""
    cfg = _readings_cfg()
    readings = OmegaConf.to_container(cfg.experiment.readings)
    assert list(readings)[0] == DEFAULT and readings[DEFAULT] == {}
    docs = (Path(__file__).parents[1] / "docs" / "readings.md").read_text()
    for name in readings:
        assert f"`{name}`" in docs, name
        for who in ("hcnm", "cnm", "hrlm"):
            ovs = reading_overrides(OmegaConf.merge(cfg, {"experiment": {"reading": name}}),
                                    [f"learner={who}"])
            # composed and checked as a run checks it: a key the learner lacks, or a
            # value out of its range, fails here, not in every job of the sweep
            settings_from(compose([f"learner={who}", *ovs]))


def test_a_reading_adds_its_overrides_for_all_learners_and_for_its_own():
    cfg = _readings_cfg("experiment.reading=mover_cooling")
    assert reading_overrides(cfg, ["learner=hcnm"]) == ["learner.mover_cooling=0.95"]
    assert reading_overrides(cfg, ["learner=hcnm", "learner=hrlm"]) == []  # the last wins
    cfg = _readings_cfg("experiment.reading=recovery_end", "experiment.arm=utrap_hrlm")
    [(name, ovs)] = phase_configs(cfg, ["seed=3", "+experiment=readings"])
    assert name == "utrap_hrlm/utrap"
    # the job's own first, the phase's next, the reading's last (it holds in every phase)
    assert ovs == ["seed=3", "env=utrap", "learner=hrlm", "sim.recovery=end"]
    assert reading_overrides(compose(["tracking=none"]), ["learner=hcnm"]) == []  # none


def test_an_unknown_reading_is_one_line_naming_the_known_ones():
    cfg = _readings_cfg("experiment.reading=literal")
    with pytest.raises(ConfigError, match=r"experiment.reading: must be one of paper, "):
        reading_overrides(cfg, [])
    p = subprocess.run([sys.executable, "-m", "hcnm_lab.study", "--readings", "--reading",
                        "literal"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines()[-1].endswith(
        "--reading literal: no such reading; readings: paper, recovery_stop, recovery_end, "
        "sectors_min, sides_behind, mover_cooling, scale_0.6, recovery_stop_retuned, "
        "recovery_end_retuned, sectors_min_retuned, sides_behind_retuned, scale_0.6_retuned")


def test_a_retuned_reading_runs_the_values_tuned_under_it_and_the_study_tunes_first(
        monkeypatch, capsys):
    """``<reading>_retuned``: the reading's overrides, then each learner's values as the
    tuner chose them under it; ``--readings --retuned`` runs the tuner for the three
    learners (the reading's overrides in every trial's runs, one budget each) before
    that reading's sweep, and ``--readings`` alone leaves the retuned readings out."""
    from hcnm_lab import study
    from hcnm_lab.config.experiments import RETUNED_LEARNERS, retune_commands

    cfg = _readings_cfg("experiment.reading=sides_behind_retuned")
    assert reading_overrides(cfg, ["learner=hrlm"]) == [
        "subtasks.side_deg=180", "+learner/retuned/sides_behind@learner=hrlm"]
    cmds = retune_commands(cfg, "sides_behind_retuned")
    assert [c[0] for c in cmds] == [f"learner={le}" for le in RETUNED_LEARNERS]
    assert cmds[0][1:] == ["subtasks.side_deg=180", "tune.dir=docs/tuning/readings/sides_behind",
                           "tune.write=conf/learner/retuned/sides_behind", "--validate"]
    assert retune_commands(cfg, "sides_behind") == []
    for folder in ("", "scale_0.6"):  # a dot is not in Hydra's grammar for a group's name
        bad = OmegaConf.merge(cfg, {"experiment": {"readings": {"sides_behind_retuned": {
            "retuned": folder}}}})
        with pytest.raises(ConfigError,
                           match="sides_behind_retuned.retuned: must name a folder"):
            reading_overrides(bad, ["learner=hcnm"])

    planned = []
    monkeypatch.setattr(study, "_steps", lambda steps, out, page: planned.extend(steps) or 0)
    assert study.main(["--readings", "--reading", "sides_behind_retuned",
                       "tracking.uri=sqlite:///x.db", "hydra/launcher=ray"]) == 0
    cmds = [c[2:] for _, c in planned]
    assert [c[:2] for c in cmds[:3]] == [["hcnm_lab.tune", f"learner={le}"]
                                          for le in RETUNED_LEARNERS]
    assert cmds[0][-1] == "tracking.uri=sqlite:///x.db"  # the store; not the launcher
    assert "hydra/launcher=ray" not in cmds[0] and "hydra/launcher=ray" in cmds[3]
    assert cmds[3][:4] == ["hcnm_lab", "-m", "+experiment=readings",
                           "experiment.reading=sides_behind_retuned"]
    planned.clear()
    study.main(["--readings"])
    names = [c[5].split("=")[1] for _, c in planned if "experiment.reading=" in " ".join(c)]
    assert names == ["paper", "recovery_stop", "recovery_end", "sectors_min",
                     "sides_behind", "mover_cooling", "scale_0.6"]
    assert not [c for _, c in planned if "hcnm_lab.tune" in c]
    # a folder Hydra cannot parse stops the study in one line before its first step
    planned.clear()
    monkeypatch.setattr(study, "_readings_cfg", lambda: bad)
    assert study.main(["--readings", "--retuned"]) == 2
    assert planned == []
    assert capsys.readouterr().err.strip().splitlines() == [
        "error: experiment.readings.sides_behind_retuned.retuned: must name a folder of "
        "conf/learner/retuned in letters, digits and underscores (e.g. scale_0_6); got "
        "'scale_0.6'"]


def test_the_same_learner_state_is_the_same_config_wherever_its_file_is(tmp_path):
    """Resume finds a warm-started phase by its state's content: a new job folder holds
    the same state under another path."""
    a, b, c = (tmp_path / n for n in ("a.json", "b.json", "c.json"))
    a.write_text('{"learner": "hcnm"}')
    b.write_text('{"learner": "hcnm"}')
    c.write_text('{"learner": "cnm"}')

    def h(path) -> str:
        return store.config_hash({"seed": 1, "learner": {"init_from": str(path)}})

    assert h(a) == h(b) != h(c)
    assert h(tmp_path / "missing.json") != h(tmp_path / "other.json")  # paths, then


def _frame(**cols) -> pd.DataFrame:
    n = len(next(iter(cols.values())))
    base = {"phase": [""] * n, "success": [1.0] * n, "converged_round": [1.0] * n,
            "convergence_time_s": [10.0] * n, "converged_round_time_s": [5.0] * n,
            "paths_converged_round": [2.0] * n, "paths_branches": [3.0] * n}
    return pd.DataFrame({**base, **cols})


def test_a_readings_sweep_is_read_as_a_study_with_its_transfer_phase_kept():
    runs = _frame(phase=["both/static", "both/dynamic", "mixed_hcnm/mixed", "utrap_hrlm/utrap"])
    runs.attrs["uri"] = "x"
    out = as_study(runs)
    assert out["phase"].tolist() == ["", "both/dynamic", "", ""]
    assert out.attrs["uri"] == "x" and runs["phase"].iloc[0] == "both/static"  # a copy


def test_convergence_read_another_way_replaces_the_column_and_the_success_it_decides():
    runs = _frame(converged_round=[1.0, 2.0, math.nan], convergence_time_s=[10.0, 20.0, math.nan],
                  converged_round_time_s=[4.0, 6.0, math.nan],
                  paths_converged_round=[math.nan, 3.0, 5.0], paths_branches=[3.0, 0.0, 3.0],
                  success=[1.0, 1.0, 0.0])
    (_, col, rep), = [v for k, v in MEASURE_READINGS.items() if "time" in k]
    t = measured_by(runs, col, rep)
    assert t["convergence_time_s"].tolist()[:2] == [4.0, 6.0] and t["success"].tolist() == [1, 1, 0]
    (_, col, rep), = [v for k, v in MEASURE_READINGS.items() if "paths" in k]
    p = measured_by(runs, col, rep)
    # the run that did not measure its paths is left out; success is "paths reached 0.9"
    assert p["converged_round"].fillna(-1).tolist() == [-1, 5.0]
    assert p["success"].tolist() == [0.0, 1.0]


def test_robust_names_the_readings_that_change_a_verdict():
    H, N, C = stats.HOLDS, stats.DOES_NOT_HOLD, stats.CANNOT_TELL
    grid = pd.DataFrame([
        {"reading": "paper", "id": "a", "claim": "A", "paper": "1", "verdict": H, "runs": 5,
         "measured": "m"},
        {"reading": "x", "id": "a", "claim": "A", "paper": "1", "verdict": N, "runs": 5,
         "measured": "m"},
        {"reading": "y", "id": "a", "claim": "A", "paper": "1", "verdict": C, "runs": 0,
         "measured": "not run"},  # not run: not a change
        {"reading": "paper", "id": "b", "claim": "B", "paper": "2", "verdict": C, "runs": 5,
         "measured": "m"},
        {"reading": "x", "id": "b", "claim": "B", "paper": "2", "verdict": C, "runs": 5,
         "measured": "m"},
    ])
    rb = robust(grid).set_index("id")
    assert rb.loc["a", "turns_on"] == "x" and not rb.loc["a", "robust"]
    assert rb.loc["b", "robust"] and rb.loc["b", "default"] == C
    md = grid_markdown(grid)
    assert md.splitlines()[0] == "| claim | paper | `paper` | `x` | `y` |"
    assert "| A | 1 | m — **holds** | m — **does not hold** | not run — **cannot tell** |" in md


def test_a_flip_survives_tuning_when_the_retuned_reading_gives_it_again():
    from hcnm_lab.report.readings import survives_tuning

    H, N, C = stats.HOLDS, stats.DOES_NOT_HOLD, stats.CANNOT_TELL

    def row(reading, cid, verdict):
        return {"reading": reading, "id": cid, "claim": cid.upper(), "paper": "", "runs": 5,
                "verdict": verdict, "measured": "m"}

    grid = pd.DataFrame([
        row("paper", "a", N), row("x", "a", H), row("x_retuned", "a", H),  # survives
        row("paper", "b", N), row("x", "b", H), row("x_retuned", "b", N),  # undone
        row("paper", "c", H), row("x", "c", N), row("x_retuned", "c", C),  # a third
        row("paper", "d", H), row("x", "d", H), row("x_retuned", "d", N),  # no flip
        row("paper", "e", H), row("y", "e", N),                            # not retuned
    ])
    got = survives_tuning(grid).set_index("id")
    assert list(got.index) == ["a", "b", "c"]
    assert got.loc["a", "survives"] == "yes"
    assert got.loc["b", "survives"] == "no, back to the default's"
    assert got.loc["c", "survives"] == "no" and got.loc["c", "retuned"] == C
    assert (got["reading"] == "x").all() and got.loc["a", "default"] == N


@pytest.mark.slow
def test_a_killed_readings_sweep_resumes_and_its_grid_reads_every_claim(tmp_path, store_at):
    """A reading's sweep (the transfer arm and a comparison, one seed, short rounds), then
    the same command again: every job is skipped, the warm-started phase too, found by
    its state's content (before, a resumed static phase left the dynamic phase no state
    file, and it failed). The grid then measures every claim the two arms hold."""
    uri = store_at(tmp_path / "mlflow.db")
    cmd = [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=readings",
           "experiment.reading=sectors_min", "experiment.arm=both,utrap_hcnm,utrap_hrlm",
           "seed=70000", "max_rounds=2", "sim.round_time_limit_s=40", "eval_rounds=0",
           "resume=true", f"tracking.uri={uri}", "hydra.sweep.dir=sweep",
           "hydra/launcher=basic"]  # the jobs in this process (joblib's: tests/test_sweep.py)
    for _ in range(2):
        p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-3000:]
    assert "all 3 jobs finished (3 skipped by resume)" in p.stderr
    c = MlflowClient(uri)
    exp = c.get_experiment_by_name("readings-sectors_min")
    runs = [r for r in c.search_runs([exp.experiment_id]) if r.data.tags.get("phase")]
    assert sorted(r.data.tags["phase"] for r in runs) == [
        "both/dynamic", "both/static", "utrap_hcnm/utrap", "utrap_hrlm/utrap"]  # once each
    assert {r.data.params["subtasks.sectors"] for r in runs} == {"min"}
    assert {r.data.params["experiment.reading"] for r in runs} == {"sectors_min"}

    from hcnm_lab.report.readings import write_readings

    grid = write_readings(["paper", "sectors_min"], tmp_path / "grid", uri)
    got = grid[grid["reading"] == "sectors_min"].set_index("id")
    assert got.loc["static_rounds", "n"] == 1 and got.loc["dynamic_rounds", "n"] == 1
    assert got.loc["time_hcnm_hrlm", "measured"].startswith("P(HCNM sooner)")
    assert got.loc["success_hcnm_cnm", "measured"].startswith("no runs of")  # no mixed arm
    assert set(grid[grid["reading"] == "paper"]["measured"]) == {"not run"}
    text = (tmp_path / "grid" / "readings.md").read_text()
    assert "| `paper` | `sectors_min` |" in text
    assert (tmp_path / "grid" / "readings.png").stat().st_size > 10_000
    assert json.loads(grid.to_json())  # plain data all through
