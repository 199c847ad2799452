"""The report's tables: runs grouped by scene and learner, the summary per group, the
comparisons between learners, the controlled transfer comparison, and the display order
and names of scenes and learners.

Every table is computed from a table of runs shaped like
:func:`hcnm_lab.report.runs.load_runs`'s (one row per run), so each can be tested on a
small frame made in memory."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from hcnm_lab.core.metrics import OUTCOMES
from hcnm_lab.report import stats
from hcnm_lab.report.stats import Interval

LEARNERS = ("hcnm", "cnm", "hrlm")


SCENES = ("static", "dynamic", "mixed", "utrap")


LABELS = {"hcnm": "HCNM", "cnm": "single CNM", "hrlm": "HRLM"}


COLORS = {"hcnm": "tab:blue", "cnm": "tab:orange", "hrlm": "tab:green"}
#: Colours for the other learners (a plugin's), in turn: matplotlib's tab10 after the three.
MORE_COLORS = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan",
               "tab:gray")


def colors_for(learners: Sequence[str]) -> dict[str, str]:
    """A distinct colour per learner: the three of the paper their own, the others the
    next free ones of :data:`MORE_COLORS`, in the order given (then repeating)."""
    out = {le: COLORS[le] for le in learners if le in COLORS}
    rest = [le for le in dict.fromkeys(learners) if le not in COLORS]
    out.update({le: MORE_COLORS[i % len(MORE_COLORS)] for i, le in enumerate(rest)})
    return out


def label(learner: str) -> str:
    """Display name of a learner (``hcnm`` -> ``HCNM``): from :data:`LABELS`, else the label
    a plugin registered it with (``dqn`` -> ``DQN``), else its name."""
    if learner in LABELS:
        return LABELS[learner]
    from hcnm_lab.core.registry import LEARNERS

    return (LEARNERS.get(learner).label if learner in LEARNERS else "") or learner


def order(values: Sequence[str], preferred: Sequence[str]) -> list[str]:
    """``values`` once each: those in ``preferred`` in its order, then the rest sorted."""
    vals = list(dict.fromkeys(values))
    return [v for v in preferred if v in vals] + sorted(v for v in vals if v not in preferred)


def scenes_of(runs: pd.DataFrame) -> list[str]:
    """The scenes in ``runs``, in the paper's order."""
    return order(runs["scene"], SCENES)


def learners_of(runs: pd.DataFrame) -> list[str]:
    """The learners in ``runs``, HCNM first."""
    return order(runs["learner"], LEARNERS)


def converged_rounds(g: pd.DataFrame) -> np.ndarray:
    """Converged round per run, +inf for a run that never converged (censored at its
    ``max_rounds``)."""
    r = g["converged_round"].to_numpy(dtype=float)
    return np.where(np.isnan(r), math.inf, r)


def paths_converged_rounds(g: pd.DataFrame) -> np.ndarray:
    """The round each run's behaviour paths converged by (docs/model.md §6), +inf for a
    run whose paths never did; runs that did not measure them (stored before the record
    existed: no ``paths_branches``) are left out."""
    if "paths_branches" not in g:
        return np.array([])
    measured = g[g["paths_branches"].fillna(0) > 0]
    r = measured["paths_converged_round"].to_numpy(dtype=float)
    return np.where(np.isnan(r), math.inf, r)


def convergence_times(g: pd.DataFrame, censored: bool = False) -> np.ndarray:
    """Convergence time per converged run; with ``censored``, +inf for the others."""
    t = g["convergence_time_s"].to_numpy(dtype=float)
    return np.where(np.isnan(t), math.inf, t) if censored else t[~np.isnan(t)]


def study(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of the main comparison: those without a phase tag (a transfer
    experiment's phases are read separately), or all runs if every run has a phase."""
    plain = runs["phase"] == ""
    return runs[plain] if plain.any() else runs


def group(runs: pd.DataFrame, scene: str, learner: str,
          phase: str | None = None) -> pd.DataFrame:
    """The runs of ``learner`` in ``scene`` (and ``phase``, if given)."""
    g = runs[(runs["scene"] == scene) & (runs["learner"] == learner)]
    return g if phase is None else g[g["phase"] == phase]


def max_rounds_of(g: pd.DataFrame) -> int | None:
    """The largest ``max_rounds`` of the runs (None if none logged it)."""
    v = g["max_rounds"].dropna()
    return int(v.max()) if len(v) else None


def summarize(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per scene and learner (and phase, when runs carry one).

    Columns: ``runs``; ``successes``, ``success_rate`` with Wilson ``success_lo/hi``;
    ``converged_round_median`` with ``_q25``/``_q75`` (+inf: beyond ``max_rounds``);
    ``convergence_time_mean`` with bootstrap ``_lo``/``_hi`` over the ``converged_n``
    converged seeds; the other two readings of docs/model.md §6: ``round_time_mean``
    (``_lo``, ``_hi``, ``_n``), the converged round's own time, and
    ``paths_round_median`` with ``_q25``/``_q75`` (+inf: never), the round the
    behaviour paths converged by, in ``paths_converged_n`` of the ``paths_measured_n``
    seeds that measured it; ``eval_path_ratio_mean`` (``_lo``, ``_hi``, ``_n``: seeds
    whose evaluation round reached the goal); ``eval_success_rate``;
    ``eval_collisions_median`` (collisions in the evaluation round);
    ``collisions_round1_mean`` (``_lo``, ``_hi``); ``max_rounds``; and the field's
    measures of the evaluation rounds (:func:`field_measures`).
    """
    rows = []
    phases = sorted(dict.fromkeys(runs["phase"]), key=lambda p: (p != "", p))
    for scene in scenes_of(runs):
        for learner in learners_of(runs):
            for phase in phases:
                g = group(runs, scene, learner, phase)
                if g.empty:
                    continue
                rows.append(_row(scene, learner, phase, g))
    out = pd.DataFrame(rows)
    if (out["phase"] == "").all():
        out = out.drop(columns="phase")
    return out


def _row(scene: str, learner: str, phase: str, g: pd.DataFrame) -> dict[str, Any]:
    n = len(g)
    k = int((g["success"] == 1).sum())
    w = stats.wilson(k, n)
    med, q25, q75 = stats.iqr(converged_rounds(g))
    ct = stats.bootstrap(convergence_times(g), "mean")
    # runs stored before these two readings were recorded have neither column
    rt = stats.bootstrap(g.get("converged_round_time_s", pd.Series([], dtype=float)), "mean")
    paths = paths_converged_rounds(g)
    pmed, pq25, pq75 = stats.iqr(paths)
    pr = stats.bootstrap(g["eval_path_ratio"], "mean")
    c1 = stats.bootstrap(g["collisions_round1"], "mean")
    ev = g["eval_success"].dropna()
    ec = g["eval_collisions"].dropna()
    mr = sorted({int(v) for v in g["max_rounds"].dropna()})
    return {
        "scene": scene, "learner": learner, "phase": phase, "runs": n,
        "successes": k, "success_rate": w.est, "success_lo": w.lo, "success_hi": w.hi,
        "converged_round_median": med, "converged_round_q25": q25,
        "converged_round_q75": q75,
        "converged_n": ct.n, "convergence_time_mean": ct.est,
        "convergence_time_lo": ct.lo, "convergence_time_hi": ct.hi,
        "round_time_n": rt.n, "round_time_mean": rt.est, "round_time_lo": rt.lo,
        "round_time_hi": rt.hi,
        "paths_measured_n": len(paths), "paths_converged_n": int(np.isfinite(paths).sum()),
        "paths_round_median": pmed,
        "paths_round_q25": pq25, "paths_round_q75": pq75,
        "eval_path_ratio_mean": pr.est, "eval_path_ratio_lo": pr.lo,
        "eval_path_ratio_hi": pr.hi, "eval_path_ratio_n": pr.n,
        "eval_success_rate": float(ev.mean()) if len(ev) else math.nan,
        "eval_collisions_median": float(ec.median()) if len(ec) else math.nan,
        "collisions_round1_mean": c1.est, "collisions_round1_lo": c1.lo,
        "collisions_round1_hi": c1.hi,
        "max_rounds": mr[0] if len(mr) == 1 else "/".join(map(str, mr)),
        **field_measures(g),
    }


def field_measures(g: pd.DataFrame) -> dict[str, Any]:
    """The field's measures of a group's evaluation rounds (docs/metrics.md), NaN where
    its runs did not store them (runs stored before they existed): ``eval_spl_mean``
    with bootstrap ``_lo``/``_hi`` and ``_n``; ``eval_outcome_<o>_rate`` for success,
    collision and timeout (the mean over runs of each run's share of evaluation rounds
    with that outcome) over ``eval_outcome_n`` runs; ``eval_near_misses_25cm_mean`` and
    ``_50cm_mean`` (ticks within 0.25 / 0.5 m); ``eval_min_clearance_median`` (m)."""
    def col(name: str) -> pd.Series:
        return g[name].dropna() if name in g else pd.Series([], dtype=float)

    spl = stats.bootstrap(col("eval_spl"), "mean")
    out: dict[str, Any] = {"eval_spl_mean": spl.est, "eval_spl_lo": spl.lo,
                           "eval_spl_hi": spl.hi, "eval_spl_n": spl.n}
    split = {o: col(f"eval_outcome_{o}") for o in OUTCOMES}
    for o, v in split.items():
        out[f"eval_outcome_{o}_rate"] = float(v.mean()) if len(v) else math.nan
    out["eval_outcome_n"] = len(split["success"])
    for d in ("25cm", "50cm"):
        v = col(f"eval_near_misses_{d}")
        out[f"eval_near_misses_{d}_mean"] = float(v.mean()) if len(v) else math.nan
    v = col("eval_min_clearance_m")
    out["eval_min_clearance_median"] = float(v.median()) if len(v) else math.nan
    return out


def compare(a: pd.DataFrame, b: pd.DataFrame) -> dict[str, Interval]:
    """Group ``a`` against group ``b`` over seeds.

    Keys: ``success_diff`` (rate a - rate b, Newcombe interval), ``p_fewer_rounds``
    (P(a converges in fewer rounds), never = +inf), ``p_sooner`` (P(a converges in less
    simulated time), never = +inf), ``time_diff`` (mean convergence time a - b over
    converged seeds, bootstrap) and ``time_reduction`` (1 - mean a / mean b, bootstrap).
    """
    ka, kb = int((a["success"] == 1).sum()), int((b["success"] == 1).sum())
    return {
        "success_diff": stats.newcombe_difference(ka, len(a), kb, len(b)),
        "p_fewer_rounds": stats.prob_improvement(converged_rounds(a), converged_rounds(b)),
        "p_sooner": stats.prob_improvement(convergence_times(a, True),
                                           convergence_times(b, True)),
        "time_diff": stats.mean_difference(convergence_times(a), convergence_times(b)),
        "time_reduction": stats.relative_reduction(convergence_times(a),
                                                   convergence_times(b)),
    }


def comparisons(runs: pd.DataFrame, base: str = "hcnm") -> pd.DataFrame:
    """``base`` against every other learner in every scene (one row per pair).

    Columns per quantity of :func:`compare`: ``<q>``, ``<q>_lo``, ``<q>_hi``; and the
    verdicts ``more_successful`` (success_diff above 0) and ``converges_sooner``
    (p_sooner above 0.5) in words.
    """
    rows = []
    runs = study(runs)
    for scene in scenes_of(runs):
        a = group(runs, scene, base)
        if a.empty:
            continue
        for other in learners_of(runs):
            b = group(runs, scene, other)
            if other == base or b.empty:
                continue
            c = compare(a, b)
            row: dict[str, Any] = {"scene": scene, "learner": base, "versus": other,
                                   "runs": len(a), "runs_versus": len(b)}
            for q, iv in c.items():
                row.update({q: iv.est, f"{q}_lo": iv.lo, f"{q}_hi": iv.hi})
            row["more_successful"] = stats.verdict_above(c["success_diff"], 0.0)
            row["converges_sooner"] = stats.verdict_above(c["p_sooner"], 0.5)
            rows.append(row)
    return pd.DataFrame(rows)


#: The transfer experiment's arm that is the paper's transfer, and its control.
TRANSFER_ARM, CONTROL_ARM = "both", "scratch"


def transfer_runs(runs: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """HCNM runs for the dynamic-obstacle claim: the transfer experiment's dynamic phase
    (warm-started from the static scene; arm ``both`` when the sweep has arms) when
    present, else the dynamic scene from scratch."""
    g = runs[(runs["learner"] == "hcnm") & (runs["scene"] == "dynamic")]
    arm = g[g["phase"] == f"{TRANSFER_ARM}/dynamic"]
    warm = arm if len(arm) else g[((g["phase"] != "") & ~g["phase"].str.contains("/"))
                                  | (g["init_from"].notna() & (g["phase"] == ""))]
    if len(warm):
        return warm, ("transfer runs: trained in the static scene, then the dynamic "
                      "obstacle added (rounds counted from the start of that phase)")
    return study(g), ("dynamic scene from scratch (no transfer runs here: the paper first "
                      "trains in the static scene)")


def transfer_comparison(runs: pd.DataFrame) -> pd.DataFrame:
    """Each arm of the transfer experiment's last phase against the from-scratch control
    on the same seeds: converged share (Wilson), median converged round, and the mean
    paired difference (arm - control, bootstrap 95% over seeds) in rounds to converge and
    in the phase's simulated time to converge. A run that never converged counts
    ``max_rounds + 1`` rounds and the whole phase (``max_rounds`` x the round limit).
    Arms come control, transfer, P, V, keep_T, then any other in the order the runs first
    show it. Empty without a control arm."""
    g = runs[runs["phase"].str.contains("/")]
    last = g[g["phase"].str.endswith("/dynamic")]
    control = last[last["phase"] == f"{CONTROL_ARM}/dynamic"]
    if control.empty:
        return pd.DataFrame()
    from hcnm_lab.config.composition import app_defaults

    defaults = app_defaults()  # a run that did not log a key ran conf/config.yaml's

    def per_seed(x: pd.DataFrame) -> pd.DataFrame:
        mr = x["max_rounds"].fillna(defaults.max_rounds).to_numpy(dtype=float)
        limit = x["round_time_limit_s"].fillna(defaults.sim.round_time_limit_s) \
            .to_numpy(dtype=float)
        r = x["converged_round"].to_numpy(dtype=float)
        t = x["convergence_time_s"].to_numpy(dtype=float)
        return pd.DataFrame({"seed": x["seed"].to_numpy(),
                             "rounds": np.where(np.isnan(r), mr + 1, r),
                             "time": np.where(np.isnan(t), mr * limit, t)})

    base = per_seed(control)
    rows = []
    for phase, x in last.groupby("phase", sort=False):
        arm = phase.split("/", 1)[0]
        k = int((~x["converged_round"].isna()).sum())
        conv = x["converged_round"].dropna()
        row = {"arm": arm, "runs": len(x), "converged": stats.wilson(k, len(x)),
               "median_round": float(conv.median()) if len(conv) else math.nan,
               "mean_time_s": stats.bootstrap(x["convergence_time_s"].dropna())}
        if arm != CONTROL_ARM:
            paired = per_seed(x).merge(base, on="seed", suffixes=("", "_control"))
            row["paired_seeds"] = len(paired)
            row["d_rounds"] = stats.bootstrap(paired["rounds"] - paired["rounds_control"])
            row["d_time_s"] = stats.bootstrap(paired["time"] - paired["time_control"])
        rows.append(row)
    order = {a: i for i, a in enumerate([CONTROL_ARM, TRANSFER_ARM, "P", "V", "keep_T"])}
    return pd.DataFrame(rows).sort_values("arm", kind="stable", key=lambda c: c.map(
        lambda a: order.get(a, len(order)))).reset_index(drop=True)


#: Scenes whose names start so are held out: no tuning ever used them.
HELDOUT_PREFIX = "heldout_"


def representative(g: pd.DataFrame) -> pd.Series:
    """The run whose converged round is closest to its group's median (never = +inf),
    then whose convergence time is closest to the median of those, then the lowest seed."""
    r = converged_rounds(g)
    med = float(np.median(r))
    dr = np.where(np.isinf(r), 0.0, math.inf) if math.isinf(med) else np.abs(r - med)
    cand = dr == dr.min()
    t = g["convergence_time_s"].to_numpy(dtype=float)
    tc = t[cand & ~np.isnan(t)]
    dt = np.abs(t - np.median(tc)) if len(tc) else np.zeros(len(t))
    dt = np.where(np.isnan(dt), math.inf, dt)
    key = pd.DataFrame({"dr": dr, "dt": dt, "seed": g["seed"].to_numpy()}, index=g.index)
    return g.loc[key.sort_values(["dr", "dt", "seed"]).index[0]]
