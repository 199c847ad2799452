"""Navigation error (Fig. 18) and the figure over the +experiment=fish jobs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hcnm_lab_fish.navigation import figure, main, navigation_error, run_job, summarize

L_PATH = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]])


def rows(xy):
    xy = np.asarray(xy, dtype=float)
    return np.column_stack([np.arange(len(xy)), xy, np.zeros((len(xy), 3))])


def test_navigation_error_is_the_symmetric_mean_deviation():
    on = rows([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 0.5], [2.0, 1.0]])
    assert navigation_error(on, L_PATH) == pytest.approx(0.0, abs=1e-12)
    # Parallel to the first leg 0.2 m off, then along the second leg 0.2 m off:
    # every track point is 0.2 m from the path and vice versa except near the corner.
    off = rows([[0.0, 0.2], [1.8, 0.2], [1.8, 1.0]])
    assert navigation_error(off, L_PATH) == pytest.approx(0.2, abs=0.02)
    # Sitting at the start: no distance from the path, but all of it unswum.
    still = rows([[0.0, 0.0]] * 50)
    mean_dist_from_start = np.mean([min(x, 2.0) if x <= 2 else math.hypot(2.0, x - 2.0)
                                    for x in np.linspace(0.0, 3.0, 301)])
    assert navigation_error(still, L_PATH) == pytest.approx(0.5 * mean_dist_from_start,
                                                            rel=1e-3)
    with pytest.raises(ValueError, match="no rows"):
        navigation_error(np.zeros((0, 6)), L_PATH)
    with pytest.raises(ValueError, match="two waypoints"):
        navigation_error(on, L_PATH[:1])


def test_a_job_reports_one_error_per_round_from_its_own_trajectory():
    out = run_job(["+experiment=fish", "robot=fish", "seed=0", "max_rounds=2",
                   "eval_rounds=1", "sim.round_time_limit_s=20"])
    assert out["evaluation"] == [False, False, True]
    assert len(out["nav_error_m"]) == 3
    assert all(0.0 < e < 1.0 for e in out["nav_error_m"])  # it swims, in a 3 m x 2 m pond
    # the track says whether a round reached the goal, as the round's records do
    assert out["reached"] == [bool(x) for x in out["success"]]
    # through the gap between left_rock and goal_screen, widened to 0.37 m (issue 14)
    assert out["ideal_length_m"] == pytest.approx(2.61, abs=0.05)


def fake(seed_errors, reached=True):
    return [{"nav_error_m": list(e) + [0.0], "evaluation": [False] * len(e) + [True],
             "reached": [True] * len(e) + [reached], "converged_round": c}
            for e, c in seed_errors]


def test_figure_plots_the_median_per_round(tmp_path):
    res = {"disk": fake([([0.3, 0.2, 0.1], 2.0), ([0.5, 0.4, 0.1], math.nan),
                         ([0.1, 0.1, 0.1], 1.0)]),
           "fish": fake([([0.6, 0.5, 0.4], math.nan)] * 3)}
    fig = figure(res, tmp_path / "fig18.png")
    assert (tmp_path / "fig18.png").stat().st_size > 1000
    lines = fig.axes[0].get_lines()
    np.testing.assert_allclose(lines[0].get_ydata(), [0.3, 0.2, 0.1])
    np.testing.assert_allclose(lines[1].get_ydata(), [0.6, 0.5, 0.4])
    s = summarize(res)
    assert s["disk"]["converged_share"] == pytest.approx(2 / 3)
    assert s["fish"]["nav_error_round1_m"] == pytest.approx(0.6)
    assert s["disk"]["nav_error_eval_m"] == 0.0
    assert s["disk"]["eval_reached_runs"] == 3
    stuck = summarize({"fish": fake([([0.6, 0.5], math.nan)] * 2, reached=False)})["fish"]
    assert stuck["eval_reached_runs"] == 0 and math.isnan(stuck["nav_error_eval_reached_m"])


def test_a_track_reaches_the_goal_when_it_ends_within_the_tolerance():
    from hcnm_lab.config.assemble import assemble

    from hcnm_lab_fish.navigation import reached_goal

    _, world = assemble(["+experiment=fish", "robot=disk", "hydra.mode=RUN"])
    gx, gy = world.engine.scene.goal
    tol = world.engine.scene.goal_tolerance
    assert reached_goal(rows([[2.6, 0.4], [gx + 0.99 * tol, gy]]), world)
    assert not reached_goal(rows([[gx, gy], [gx + 1.01 * tol, gy]]), world)  # passed by
    assert not reached_goal(np.zeros((0, 6)), world)


def test_cli_writes_the_figure_and_the_numbers(tmp_path, capsys):
    main(["--seeds", "1", "--out", str(tmp_path / "f.png"), "--json", str(tmp_path / "f.json"),
          "max_rounds=1", "eval_rounds=0", "sim.round_time_limit_s=10"])
    data = json.loads((tmp_path / "f.json").read_text())
    assert set(data["summary"]) == {"disk", "fish"}
    assert data["runs"]["fish"][0]["overrides"][:3] == ["+experiment=fish", "robot=fish", "seed=0"]
    assert (tmp_path / "f.png").exists()
    assert "figure:" in capsys.readouterr().out


def test_the_command_runs_the_seeds_it_is_given(tmp_path, capsys):
    """``--seeds 1 --seed-offset 30000``: one fresh seed per robot, each with its rounds'
    errors, the figure and the summary."""
    main(["--seeds", "1", "--seed-offset", "30000", "--out", str(tmp_path / "f.png"),
          "--json", str(tmp_path / "f.json"), "max_rounds=2", "eval_rounds=1"])
    data = json.loads((tmp_path / "f.json").read_text())
    for robot in ("disk", "fish"):
        (job,) = data["runs"][robot]
        assert job["overrides"][:3] == ["+experiment=fish", f"robot={robot}", "seed=30000"]
        assert len(job["nav_error_m"]) == 3
    assert (tmp_path / "f.png").is_file() and '"disk"' in capsys.readouterr().out
