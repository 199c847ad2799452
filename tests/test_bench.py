"""The learning benchmark's command line: its JSON lines and its errors."""

import json

import pytest

from hcnm_lab.bench import main

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

KEYS = {"scene", "learner", "runs", "converged_share", "median_converged_round",
        "mean_convergence_time_s"}
SHORT = ["max_rounds=1", "eval_rounds=1", "sim.round_time_limit_s=20"]


def test_learning_prints_one_json_object_per_scene_and_learner(capsys, tmp_path):
    # overrides may stand anywhere: one after --scenes' names, the rest after --
    main(["learning", "--json", "--seeds", "2", "--scenes", "static", "utrap", SHORT[0],
          "--learners", "hcnm", "hrlm", "--jobs", "1", "--runs-csv",
          str(tmp_path / "runs.csv"), "--", *SHORT[1:], "~learner/tuned@learner"])
    captured = capsys.readouterr()
    rows = [json.loads(line) for line in captured.out.splitlines()]
    assert any(line.startswith("learning: 8/8 runs (") for line in captured.err.splitlines())
    # every run in the CSV, and the rows are the means of its runs
    from hcnm_lab.report.aggregate import read_runs_csv

    runs = read_runs_csv(str(tmp_path / "runs.csv"))
    assert len(runs) == 8 and sorted(set(runs["seed"])) == [0, 1]
    for r in rows:
        mine = runs[(runs["scene"] == r["scene"]) & (runs["learner"] == r["learner"])]
        assert r["converged_share"] == round(mine["success"].mean(), 3)
        assert r["eval_spl"] == round(mine["eval_spl"].mean(), 3)
    assert [(r["scene"], r["learner"]) for r in rows] == [
        ("static", "hcnm"), ("static", "hrlm"), ("utrap", "hcnm"), ("utrap", "hrlm")]
    for r in rows:
        assert set(r) >= KEYS
        assert r["runs"] == 2 and 0.0 <= r["converged_share"] <= 1.0
        # one learning round: none of them is late (rounds 4 and later)
        assert r["late_collisions"] == 0 and r["lock_rounds"] == 0
        split = [r[f"eval_outcome_{o}"] for o in ("success", "collision", "timeout")]
        assert sum(split) == pytest.approx(1.0) and 0.0 <= r["eval_spl"] <= 1.0
        assert r["eval_spl"] <= r["eval_success"] + 1e-12  # SPL counts only arrivals


def test_a_rows_field_measures_are_the_means_over_its_runs():
    from hcnm_lab.bench import rows_markdown, summarise

    base = {"converged_round": 2.0, "convergence_time_s": 10.0, "eval_success": 1.0,
            "eval_collisions": 0.0, "eval_path_ratio": 1.1, "collisions": 0, "rounds": 2,
            "late_collisions": 0, "late_rounds": 0, "lock_rounds": 0, "wall_s": 0.1,
            "eval_near_misses_25cm": 0.0, "eval_near_misses_50cm": 4.0,
            "eval_min_clearance_m": 0.3}
    runs = [{**base, "eval_spl": 0.8, "eval_outcome_success": 1.0,
             "eval_outcome_collision": 0.0, "eval_outcome_timeout": 0.0},
            {**base, "eval_spl": 0.0, "eval_outcome_success": 0.0,
             "eval_outcome_collision": 0.0, "eval_outcome_timeout": 1.0},
            {**base, "eval_spl": float("nan"), "eval_outcome_success": 0.0,
             "eval_outcome_collision": 1.0, "eval_outcome_timeout": 0.0}]
    row = summarise(runs)
    assert row["eval_spl"] == 0.4  # NaN (shortest path unknown) left out
    assert (row["eval_outcome_success"], row["eval_outcome_collision"],
            row["eval_outcome_timeout"]) == (0.333, 0.333, 0.333)
    text = rows_markdown([{"scene": "s", "learner": "l", **row}])
    assert "| 0.40 | 33% / 33% / 33% |" in text.splitlines()[2]


def test_late_collisions_count_rounds_four_and_later(cfg_for):
    from hcnm_lab.bench import _one_run
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.runner import play_round

    ov = ["max_rounds=5", "sim.round_time_limit_s=30"]
    got = _one_run(("static", "hcnm", 3, ov))
    _, w = assemble(["env=static", "learner=hcnm", "seed=3", *ov])
    per_round = [play_round(w).records["round/collisions"] for _ in range(5)]
    assert got["late_collisions"] == sum(per_round[3:])
    assert got["lock_rounds"] == sum(c > 100 for c in per_round[3:])


def test_every_override_is_handed_to_the_runs_wherever_it_stands(monkeypatch, capsys):
    """The command line's overrides, wherever they stand among the options (after
    --scenes, after --learners, after --), are all handed to the learning benchmark, in
    order (its runs compose them: test_learning_prints_one_json_object_per_scene_and_learner
    runs one)."""
    import hcnm_lab.bench as bench

    got = {}

    def learning(seeds, scenes, learners, extra, jobs, seed_offset, keep=None):
        got.update(scenes=scenes, learners=learners, extra=extra)
        return []

    monkeypatch.setattr(bench, "learning", learning)
    main(["learning", "--scenes", "static", "max_rounds=2", "~learner/tuned@learner",
          "--learners", "hcnm", "+sim.x=1", "--jobs", "1", "--", "sim.dt=0.1"])
    assert got == {"scenes": ["static"], "learners": ["hcnm"],
                   "extra": ["max_rounds=2", "~learner/tuned@learner", "+sim.x=1",
                             "sim.dt=0.1"]}


@pytest.mark.parametrize(("argv", "says"), [
    # an override after --learners is an override (here a bad one), not a learner
    (["--learners", "hcnm", "learner.t_min=abc"], "bench: env=static learner=hcnm: learner.t_min"),
    (["--learners", "sim.dt=0.1"], "--learners names no learner"),
    (["--learners", "hcmn"], "learner/hcmn"),
    (["--", "learner.t_min=abc"], "learner.t_min"),
])
def test_learning_rejects_bad_input_in_one_line_before_any_run(argv, says):
    with pytest.raises(SystemExit) as e:
        main(["learning", "--seeds", "1", "--scenes", "static", "--jobs", "1", *argv])
    msg = str(e.value)
    assert msg.startswith("bench: ") and says in msg and "\n" not in msg


def test_tracking_cost_times_each_mode_and_leaves_nothing_behind(capsys, tmp_path,
                                                                  monkeypatch):
    monkeypatch.chdir(tmp_path)
    main(["tracking", "--repeats", "1", "--", "max_rounds=2", "sim.round_time_limit_s=20"])
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["mode"] for r in rows] == ["none", "mlflow", "mlflow_inline"]
    assert all(r["runs"] == 1 and r["median_s"] > 0 for r in rows)
    assert rows[0]["overhead"] == 0.0
    assert list(tmp_path.iterdir()) == []  # store and artifacts were in a temporary folder


def test_the_sweep_pair_times_both_sweeps_and_counts_their_stored_runs(capsys):
    """Two learners' one-round runs on two seeds: a tiny sweep, the same machinery as the
    paper's (joblib, two workers, a helper each, the parent run)."""
    main(["sweep", "--pairs", "1", "--", "learner=hcnm", "env=static", "seed=0,1",
          "max_rounds=1"])
    none, mlflow, ratio = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert (none["mode"], mlflow["mode"]) == ("none", "mlflow")
    assert none["rc"] == mlflow["rc"] == 0 and "runs" not in none
    assert mlflow["runs"] == {"FINISHED": 3}  # the two jobs and the parent run
    # every process that lives through the sweep, by its role (an exiting worker, whose
    # command line reads empty, stays a worker)
    assert {"workers", "launcher"} <= set(none["cpu_by_role"])
    assert "helpers" not in none["cpu_by_role"]
    assert {"workers", "launcher", "helpers", "parent_run"} <= set(mlflow["cpu_by_role"])
    for row in (none, mlflow):
        assert row["cpu_s"] == pytest.approx(sum(row["cpu_by_role"].values()), abs=0.05)
    assert ratio == {"pair": 1, "ratio_wall": round(mlflow["wall_s"] / none["wall_s"], 3),
                     "ratio_cpu": round(mlflow["cpu_s"] / none["cpu_s"], 3)}


def test_a_sweep_that_fails_is_not_a_measurement(capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--pairs", "1", "--", "learner=nosuch", "seed=0"])
    assert e.value.code == 1
    out, err = capsys.readouterr()
    rows = [json.loads(line) for line in out.splitlines()]
    assert [r["rc"] for r in rows if "mode" in r] != [0, 0]
    assert "2 of 2 sweeps failed or left runs not FINISHED" in err


def test_speed_rows_time_both_engines_with_their_ratio(capsys):
    main(["--json", "--ticks", "2000", "--scenes", "static", "--learners", "hrlm",
          "--repeats", "1", "--rounds", "1", "--seeds", "1"])
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(r["scenario"], r["engine"]) for r in rows] == [
        ("static", "events"), ("static", "ticks"), ("mixed+hrlm", "events"),
        ("mixed+hrlm", "ticks")]
    for ev, ref in (rows[:2], rows[2:]):
        assert ev["vs_ticks"] == round(ev["ticks_per_s"] / ref["ticks_per_s"], 2)
        assert "vs_ticks" not in ref
    assert rows[0]["ticks"] >= 2000 and "decisions_per_s" in rows[2]


def test_profile_splits_a_decision_into_its_stages(capsys):
    main(["profile", "--json", "--learners", "hcnm", "--rounds", "1", "--engines", "events"])
    (row,) = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    stages = row["stages_us"]
    assert set(stages) == {"sensing", "discretize", "learner act", "engine",
                           "learner learn", "rest"}
    assert row["decisions"] > 0 and all(v >= 0 for k, v in stages.items() if k != "rest")
    # the stages and the rest add up to the whole (each rounded to 0.1 us)
    assert sum(stages.values()) == pytest.approx(row["cpu_us_per_decision"], abs=1.0)


def test_gym_rows_count_played_steps_and_their_simulated_time(capsys):
    main(["gym", "--json", "--seconds", "0.3", "--num-envs", "2", "--modes", "sync"])
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["env"] for r in rows] == ["mixed, 1 env", "mixed, make_vec 2 sync"]
    for r in rows:
        assert r["steps"] > 0
        # a step is one leaf behaviour: at least one 0.1 s tick, at most a round's 300 s
        assert r["steps_per_s"] * 0.1 <= r["sim_s_per_s"] <= r["steps_per_s"] * 300
    assert rows[1]["vs_single"] == round(rows[1]["steps_per_s"] / rows[0]["steps_per_s"], 2)


def test_curves_keep_each_run_on_disk_and_play_only_the_missing(tmp_path, capsys):
    import pandas as pd

    argv = ["curves", "--learners", "hcnm", "hrlm", "--scenes", "static", "--seeds", "2",
            "--rounds", "3", "--window", "2", "--jobs", "1", "--out", str(tmp_path),
            "sim.round_time_limit_s=30"]
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 0
    runs = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert [r.rsplit("__", 1)[0] for r in runs] == [
        f"static__{le}__{sd}" for le in ("hcnm", "hrlm") for sd in (40000, 40001)]
    df = pd.read_csv(tmp_path / "runs" / runs[0])
    assert list(df["round"]) == [1, 2, 3] and (df["sim_time_s"] <= 30).all()
    assert (tmp_path / "curves.png").stat().st_size > 10_000
    first = capsys.readouterr()
    assert "playing 4 on 1 processes" in first.err
    with pytest.raises(SystemExit):
        main(argv)
    again = capsys.readouterr()
    assert "4 of 4 runs on disk; playing 0" in again.err
    assert again.out == first.out  # the same table from the same runs
    # another config (here HRLM's discount) is another run: played anew, not read back
    with pytest.raises(SystemExit):
        main([*argv[:2], "hrlm", *argv[4:], "learner.discount=0.5"])
    assert "0 of 2 runs on disk; playing 2" in capsys.readouterr().err
    assert len(list((tmp_path / "runs").iterdir())) == 6


def test_curve_windows_and_the_papers_budget_are_counted_from_the_rounds():
    import pandas as pd

    from hcnm_lab.report.curves import curve_table, windowed

    rows = [{"scene": "s", "learner": "hcnm", "seed": sd, "round": r,
             "converged": float(r > 10 + sd), "success": float(r > 15),
             "spl": 0.5 if r > 10 else 0.0,
             "collisions": 0.0, "sim_time_s": 360.0, "decisions": 1.0}
            for sd in (0, 1) for r in range(1, 21)]
    df = pd.DataFrame(rows)
    w = windowed(df, "converged", 5)
    assert list(w[w["seed"] == 1]["value"]) == [0.0, 0.0, 0.8, 1.0]
    assert list(w[w["seed"] == 1]["round"]) == [5, 10, 15, 20]
    (t,) = curve_table(df, 5).to_dict("records")
    assert t["converged_rounds_1_10"] == 0.0 and t["converged_last_5"] == 1.0
    assert t["spl_last_5"] == 0.5 and t["success_last_5"] == 1.0
    assert curve_table(df, 10).to_dict("records")[0]["success_last_10"] == 0.5
    # windows' mean over seeds: round 15's is (1.0 + 0.8) / 2 >= 0.5, round 10's is 0
    assert t["first_window_half_converged"] == 15
    assert t["sim_hours_per_run"] == pytest.approx(2.0)


def test_widening_windows_cover_every_round_once_and_end_at_the_papers_budget():
    import pandas as pd

    from hcnm_lab.report.curves import PAPER_ROUNDS, windowed

    df = pd.DataFrame({"scene": "s", "learner": "l", "seed": 0,
                       "round": range(1, 301), "converged": [float(r) for r in range(1, 301)]})
    w = windowed(df, "converged", None)
    ends = list(w["round"])
    assert ends[:3] == [1, 2, 3] and PAPER_ROUNDS in ends and ends[-1] == 300
    assert ends == sorted(set(ends))
    # each window's mean is the mean of its own rounds: (first + last) / 2 here
    starts = [1] + [e + 1 for e in ends[:-1]]
    assert list(w["value"]) == [(a + b) / 2 for a, b in zip(starts, ends, strict=True)]
