"""Report tables from a small in-memory table of runs (no store): the controlled transfer
comparison and the held-out scenes."""

import math

import pandas as pd
import pytest

from hcnm_lab.report.markdown import convergence_markdown, heldout_markdown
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
        r0 = d["converged_round"]
        d["success"] = 0.0 if r0 is None or math.isnan(float(r0)) else 1.0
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


def wilson_by_hand(k: int, n: int) -> tuple[float, float]:
    """The Wilson score interval's closed form (z = 1.96)."""
    z = 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def test_a_summary_row_by_hand():
    """Rounds 2, 3, never, 5 and times 20, 30, -, 50 s: 3 of 4 converged; the rounds'
    quartiles over 2, 3, 5, never (linear): median 4, q25 2.75, q75 between 5 and never,
    so never; three converged times resample to [20, 30] exactly (1/27 > 2.5% each)."""
    rows = [{"scene": "static", "phase": "", "seed": s, "converged_round": r,
             "convergence_time_s": t, "eval_path_ratio": p, "collisions_round1": c,
             "eval_success": e, "eval_collisions": ec}
            for s, (r, t, p, c, e, ec) in enumerate([
                (2.0, 20.0, 1.1, 0.0, 1.0, 0.0), (3.0, 30.0, 1.3, 2.0, 1.0, 0.0),
                (math.nan, math.nan, math.nan, 4.0, 0.0, 3.0),
                (5.0, 50.0, 1.2, 6.0, 1.0, 1.0)])]
    s = summarize(runs(rows))
    assert "phase" not in s.columns  # no run has a phase
    r = s.iloc[0]
    lo, hi = wilson_by_hand(3, 4)
    assert (r["scene"], r["learner"], r["runs"], r["successes"]) == ("static", "hcnm", 4, 3)
    assert r["success_rate"] == 0.75
    assert r["success_lo"] == pytest.approx(lo) and r["success_hi"] == pytest.approx(hi)
    assert (r["converged_round_median"], r["converged_round_q25"]) == (4.0, 2.75)
    assert math.isinf(r["converged_round_q75"])
    assert r["converged_n"] == 3
    assert r["convergence_time_mean"] == pytest.approx(100 / 3)
    assert (r["convergence_time_lo"], r["convergence_time_hi"]) == (20.0, 50.0)
    assert r["eval_path_ratio_mean"] == pytest.approx(1.2) and r["eval_path_ratio_n"] == 3
    assert (r["eval_path_ratio_lo"], r["eval_path_ratio_hi"]) == (1.1, 1.3)
    assert r["eval_success_rate"] == 0.75 and r["eval_collisions_median"] == 0.5
    assert r["collisions_round1_mean"] == 3.0
    assert 0.0 <= r["collisions_round1_lo"] < 3.0 < r["collisions_round1_hi"] <= 6.0
    assert r["max_rounds"] == 10
    rows[0]["max_rounds"] = 4.0
    assert summarize(runs(rows)).iloc[0]["max_rounds"] == "4/10"
    none = [{**x, "eval_success": math.nan, "eval_collisions": math.nan} for x in rows]
    r = summarize(runs(none)).iloc[0]
    assert math.isnan(r["eval_success_rate"]) and math.isnan(r["eval_collisions_median"])


def test_summary_rows_per_phase_plain_runs_first():
    """Each phase has its own row, the runs without a phase first; a group missing in
    one phase does not hide the next."""
    rows = [{"scene": "static", "phase": ph, "seed": s, "converged_round": rnd,
             "learner": le}
            for le, ph, rnd in [("hcnm", "b/static", 4.0), ("hcnm", "", 2.0),
                                ("cnm", "b/static", 6.0)]
            for s in range(2)]
    s = summarize(runs(rows))
    assert list(zip(s["learner"], s["phase"], s["converged_round_median"], s["runs"],
                    strict=True)) == [("hcnm", "", 2.0, 2), ("hcnm", "b/static", 4.0, 2),
                                      ("cnm", "b/static", 6.0, 2)]


def test_transfer_defaults_missing_limits_and_orders_every_arm():
    """A run that logged no max_rounds or round limit counts 10 rounds of 300 s: never
    converged is 11 rounds and 3000 s. Arms come control, transfer, P, V, keep_T, then
    any other in the order the runs first show it; the arm is the phase's part before its
    first slash."""
    rows = []
    for seed in range(2):
        rows.append({"scene": "dynamic", "phase": "scratch/dynamic", "seed": seed,
                     "converged_round": math.nan, "max_rounds": math.nan,
                     "round_time_limit_s": math.nan})
        for arm, rnd, t in [("zeta", 3.0, 300.0), ("alpha", 6.0, 600.0),
                            ("a/b", 8.0, 800.0), ("keep_T", 4.0, 400.0), ("V", 5.0, 500.0),
                            ("P", 7.0, 700.0), ("both", 2.0, 200.0)]:
            rows.append({"scene": "dynamic", "phase": f"{arm}/dynamic", "seed": seed,
                         "converged_round": rnd, "convergence_time_s": t})
    t = transfer_comparison(runs(rows))
    # the other arms in the order the runs first show them (a stable sort: it was a
    # quicksort, which left tied arms in any order)
    assert list(t["arm"]) == ["scratch", "both", "P", "V", "keep_T", "zeta", "alpha", "a"]
    assert list(t.index) == list(range(8))
    assert list(t.columns) == ["arm", "runs", "converged", "median_round", "mean_time_s",
                               "paired_seeds", "d_rounds", "d_time_s"]
    both = t.set_index("arm").loc["both"]
    assert both["d_rounds"].est == 2.0 - 11.0 and both["d_time_s"].est == 200.0 - 3000.0
    assert both["mean_time_s"].est == 200.0 and both["median_round"] == 2.0
    assert both["runs"] == 2 and both["converged"].est == 1.0
    ctl = t.set_index("arm").loc["scratch"]
    assert math.isnan(ctl["median_round"]) and not ctl["mean_time_s"].defined
    assert ctl["converged"].est == 0.0


def test_transfer_reads_columns_stored_as_objects():
    """Columns read as Python objects (None for missing, numbers as text) are read as
    numbers: the same paired differences as float columns give."""
    rows = []
    for seed in range(2):
        rows.append({"scene": "dynamic", "phase": "scratch/dynamic", "seed": seed,
                     "converged_round": None, "convergence_time_s": None,
                     "max_rounds": "4", "round_time_limit_s": "100"})
        rows.append({"scene": "dynamic", "phase": "both/dynamic", "seed": seed,
                     "converged_round": 2.0, "convergence_time_s": 150.0,
                     "max_rounds": "4", "round_time_limit_s": "100"})
    df = runs(rows)
    for col in ("converged_round", "convergence_time_s", "max_rounds", "round_time_limit_s"):
        df[col] = df[col].astype(object)
    both = transfer_comparison(df).set_index("arm").loc["both"]
    assert both["d_rounds"].est == 2.0 - 5.0  # never: 4 + 1 rounds
    assert both["d_time_s"].est == 150.0 - 400.0  # never: 4 x 100 s


def test_a_plugins_learner_is_shown_by_the_label_it_registered():
    from hcnm_lab.core.registry import LEARNERS
    from hcnm_lab.report import tables

    LEARNERS.register("zz_labelled", object, label="ZZ Labelled")
    LEARNERS.register("zz_plain", object)
    try:
        assert tables.label("zz_labelled") == "ZZ Labelled"
        assert tables.label("zz_plain") == "zz_plain"  # no label: its name
    finally:
        LEARNERS.unregister("zz_labelled")
        LEARNERS.unregister("zz_plain")


def test_names_orders_and_colours():
    from hcnm_lab.report import tables

    assert tables.LEARNERS == ("hcnm", "cnm", "hrlm")
    assert tables.SCENES == ("static", "dynamic", "mixed", "utrap")
    assert tables.LABELS == {"hcnm": "HCNM", "cnm": "single CNM", "hrlm": "HRLM"}
    assert tables.COLORS == {"hcnm": "tab:blue", "cnm": "tab:orange", "hrlm": "tab:green"}
    assert tables.label("cnm") == "single CNM" and tables.label("zz_unknown") == "zz_unknown"
    assert tables.order(["b", "x", "a", "x", "hrlm", "hcnm"], tables.LEARNERS) \
        == ["hcnm", "hrlm", "a", "b", "x"]
    df = pd.DataFrame({"scene": ["utrap", "heldout_b", "static", "heldout_a", "utrap"],
                       "learner": ["hrlm", "zeta", "cnm", "hcnm", "alpha"]})
    assert tables.scenes_of(df) == ["static", "utrap", "heldout_a", "heldout_b"]
    assert tables.learners_of(df) == ["hcnm", "cnm", "hrlm", "alpha", "zeta"]
    assert (tables.HELDOUT_PREFIX, tables.TRANSFER_ARM, tables.CONTROL_ARM) \
        == ("heldout_", "both", "scratch")


def test_rounds_times_groups_and_max_rounds():
    from hcnm_lab.report import tables

    g = pd.DataFrame({"converged_round": [2.0, math.nan], "convergence_time_s": [30.0, math.nan],
                      "max_rounds": [math.nan, 8.0], "phase": ["", "x"],
                      "scene": ["static", "static"], "learner": ["hcnm", "hcnm"]})
    assert list(tables.converged_rounds(g)) == [2.0, math.inf]
    assert list(tables.convergence_times(g)) == [30.0]
    assert list(tables.convergence_times(g, True)) == [30.0, math.inf]
    objects = g.astype({"converged_round": object, "convergence_time_s": object})
    objects.loc[1, ["converged_round", "convergence_time_s"]] = None  # read as objects
    assert list(tables.converged_rounds(objects)) == [2.0, math.inf]
    assert list(tables.convergence_times(objects)) == [30.0]
    assert list(tables.convergence_times(objects, True)) == [30.0, math.inf]
    assert tables.max_rounds_of(g) == 8 and isinstance(tables.max_rounds_of(g), int)
    assert tables.max_rounds_of(g.assign(max_rounds=math.nan)) is None
    assert list(tables.study(g).index) == [0]
    assert list(tables.study(g[g["phase"] == "x"]).index) == [1]  # every run has a phase
    assert list(tables.group(g, "static", "hcnm").index) == [0, 1]
    assert list(tables.group(g, "static", "hcnm", "x").index) == [1]
    assert tables.group(g, "static", "cnm").empty and tables.group(g, "mixed", "hcnm").empty


def test_compare_and_comparisons_by_hand():
    """HCNM 2 of 2 converged (rounds 1, 2; 10, 20 s) against HRLM 1 of 2 (round 3, 40 s;
    never): success +50 points (Newcombe from Wilson 2/2, 1/2); fewer rounds: (1<3) 1,
    (1<never) 1, (2<3) 1, (2<never) 1 -> 1; time difference 15 - 40 = -25; reduction
    1 - 15/40 = 0.625 (one HRLM time: no interval)."""
    from hcnm_lab.report import tables

    rows = [{"scene": "utrap", "learner": le, "phase": "", "seed": s, "converged_round": r,
             "convergence_time_s": t}
            for le, s, r, t in [("hcnm", 0, 1.0, 10.0), ("hcnm", 1, 2.0, 20.0),
                                ("hrlm", 0, 3.0, 40.0), ("hrlm", 1, math.nan, math.nan),
                                ("cnm", 0, 1.0, 5.0), ("cnm", 1, 1.0, 5.0)]]
    # mixed: HCNM and CNM both converge every time in 7 s: every pair ties, P(sooner)
    # is 1/2 in every resample, [0.5, 0.5] is not above one half
    rows += [{"scene": "mixed", "learner": le, "phase": "", "seed": s,
              "converged_round": 1.0, "convergence_time_s": 7.0}
             for le in ("hcnm", "cnm") for s in range(2)]
    # static: no HCNM run, so no row, and the scenes after it still have theirs
    rows += [{"scene": "static", "learner": "cnm", "phase": "", "seed": 0,
              "converged_round": 1.0, "convergence_time_s": 7.0}]
    df = runs(rows)
    u = df[df["scene"] == "utrap"]
    c = tables.compare(u[u["learner"] == "hcnm"], u[u["learner"] == "hrlm"])
    assert list(c) == ["success_diff", "p_fewer_rounds", "p_sooner", "time_diff",
                       "time_reduction"]
    # Newcombe's method 10 by hand from the Wilson bounds of 2/2 and 1/2
    (l1, u1), (l2, u2) = wilson_by_hand(2, 2), wilson_by_hand(1, 2)
    sd = c["success_diff"]
    assert (sd.est, sd.n) == (0.5, 2)
    assert sd.lo == pytest.approx(0.5 - math.sqrt((1 - l1) ** 2 + (u2 - 0.5) ** 2))
    assert sd.hi == pytest.approx(0.5 + math.sqrt((u1 - 1) ** 2 + (0.5 - l2) ** 2))
    assert (c["p_fewer_rounds"].est, c["p_sooner"].est) == (1.0, 1.0)
    assert c["time_diff"].est == -25.0 and c["time_reduction"].est == 0.625
    assert c["time_diff"].n == 1 and not c["time_reduction"].defined
    # never converged counts as last on the first side too: HRLM 40 s and never against
    # 50 and 60 s: (40<50) 1, (40<60) 1, never 0, 0 -> 1/2 (dropping never would give 1)
    h = u[u["learner"] == "hrlm"]
    late = u[u["learner"] == "hcnm"].assign(convergence_time_s=[50.0, 60.0])
    assert tables.compare(h, late)["p_sooner"].est == 0.5
    comp = tables.comparisons(df)
    assert list(zip(comp["scene"], comp["versus"], comp["runs"], comp["runs_versus"],
                    strict=True)) == [("mixed", "cnm", 2, 2), ("utrap", "cnm", 2, 2),
                                      ("utrap", "hrlm", 2, 2)]
    assert set(comp["learner"]) == {"hcnm"}
    tie = comp.iloc[0]
    assert (tie["p_sooner"], tie["p_sooner_lo"], tie["p_sooner_hi"]) == (0.5, 0.5, 0.5)
    assert tie["converges_sooner"] == "does not hold" and tie["success_diff"] == 0.0
    comp = comp[comp["scene"] == "utrap"]
    r = comp.set_index("versus").loc["hrlm"]
    assert (r["success_diff"], r["time_diff"], r["p_sooner_lo"], r["p_sooner_hi"]) \
        == (0.5, -25.0, 1.0, 1.0)
    assert r["converges_sooner"] == "holds"  # [1, 1] above one half
    assert r["more_successful"] == "cannot tell"  # Newcombe's interval reaches below 0
    # CNM converged every time in 5 s: HCNM is never sooner, [0, 0] is not above 1/2
    assert comp.set_index("versus").loc["cnm", "converges_sooner"] == "does not hold"
    # another base; a scene without the base learner has no row
    other = tables.comparisons(df, base="cnm")
    assert list(zip(other["scene"], other["versus"], strict=True)) \
        == [("mixed", "hcnm"), ("utrap", "hcnm"), ("utrap", "hrlm")]
    assert set(other["learner"]) == {"cnm"}
    assert tables.comparisons(df[df["learner"] != "hcnm"]).empty
    # runs with a phase are the transfer experiment's, not the comparison's
    extra = runs(rows + [{**rows[0], "phase": "both/static", "seed": 5}])
    assert list(tables.comparisons(extra)["runs"]) == [2, 2, 2]


def test_transfer_runs_prefers_the_transfer_arm_then_a_warm_start_then_scratch():
    from hcnm_lab.report.tables import transfer_runs

    transfer = ("transfer runs: trained in the static scene, then the dynamic obstacle "
                "added (rounds counted from the start of that phase)")
    scratch = ("dynamic scene from scratch (no transfer runs here: the paper first trains "
               "in the static scene)")
    rows = [{"scene": sc, "learner": le, "phase": ph, "seed": 0, "converged_round": 1.0,
             "init_from": init}
            for sc, le, ph, init in [
                ("dynamic", "hcnm", "both/dynamic", "<f>"),     # 0: the transfer arm
                ("dynamic", "hcnm", "scratch/dynamic", None),   # 1: its control
                ("dynamic", "hcnm", "dynamic", "<f>"),          # 2: a phase of no arm
                ("dynamic", "hcnm", "", "<f>"),                 # 3: warm-started plain run
                ("dynamic", "hcnm", "", None),                  # 4: from scratch
                ("dynamic", "cnm", "both/dynamic", "<f>"),      # 5: another learner
                ("static", "hcnm", "both/static", None)]]       # 6: another scene
    df = runs(rows)
    g, how = transfer_runs(df)
    assert list(g.index) == [0] and how == transfer
    g, how = transfer_runs(df.drop(index=[0]))
    assert list(g.index) == [2, 3] and how == transfer
    g, how = transfer_runs(df.drop(index=[0, 2, 3]))
    assert list(g.index) == [4] and how == scratch
    g, how = transfer_runs(df.drop(index=[0, 3]))
    assert list(g.index) == [2] and how == transfer


def test_the_representative_run_by_hand():
    from hcnm_lab.report.tables import representative

    def g(rounds, times, seeds):
        return pd.DataFrame({"converged_round": rounds, "convergence_time_s": times,
                             "seed": seeds}, index=[10 + i for i in range(len(seeds))])

    # median round 3: seeds 1 and 2 hold it; of their times 50 and 70 (median 60) both
    # are 10 away, so the lower seed, 1
    assert representative(g([2.0, 3.0, 3.0, 5.0, 4.0], [10.0, 70.0, 50.0, 90.0, 80.0],
                            [0, 2, 1, 3, 4]))["seed"] == 1
    # rounds 3, 3, 3: times 10, 40, 100, median 40: the seed with 40
    assert representative(g([3.0] * 3, [10.0, 40.0, 100.0], [5, 6, 7]))["seed"] == 6
    # median never: a never-converged run, the lowest seed among them
    assert representative(g([2.0, math.nan, math.nan], [9.0, math.nan, math.nan],
                            [0, 8, 4]))["seed"] == 4
    # a run with no time loses to one with a time closer to the median
    assert representative(g([3.0, 3.0], [math.nan, 30.0], [0, 1]))["seed"] == 1
    # times read as objects (None for missing) are numbers all the same
    obj = g([3.0, 3.0], [None, 30.0], [0, 1]).astype({"convergence_time_s": object})
    obj["convergence_time_s"] = pd.Series([None, 30.0], index=obj.index, dtype=object)
    assert representative(obj)["seed"] == 1
    # no times at all: by seed
    assert representative(g([3.0, 3.0], [math.nan, math.nan], [9, 2]))["seed"] == 2
    # even count: median 2.5 lies between 2 and 3, both 0.5 away
    rep = representative(g([2.0, 3.0, 9.0, 1.0], [20.0, 30.0, 90.0, 10.0], [0, 1, 2, 3]))
    # and their times 20, 30 (median 25) are both 5 away: the lower seed
    assert rep["seed"] == 0 and rep.name == 10


def test_convergence_three_ways_by_hand():
    """Own times 12, 18, 9 s over three converged seeds (mean 13; 1/27 > 2.5% each way, so
    the interval is [9, 18] exactly); paths converged by rounds 1, 4, never, 2: median
    (2 + 4) / 2 = 3, q25 1.75, q75 beyond 4, so never; 3 of 4 seeds."""
    rows = [{"scene": "static", "phase": "", "seed": s, "converged_round": r,
             "convergence_time_s": t, "converged_round_time_s": own,
             "paths_converged_round": pc, "paths_branches": 3.0}
            for s, (r, t, own, pc) in enumerate([
                (2.0, 20.0, 12.0, 1.0), (3.0, 30.0, 18.0, 4.0),
                (math.nan, math.nan, math.nan, math.nan), (5.0, 50.0, 9.0, 2.0)])]
    r = summarize(runs(rows)).iloc[0]
    assert r["round_time_n"] == 3 and r["round_time_mean"] == pytest.approx(13.0)
    assert (r["round_time_lo"], r["round_time_hi"]) == (9.0, 18.0)
    assert (r["paths_round_median"], r["paths_round_q25"]) == (3.0, 1.75)
    assert math.isinf(r["paths_round_q75"])
    assert (r["paths_converged_n"], r["paths_measured_n"]) == (3, 4)
    md = convergence_markdown(summarize(runs(rows)))
    assert md.startswith("## Convergence, three ways\n")
    assert ("| static | HCNM | 3/4 | 33 [20, 50] (n=3) | 13 [9, 18] (n=3) | 3 [1.75, >10] "
            "| 3/4 |") in md, md
    # a run stored before the records existed (no paths_branches) is not a run whose
    # paths never converged: it is left out of the paths column, not counted as never
    mixed = [*rows, {**rows[0], "seed": 9, "converged_round": 6.0, "convergence_time_s": 60.0,
                     "converged_round_time_s": math.nan, "paths_converged_round": math.nan,
                     "paths_branches": math.nan}]
    r = summarize(runs(mixed)).iloc[0]
    assert (r["paths_measured_n"], r["paths_converged_n"], r["paths_round_median"]) == (4, 3, 3.0)
    # only such runs: no columns, no table
    old = [{k: v for k, v in x.items() if k not in (
        "converged_round_time_s", "paths_converged_round", "paths_branches")} for x in rows]
    r = summarize(runs(old)).iloc[0]
    assert r["round_time_n"] == 0 and math.isnan(r["paths_round_median"])
    assert r["paths_measured_n"] == 0
    assert convergence_markdown(summarize(runs(old))) == ""
