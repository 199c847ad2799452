"""A run's summary (docs/model.md §6), on round records written by hand: the numbers every
verdict of the report rests on (converged round, convergence time, success)."""

from __future__ import annotations

import math

from hcnm_lab.runner import summarize


def rnd(success: int, collisions: int, sim_time_s: float, **more: float) -> dict:
    """A round's records as the runner makes them: converged = reached the goal with no
    collision."""
    return {"round/success": float(success), "round/collisions": float(collisions),
            "round/sim_time_s": sim_time_s, "round/converged": float(success and not collisions),
            **more}


def test_the_first_collision_free_arrival_converges_and_its_time_is_the_running_total():
    rounds = [rnd(0, 7, 300.0), rnd(1, 2, 180.75), rnd(1, 0, 60.125), rnd(1, 0, 50.5)]
    s = summarize(rounds, [])
    assert s["run/converged_round"] == 3.0
    # every round's simulated time up to the end of round 3, not round 3's own 60.125
    assert s["run/convergence_time_s"] == 540.875
    assert s["run/converged_round_time_s"] == 60.125  # the other reading: its own time
    assert s["run/success"] == 1.0
    assert s["run/rounds"] == 4.0
    assert s["run/collisions_round1"] == 7.0


def test_reaching_the_goal_with_collisions_is_not_convergence():
    """round/success alone (the goal reached, with collisions) does not converge a run."""
    s = summarize([rnd(1, 3, 90.0), rnd(1, 1, 80.0)], [])
    assert math.isnan(s["run/converged_round"]) and math.isnan(s["run/convergence_time_s"])
    assert math.isnan(s["run/converged_round_time_s"])
    assert s["run/success"] == 0.0
    assert s["run/rounds"] == 2.0


def test_a_run_converged_in_its_first_round():
    s = summarize([rnd(1, 0, 42.5), rnd(0, 4, 300.0)], [])
    assert (s["run/converged_round"], s["run/convergence_time_s"], s["run/success"]) \
        == (1.0, 42.5, 1.0)


def test_a_run_that_never_converges_and_one_without_rounds():
    s = summarize([rnd(0, 12, 300.0)] * 10, [])
    assert math.isnan(s["run/converged_round"]) and s["run/success"] == 0.0
    assert s["run/rounds"] == 10.0 and s["run/collisions_round1"] == 12.0
    empty = summarize([], [])
    assert empty["run/rounds"] == 0.0 and empty["run/success"] == 0.0
    assert math.isnan(empty["run/collisions_round1"])


def test_evaluation_rounds_are_averaged_under_eval_and_do_not_converge_a_run():
    evals = [rnd(1, 0, 70.0, **{"round/path_ratio": 1.5}),
             rnd(0, 4, 300.0, **{"round/path_ratio": math.nan})]
    s = summarize([rnd(0, 1, 300.0)], evals)
    assert s["run/success"] == 0.0  # a clean evaluation round is not a learning round
    assert s["eval/success"] == 0.5 and s["eval/collisions"] == 2.0
    assert s["eval/sim_time_s"] == 185.0
    assert math.isnan(s["eval/path_ratio"])  # a failed round has no path ratio
    assert "eval/success" not in summarize([rnd(1, 0, 1.0)], [])


def lead(**p: float) -> dict:
    """``round/leading_p/<branch>`` records."""
    return {f"round/leading_p/{b}": v for b, v in p.items()}


def test_the_paths_converge_by_the_round_every_branch_first_reached_the_threshold():
    """Figs. 6 and 9's reading: each branch's first round at 0.9 or more (a later fall
    does not undo it); the run's is the latest of them."""
    rounds = [rnd(0, 3, 300.0, **lead(static=0.5, target=0.95)),
              rnd(0, 1, 200.0, **lead(static=0.9, target=0.2)),  # exactly 0.9 reaches it
              rnd(1, 0, 90.0, **lead(static=0.4, target=0.3, dynamic=0.89)),
              rnd(1, 0, 80.0, **lead(static=0.4, target=0.3, dynamic=0.91))]
    s = summarize(rounds, [])
    assert s["run/paths_converged_round/target"] == 1.0
    assert s["run/paths_converged_round/static"] == 2.0
    assert s["run/paths_converged_round/dynamic"] == 4.0  # a branch first seen in round 3
    assert s["run/paths_converged_round"] == 4.0 and s["run/paths_branches"] == 3.0
    assert s["run/converged_round"] == 3.0  # the two readings need not agree


def test_a_branch_that_never_reaches_the_threshold_leaves_the_paths_unconverged():
    s = summarize([rnd(0, 3, 300.0, **lead(static=0.95, target=0.899999))] * 3, [])
    assert s["run/paths_converged_round/static"] == 1.0
    assert math.isnan(s["run/paths_converged_round/target"])
    assert math.isnan(s["run/paths_converged_round"])
    # rounds stored before the record existed: no branch, nothing converged
    old = summarize([rnd(1, 0, 50.0)], [])
    assert math.isnan(old["run/paths_converged_round"]) and old["run/paths_branches"] == 0
    assert [k for k in old if k.startswith("run/paths_converged_round/")] == []


def test_a_rounds_field_measures_follow_from_its_trajectory():
    # a played round: SPL from its path ratio, one outcome, time to goal, and near-miss
    # counts that are the ticks whose clearance (the engine's, exact below 0.5 m) is
    # below each threshold
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.core.metrics import NEAR_MISS_M, near_miss_key, outcome_records, spl
    from hcnm_lab.runner import play_round

    _, w = assemble(["env=mixed", "seed=3", "tracking=none"])
    seen = set()
    for _ in range(4):
        rec = play_round(w).records
        reached = rec["round/success"] == 1.0
        assert rec["round/spl"] == spl(reached, rec["round/path_ratio"])
        assert {k: rec[k] for k in outcome_records(reached, 0)} == outcome_records(
            reached, rec["round/collisions"])
        assert (rec["round/time_to_goal_s"] == rec["round/sim_time_s"]) if reached \
            else math.isnan(rec["round/time_to_goal_s"])
        clear = w.engine.clearances(0.5)
        for d in NEAR_MISS_M:
            assert rec[near_miss_key(d)] == float((clear < d).sum())
        assert rec["round/near_misses_25cm"] <= rec["round/near_misses_50cm"]
        assert rec["round/min_clearance_m"] == w.engine.min_clearance()
        seen.add(reached)
    assert True in seen  # at least one round reached the goal (SPL above 0 checked)


def test_without_a_recorded_trajectory_clearance_and_near_misses_are_not_measured():
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.core.metrics import NEAR_MISS_M, near_miss_key
    from hcnm_lab.runner import play_round

    _, w = assemble(["env=mixed", "seed=3", "tracking=none"], record=False)
    rec = play_round(w).records
    assert math.isnan(rec["round/min_clearance_m"])
    assert all(math.isnan(rec[near_miss_key(d)]) for d in NEAR_MISS_M)
