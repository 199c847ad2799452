"""Metric names (hcnm_lab/core/metrics.py): evaluation records, the summary's stored names
and back, and what the report reads."""

import math

import pytest

from hcnm_lab.core import metrics


def test_evaluation_rounds_are_named_eval():
    rec = {"round/success": 1.0, "learner/temperature": 0.5}
    assert metrics.evaluation_records(rec) == {"eval/success": 1.0, "eval/temperature": 0.5}
    means = metrics.evaluation_means([{"round/success": 1.0}, {"round/success": 0.0}])
    assert means == {"eval/success": 0.5}
    assert metrics.evaluation_means([]) == {}


def test_the_stored_summary_reads_back_under_the_fresh_keys():
    summary = {"run/success": 1.0, "run/converged_round": math.nan, "eval/success": 1.0,
               "eval/collisions": 2.0, "note": "text", "flag": True}
    stored = metrics.stored_summary(summary)
    assert set(stored) == {"run/success", "run/converged_round", "eval_mean/success",
                           "eval_mean/collisions"}  # numbers only
    back = metrics.summary_from_stored({**stored, "round/success": 0.0, "paths/s/a1": 0.2})
    assert set(back) == {"run/success", "run/converged_round", "eval/success",
                         "eval/collisions"}
    assert back["eval/collisions"] == 2.0 and math.isnan(back["run/converged_round"])
    assert math.isnan(metrics.summary_from_stored({})["run/success"])


def test_every_report_column_is_read_from_the_stored_summary_first():
    for col, key in metrics.REPORT_COLUMNS.items():
        keys = metrics.report_keys(col)
        assert keys[0] == metrics.stored_key(key)
        assert keys == ((key,) if key.startswith("run/") else (keys[0], key)), col


def test_only_the_first_part_of_a_name_is_renamed():
    """``round/x/y`` keeps ``x/y`` whole (a behaviour path's name has slashes of its own)."""
    assert metrics.eval_key("round/paths/s1/a1") == "eval/paths/s1/a1"
    assert metrics.evaluation_records({"learner/a/b": 2.0}) == {"eval/a/b": 2.0}
    assert metrics.stored_key("eval/paths/s1/a1") == "eval_mean/paths/s1/a1"
    assert metrics.stored_key("run/a/b") == "run/a/b"
    assert metrics.stored_key("success") == "eval_mean/success"  # no prefix to drop
    back = metrics.summary_from_stored({"eval_mean/a/b": 1.0, "run/x/y": 2.0})
    assert back == {"eval/a/b": 1.0, "run/x/y": 2.0, "run/success": back["run/success"]}


def test_evaluation_means_of_one_round_and_of_every_round():
    assert metrics.evaluation_means([{"round/success": 1.0, "round/path_ratio": 1.25}]) \
        == {"eval/success": 1.0, "eval/path_ratio": 1.25}
    three = [{"round/collisions": c} for c in (0.0, 2.0, 7.0)]
    assert metrics.evaluation_means(three) == {"eval/collisions": 3.0}  # (0 + 2 + 7) / 3


def test_spl_is_success_over_the_longer_of_the_driven_and_the_shortest_path():
    # Anderson et al. 2018: S * l / max(p, l), with path_ratio = p / l
    assert metrics.spl(True, 1.25) == 0.8
    assert metrics.spl(True, 1.0) == 1.0
    assert metrics.spl(True, 0.9) == 1.0  # shorter than the planner's path: capped at 1
    assert metrics.spl(False, math.nan) == 0.0 and metrics.spl(False, 2.0) == 0.0
    assert math.isnan(metrics.spl(True, math.nan))  # reached, shortest path not known


def test_a_round_has_exactly_one_outcome_and_a_touch_is_a_collision_even_at_the_goal():
    def got(reached, collisions):
        rec = metrics.outcome_records(reached, collisions)
        assert sorted(rec) == sorted(metrics.outcome_key(o) for o in metrics.OUTCOMES)
        assert sum(rec.values()) == 1.0
        return next(k for k, v in rec.items() if v == 1.0).rsplit("/", 1)[1]

    assert got(True, 0) == "success"
    assert got(True, 3) == "collision"  # the project's success, the peers' collision
    assert got(False, 1) == "collision"
    assert got(False, 0) == "timeout"
    assert metrics.near_miss_key(0.25) == "round/near_misses_25cm"
    assert [metrics.near_miss_key(d) for d in metrics.NEAR_MISS_M] == [
        "round/near_misses_25cm", "round/near_misses_50cm"]
    with pytest.raises(ValueError, match="known: success, collision, timeout"):
        metrics.outcome_key("crash")
