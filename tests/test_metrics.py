"""Metric names (hcnm_lab/metrics.py): evaluation records, the summary's stored names
and back, and what the report reads."""

import math

from hcnm_lab import metrics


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
