"""The learning benchmark's command line: its JSON lines and its errors."""

import json

import pytest

from hcnm_lab.bench import main

KEYS = {"scene", "learner", "runs", "converged_share", "median_converged_round",
        "mean_convergence_time_s"}
SHORT = ["max_rounds=1", "eval_rounds=1", "sim.round_time_limit_s=20"]


def test_learning_prints_one_json_object_per_scene_and_learner(capsys):
    main(["learning", "--json", "--seeds", "2", "--scenes", "static", "utrap",
          "--learners", "hcnm", "hrlm", "--jobs", "1", "--", *SHORT])
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(r["scene"], r["learner"]) for r in rows] == [
        ("static", "hcnm"), ("static", "hrlm"), ("utrap", "hcnm"), ("utrap", "hrlm")]
    for r in rows:
        assert set(r) >= KEYS
        assert r["runs"] == 2 and 0.0 <= r["converged_share"] <= 1.0


@pytest.mark.parametrize(("argv", "says"), [
    # an override swallowed by --learners: named, with where overrides go
    (["--learners", "hcnm", "learner.t_min=0.1"], "config overrides go before"),
    (["--learners", "hcmn"], "learner/hcmn"),
    (["--", "learner.t_min=abc"], "learner.t_min"),
])
def test_learning_rejects_bad_input_in_one_line_before_any_run(argv, says):
    with pytest.raises(SystemExit) as e:
        main(["learning", "--seeds", "1", "--scenes", "static", "--jobs", "1", *argv])
    msg = str(e.value)
    assert msg.startswith("bench: ") and says in msg and "\n" not in msg
