"""Report tables from a small in-memory table of runs (no store): the controlled transfer
comparison and the held-out scenes."""

import math

import pandas as pd
import pytest

from hcnm_lab.report.markdown import heldout_markdown
from hcnm_lab.report.tables import summarize, transfer_comparison


def runs(rows):
    base = {"learner": "hcnm", "success": 1.0, "max_rounds": 10.0,
            "round_time_limit_s": 300.0, "convergence_time_s": math.nan,
            "collisions_round1": 0.0, "eval_success": 1.0, "eval_path_ratio": 1.1,
            "eval_collisions": 0.0, "init_from": None, "experiment_preset": "transfer",
            "cooling": 0.95, "robot": "disk"}
    out = []
    for r in rows:
        d = {**base, **r}
        d["success"] = 0.0 if math.isnan(d["converged_round"]) else 1.0
        out.append(d)
    return pd.DataFrame(out)


def test_transfer_arms_are_compared_seed_by_seed_with_the_control():
    rows = []
    for seed in range(4):
        rows.append({"scene": "dynamic", "phase": "scratch/dynamic", "seed": seed,
                     "converged_round": 5.0, "convergence_time_s": 1000.0})
        rows.append({"scene": "dynamic", "phase": "both/dynamic", "seed": seed,
                     "converged_round": 2.0, "convergence_time_s": 400.0})
        rows.append({"scene": "static", "phase": "both/static", "seed": seed,
                     "converged_round": 3.0, "convergence_time_s": 600.0})
    # one P-only run never converges: it counts max_rounds + 1 rounds and the whole phase
    for seed in range(4):
        rows.append({"scene": "dynamic", "phase": "P/dynamic", "seed": seed,
                     "converged_round": math.nan if seed == 0 else 5.0,
                     "convergence_time_s": math.nan if seed == 0 else 1000.0})
    t = transfer_comparison(runs(rows)).set_index("arm")
    assert list(t.index) == ["scratch", "both", "P"]
    assert t.loc["both", "d_rounds"].est == pytest.approx(-3.0)
    assert t.loc["both", "d_time_s"].est == pytest.approx(-600.0)
    assert t.loc["both", "paired_seeds"] == 4
    assert t.loc["P", "d_rounds"].est == pytest.approx((11 - 5) / 4)
    assert t.loc["P", "d_time_s"].est == pytest.approx((3000 - 1000) / 4)
    assert t.loc["P", "converged"].est == pytest.approx(0.75)
    assert t.loc["scratch", "median_round"] == 5.0


def test_no_control_arm_no_transfer_table():
    rows = [{"scene": "dynamic", "phase": "dynamic", "seed": 0, "converged_round": 2.0}]
    assert transfer_comparison(runs(rows)).empty


def test_held_out_scenes_are_averaged_beside_the_paper_scenes():
    rows = []
    for seed in range(4):
        rows.append({"scene": "static", "phase": "", "seed": seed, "converged_round": 3.0})
        rows.append({"scene": "heldout_a", "phase": "", "seed": seed,
                     "converged_round": 3.0 if seed else math.nan})
        rows.append({"scene": "heldout_b", "phase": "", "seed": seed,
                     "converged_round": 3.0 if seed > 1 else math.nan})
    md = heldout_markdown(summarize(runs(rows)))
    assert "| HCNM | 100.0% (1 scenes) | 62.5% (2 scenes) | -37.5 points | heldout_b 50% |" in md
    assert heldout_markdown(summarize(runs(rows[:1]))) == ""


def test_the_held_out_preset_sweeps_every_held_out_scene():
    from pathlib import Path

    from omegaconf import OmegaConf

    from hcnm_lab.engine.scenarios import HELDOUT_SCENES

    preset = Path(__file__).parent.parent / "conf" / "experiment" / "heldout.yaml"
    params = OmegaConf.load(preset).hydra.sweeper.params
    assert tuple(params.env.split(",")) == HELDOUT_SCENES
    assert params.learner == "hcnm,cnm,hrlm"


def test_a_learners_own_sensing_thresholds_are_shared_within_that_learner_only():
    """Each learner runs its own sensing thresholds (conf/subtasks/tuned): learners that
    differ there are not a provenance problem, but two scenes of one learner are; a
    setting every learner shares still warns when learners differ in it."""
    from report_runs import table_of_runs

    from hcnm_lab.report.runs import consistent

    runs = table_of_runs(seeds=2)
    own = {"hcnm": "0.61", "cnm": "0.5", "hrlm": "0.69"}
    runs["config"] = [{**c, "subtasks.d_near_static": own[le], "subtasks.d_m": "0.9"}
                      for c, le in zip(runs["config"], runs["learner"], strict=True)]
    assert not [m for m in consistent(runs).attrs["problems"] if "subtasks." in m]
    odd = (runs["learner"] == "hrlm") & (runs["scene"] == "utrap")
    runs.loc[odd, "config"] = [{**c, "subtasks.d_near_static": "0.9"}
                               for c in runs.loc[odd, "config"]]
    runs.loc[runs["learner"] == "cnm", "config"] = [
        {**c, "subtasks.d_m": "1.0"} for c in runs.loc[runs["learner"] == "cnm", "config"]]
    problems = consistent(runs).attrs["problems"]
    static = [m for m in problems if "subtasks.d_near_static" in m]
    assert len(static) == 1 and "(learner hrlm)" in static[0] and "utrap/hrlm" in static[0]
    assert any("shared setting subtasks.d_m:" in m for m in problems)
    # the orientation's error weights are each learner's own too (search=orientation);
    # its gain is not
    runs = table_of_runs(seeds=2)
    w = {"hcnm": "1.0", "cnm": "0.3", "hrlm": "0.45"}
    runs["config"] = [{**c, "orientation.w_obs": w[le], "orientation.gamma": "0.5"}
                      for c, le in zip(runs["config"], runs["learner"], strict=True)]
    assert not [m for m in consistent(runs).attrs["problems"] if "orientation." in m]
    runs.loc[runs["learner"] == "cnm", "config"] = [
        {**c, "orientation.gamma": "0.7"} for c in runs.loc[runs["learner"] == "cnm", "config"]]
    assert any("shared setting orientation.gamma:" in m
               for m in consistent(runs).attrs["problems"])
