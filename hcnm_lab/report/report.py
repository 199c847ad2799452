"""The comparison: runs in MLflow -> summary table, the paper's claims with verdicts, figures.

``python -m hcnm_lab.report --experiment paper --out report/`` (see
:mod:`hcnm_lab.report.__main__`) calls :func:`write_report`; the notebook
``notebooks/compare_learners.ipynb`` calls the same functions one at a time.

What is counted (SPEC section 6): a run is one seed; it *succeeds* when it converges
(reaches the goal with zero collisions) within ``max_rounds``. Every interval is over
seeds, never over rounds: Wilson for a success rate, Newcombe's hybrid score interval for
a difference of success rates, a seeded percentile bootstrap for means and medians, and
for "which learner converges sooner" the probability that a random seed of one beats a
random seed of the other, with never-converged runs ranked last (+inf).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from hcnm_lab.errors import UserError
from hcnm_lab.report import stats
from hcnm_lab.report.runs import (
    ReportError,
    consistent,
    load_runs,
    path_history,
    run_config,
    run_scene,
    trajectories,
)
from hcnm_lab.report.sections import Section, SectionContext, run_sections, sections_markdown
from hcnm_lab.report.stats import Interval

LEARNERS = ("hcnm", "cnm", "hrlm")
SCENES = ("static", "dynamic", "mixed", "utrap")
LABELS = {"hcnm": "HCNM", "cnm": "single CNM", "hrlm": "HRLM"}
COLORS = {"hcnm": "tab:blue", "cnm": "tab:orange", "hrlm": "tab:green"}

#: Bands for point claims: a claim "x = v" holds when the whole 95% interval lies in
#: v +- tolerance. Rounds are counted in whole rounds; rates and shares in absolute
#: points; times relative to the paper's value.
TOLERANCE = {"rounds": 1.0, "share": 0.10, "time_rel": 0.25}


def label(learner: str) -> str:
    """Display name of a learner (``hcnm`` -> ``HCNM``)."""
    return LABELS.get(learner, learner)


def _order(values: Sequence[str], preferred: Sequence[str]) -> list[str]:
    vals = list(dict.fromkeys(values))
    return [v for v in preferred if v in vals] + sorted(v for v in vals if v not in preferred)


def scenes_of(runs: pd.DataFrame) -> list[str]:
    """The scenes in ``runs``, in the paper's order."""
    return _order(runs["scene"], SCENES)


def learners_of(runs: pd.DataFrame) -> list[str]:
    """The learners in ``runs``, HCNM first."""
    return _order(runs["learner"], LEARNERS)


def converged_rounds(g: pd.DataFrame) -> np.ndarray:
    """Converged round per run, +inf for a run that never converged (censored at its
    ``max_rounds``)."""
    r = g["converged_round"].to_numpy(dtype=float)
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


def _group(runs: pd.DataFrame, scene: str, learner: str, phase: str | None = None):
    g = runs[(runs["scene"] == scene) & (runs["learner"] == learner)]
    return g if phase is None else g[g["phase"] == phase]


# -- the table -----------------------------------------------------------------------
def summarize(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per scene and learner (and phase, when runs carry one).

    Columns: ``runs``; ``successes``, ``success_rate`` with Wilson ``success_lo/hi``;
    ``converged_round_median`` with ``_q25``/``_q75`` (+inf: beyond ``max_rounds``);
    ``convergence_time_mean`` with bootstrap ``_lo``/``_hi`` over the ``converged_n``
    converged seeds; ``eval_path_ratio_mean`` (``_lo``, ``_hi``, ``_n``: seeds whose
    evaluation round reached the goal); ``eval_success_rate``;
    ``eval_collisions_median`` (collisions in the evaluation round);
    ``collisions_round1_mean`` (``_lo``, ``_hi``); ``max_rounds``.
    """
    rows = []
    phases = sorted(dict.fromkeys(runs["phase"]), key=lambda p: (p != "", p))
    for scene in scenes_of(runs):
        for learner in learners_of(runs):
            for phase in phases:
                g = _group(runs, scene, learner, phase)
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
        "eval_path_ratio_mean": pr.est, "eval_path_ratio_lo": pr.lo,
        "eval_path_ratio_hi": pr.hi, "eval_path_ratio_n": pr.n,
        "eval_success_rate": float(ev.mean()) if len(ev) else math.nan,
        "eval_collisions_median": float(ec.median()) if len(ec) else math.nan,
        "collisions_round1_mean": c1.est, "collisions_round1_lo": c1.lo,
        "collisions_round1_hi": c1.hi,
        "max_rounds": mr[0] if len(mr) == 1 else "/".join(map(str, mr)),
    }


# -- comparisons between learners ----------------------------------------------------------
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
        a = _group(runs, scene, base)
        if a.empty:
            continue
        for other in learners_of(runs):
            b = _group(runs, scene, other)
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


# -- the paper's claims (SPEC section 7) ------------------------------------------------
@dataclass
class ClaimResult:
    """One claim of the paper, measured.

    ``kind`` says how ``verdict`` follows from [``lo``, ``hi``]: ``above`` -> holds when
    lo > target, does not hold when hi <= target (:func:`stats.verdict_above`); ``near``
    -> holds when the interval lies within target +- tolerance, does not hold when it
    lies outside (:func:`stats.verdict_near`); ``none`` -> not measured (cannot tell).
    """

    id: str
    claim: str
    paper: str
    scene: str
    measured: str
    basis: str
    kind: str
    target: float
    tolerance: float
    est: float
    lo: float
    hi: float
    n: int
    verdict: str
    note: str = ""


def _verdict(kind: str, iv: Interval, target: float, tol: float) -> str:
    if kind == "above":
        return stats.verdict_above(iv, target)
    if kind == "near":
        return stats.verdict_near(iv, target, tol)
    return stats.CANNOT_TELL


def _claim(cid: str, claim: str, paper: str, scene: str, measured: str, basis: str,
           kind: str, iv: Interval, target: float = math.nan, tol: float = 0.0,
           note: str = "") -> ClaimResult:
    return ClaimResult(cid, claim, paper, scene, measured, basis, kind, target, tol,
                       iv.est, iv.lo, iv.hi, iv.n, _verdict(kind, iv, target, tol), note)


def _missing(cid: str, claim: str, paper: str, scene: str, what: str) -> ClaimResult:
    return _claim(cid, claim, paper, scene, f"no runs of {what}", "", "none", stats.NAN,
                  note="not measured in this experiment")


def _rounds_claim(cid: str, claim: str, paper_rounds: int, scene: str, g: pd.DataFrame,
                  note: str) -> ClaimResult:
    iv = stats.bootstrap(converged_rounds(g), "median", keep_inf=True)
    k = int((g["success"] == 1).sum())
    mr = _max_rounds(g)
    measured = (f"median {fmt_round(iv.est, mr)} [{fmt_round(iv.lo, mr)}, "
                f"{fmt_round(iv.hi, mr)}]; {k} of {len(g)} seeds converged")
    # "never converged" is censored at max_rounds: it says "at least max_rounds + 1", not
    # "infinitely many", so a censored lower bound enters the verdict as max_rounds + 1.
    # (With max_rounds = 4 and the paper's 4 +- 1, a median beyond 4 cannot rule out 5.)
    if mr is not None and math.isinf(iv.lo):
        iv = Interval(iv.est, float(mr + 1), iv.hi, iv.n)
    return _claim(cid, claim, f"{paper_rounds} rounds", scene, measured,
                  "median converged round over seeds (never converged = beyond max_rounds, "
                  "at least max_rounds + 1), bootstrap 95%", "near", iv,
                  float(paper_rounds), TOLERANCE["rounds"], note)


def _max_rounds(g: pd.DataFrame) -> int | None:
    v = g["max_rounds"].dropna()
    return int(v.max()) if len(v) else None


def claims(runs: pd.DataFrame) -> list[ClaimResult]:
    """The claims of SPEC section 7 (plus Fig. 11's HCNM-vs-single convergence time),
    each with the measurement, its interval over seeds and a verdict that follows it."""
    out: list[ClaimResult] = []
    uri = runs.attrs.get("uri")
    everything, runs = runs, study(runs)

    # 1. Figs. 5-6: HCNM converges in 3 rounds in the static scene.
    g = _group(runs, "static", "hcnm")
    c1 = ("HCNM, static scene: rounds to converge", 3, "static")
    out.append(_rounds_claim("static_rounds", *c1, g, "") if len(g)
               else _missing("static_rounds", c1[0], "3 rounds", "static", "HCNM in static"))

    # 2. Figs. 8-9: with the dynamic obstacle added and lambda = 0.95, 4 rounds.
    name = "HCNM with a dynamic obstacle, lambda 0.95: rounds to converge"
    g, how = _transfer_runs(everything)
    if g.empty:
        out.append(_missing("dynamic_rounds", name, "4 rounds", "dynamic", "HCNM in dynamic"))
    else:
        lam = sorted({float(v) for v in g["cooling"].dropna()})
        lam_s = "/".join(f"{v:g}" for v in lam) or "unknown"
        note = how + f"; cooling lambda logged: {lam_s}"
        if lam and lam != [0.95]:
            note += " (the paper's is 0.95)"
        out.append(_rounds_claim("dynamic_rounds", name, 4, "dynamic", g, note))

    # 3. Sec. 4.2.2: success over 20 runs, hierarchical 94% vs single 80% (Fig. 10 scene).
    name = "success rate over 20 runs: hierarchical vs single"
    a, b = _group(runs, "mixed", "hcnm"), _group(runs, "mixed", "cnm")
    if a.empty or b.empty:
        out.append(_missing("success_hcnm_cnm", name, "94% vs 80%", "mixed",
                            "HCNM and single CNM in mixed"))
    else:
        ka, kb = int((a["success"] == 1).sum()), int((b["success"] == 1).sum())
        wa, wb = stats.wilson(ka, len(a)), stats.wilson(kb, len(b))
        d = stats.newcombe_difference(ka, len(a), kb, len(b))
        measured = (f"{fmt_pct_ci(wa)} vs {fmt_pct_ci(wb)} (Wilson); difference "
                    f"{fmt_pts(d.est)} [{fmt_pts(d.lo)}, {fmt_pts(d.hi)}]")
        note = (f"{ka}/{len(a)} vs {kb}/{len(b)} seeds; paper's 94% "
                f"{'inside' if wa.contains(0.94) else 'outside'} the HCNM interval, 80% "
                f"{'inside' if wb.contains(0.80) else 'outside'} the single-CNM interval")
        out.append(_claim("success_hcnm_cnm", name, "94% vs 80% (+14 points)", "mixed",
                          measured, "difference of success rates (HCNM - single), "
                          "Newcombe 95%, over seeds; holds if above 0", "above", d, 0.0,
                          note=note))

    # 4. Fig. 13 / abstract: HCNM converges in 25 s, 86.5% (160 s) sooner than HRLM.
    a, b = _group(runs, "utrap", "hcnm"), _group(runs, "utrap", "hrlm")
    if a.empty or b.empty:
        for cid, nm, p in (("time_hcnm_hrlm", "convergence time: HCNM sooner than HRLM",
                            "25 s vs 185 s"),
                           ("time_reduction", "convergence time HCNM vs HRLM: reduction",
                            "86.5% lower"),
                           ("time_hcnm", "convergence time HCNM", "25 s")):
            out.append(_missing(cid, nm, p, "utrap", "HCNM and HRLM in utrap"))
    else:
        out += _time_claims(a, b, uri)

    # 5. Fig. 11: the single structure converges much more slowly than the hierarchy.
    a, b = _group(runs, "mixed", "hcnm"), _group(runs, "mixed", "cnm")
    name = "convergence time: HCNM sooner than single CNM (Fig. 11)"
    if a.empty or b.empty:
        out.append(_missing("time_hcnm_cnm", name, "single much slower", "mixed",
                            "HCNM and single CNM in mixed"))
    else:
        p = stats.prob_improvement(convergence_times(a, True), convergence_times(b, True))
        out.append(_claim(
            "time_hcnm_cnm", name, "single structure much slower (Fig. 11)", "mixed",
            f"P(HCNM sooner) {p.est:.2f} [{p.lo:.2f}, {p.hi:.2f}]; mean "
            f"{_fmt_time(a)} vs {_fmt_time(b)}",
            "probability a HCNM seed converges sooner than a single-CNM seed (never = "
            "last), bootstrap 95%; holds if above 0.5", "above", p, 0.5))

    # 6. Fig. 18: robotic fish, simulated vs physical navigation error.
    out.append(_claim("fish_error", "robotic fish (3 m x 2 m pond): navigation error "
                      "simulated < physical", "sim < physical (Fig. 18)", "fishpond",
                      "not measured", "", "none", stats.NAN,
                      note="needs the physical robotic fish; not part of this study"))
    return out


#: The transfer experiment's arm that is the paper's transfer, and its control.
TRANSFER_ARM, CONTROL_ARM = "both", "scratch"


def _transfer_runs(runs: pd.DataFrame) -> tuple[pd.DataFrame, str]:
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
    Empty without a control arm."""
    g = runs[runs["phase"].str.contains("/")]
    last = g[g["phase"].str.endswith("/dynamic")]
    control = last[last["phase"] == f"{CONTROL_ARM}/dynamic"]
    if control.empty:
        return pd.DataFrame()
    def per_seed(x: pd.DataFrame) -> pd.DataFrame:
        mr = x["max_rounds"].fillna(10).to_numpy(dtype=float)
        limit = x["round_time_limit_s"].fillna(300.0).to_numpy(dtype=float)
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
    return pd.DataFrame(rows).sort_values("arm", key=lambda c: c.map(
        lambda a: order.get(a, len(order)))).reset_index(drop=True)


#: Scenes whose names start so are held out: no tuning ever used them.
HELDOUT_PREFIX = "heldout_"


def heldout_markdown(summary: pd.DataFrame) -> str:
    """Per learner, the success rate averaged over the paper's scenes beside the average
    over the held-out scenes (and the lowest held-out scene); empty without held-out
    scenes."""
    if "phase" in summary:
        summary = summary[summary["phase"] == ""]
    held = summary[summary["scene"].str.startswith(HELDOUT_PREFIX)]
    paper = summary[summary["scene"].isin(SCENES)]
    if held.empty:
        return ""
    lines = ["## Held-out scenes", "",
             "Scenes that no tuning used (`conf/env/heldout_*.yaml`): success rate averaged "
             "over the paper's scenes and over the held-out ones, each scene weighing the "
             "same.", "",
             "| learner | paper scenes | held-out scenes | difference | lowest held-out |",
             "| --- | --- | --- | --- | --- |"]
    for learner in _order(held["learner"], LEARNERS):
        h = held[held["learner"] == learner]
        p = paper[paper["learner"] == learner]
        low = h.loc[h["success_rate"].idxmin()]
        pm = p["success_rate"].mean() if len(p) else math.nan
        hm = h["success_rate"].mean()
        lines.append(f"| {label(learner)} | {pm:.1%} ({len(p)} scenes) | {hm:.1%} "
                     f"({len(h)} scenes) | {(hm - pm) * 100:+.1f} points | "
                     f"{low['scene']} {low['success_rate']:.0%} |")
    return "\n".join(lines) + "\n"


def transfer_markdown(t: pd.DataFrame) -> str:
    """The transfer comparison as a Markdown table with how to read it."""
    if t.empty:
        return ""
    lines = ["## Transfer, controlled (Sec. 4.2.2)", "",
             "The dynamic scene learned after the static one (each arm keeps what it says), "
             "against the dynamic scene learned from scratch (`scratch`) at the same lambda "
             "and schedule, seed by seed. Differences are arm - scratch (negative: the arm "
             "converges sooner), means over paired seeds with bootstrap 95% intervals; a "
             "run that never converged counts max_rounds + 1 rounds and the whole phase's "
             "time. Arms: `both` keeps P and V and restarts the temperature (the paper), "
             "`P` / `V` keep only one, `keep_T` keeps both and the temperature.", "",
             "| arm | runs | converged | median round | mean time to converge (s) | "
             "rounds, arm - scratch | time (s), arm - scratch |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in t.iterrows():
        def diff(iv: Any, digits: int) -> str:
            if not isinstance(iv, stats.Interval) or not iv.defined:
                return "-"
            return _fmt_ci(iv.est, iv.lo, iv.hi, digits)
        mt = r["mean_time_s"]
        lines.append(
            f"| {r['arm']} | {r['runs']} | {fmt_pct_ci(r['converged'])} | "
            f"{'-' if math.isnan(r['median_round']) else f'{r.median_round:g}'} | "
            f"{_fmt_ci(mt.est, mt.lo, mt.hi, 0, mt.n) if mt.defined else '-'} | "
            f"{diff(r.get('d_rounds'), 2)} | {diff(r.get('d_time_s'), 0)} |")
    return "\n".join(lines) + "\n"


def _fmt_time(g: pd.DataFrame) -> str:
    iv = stats.bootstrap(convergence_times(g), "mean")
    if not iv.defined:
        return "none converged"
    return f"{iv.est:.0f} s [{iv.lo:.0f}, {iv.hi:.0f}] (n={iv.n})"


def _time_claims(a: pd.DataFrame, b: pd.DataFrame, uri: str | None) -> list[ClaimResult]:
    out = []
    p = stats.prob_improvement(convergence_times(a, True), convergence_times(b, True))
    out.append(_claim(
        "time_hcnm_hrlm", "convergence time: HCNM sooner than HRLM", "25 s vs 185 s",
        "utrap", f"P(HCNM sooner) {p.est:.2f} [{p.lo:.2f}, {p.hi:.2f}]; mean "
        f"{_fmt_time(a)} vs {_fmt_time(b)}",
        "probability a HCNM seed converges sooner than a HRLM seed (never = last), "
        "bootstrap 95%; holds if above 0.5", "above", p, 0.5))
    r = stats.relative_reduction(convergence_times(a), convergence_times(b))
    na, nb = len(convergence_times(a)), len(convergence_times(b))
    measured = ("undefined: " + ("HCNM" if na == 0 else "HRLM") + " never converged"
                if not r.defined else f"{r.est:.0%} [{r.lo:.0%}, {r.hi:.0%}]")
    out.append(_claim(
        "time_reduction", "convergence time HCNM vs HRLM: reduction", "86.5% lower",
        "utrap", measured, "1 - mean(HCNM) / mean(HRLM) over converged seeds "
        f"(n={na} vs {nb}), bootstrap 95%; band +-{TOLERANCE['share']:.0%}", "near", r,
        0.865, TOLERANCE["share"]))
    t = stats.bootstrap(convergence_times(a), "mean")
    note = ("SPEC 6 counts simulated time from the start of round 1 to the end of the "
            "converged round")
    floor = _shortest_round_s(a, uri)
    if not math.isnan(floor):
        note += f"; the shortest path alone takes {floor:.0f} s at the robot's speed"
    out.append(_claim(
        "time_hcnm", "convergence time HCNM", "25 s", "utrap", _fmt_time(a),
        f"mean over converged seeds, bootstrap 95%; band +-{TOLERANCE['time_rel']:.0%}",
        "near", t, 25.0, 25.0 * TOLERANCE["time_rel"], note))
    return out


def _shortest_round_s(g: pd.DataFrame, uri: str | None) -> float:
    """Seconds one round takes along the shortest collision-free path at ``robot.speed``
    (a lower bound on any convergence time), from one run's logged config."""
    try:
        from hcnm_lab.planning import shortest_path_length

        rid = str(g["run_id"].iloc[0])
        cfg = run_config(rid, uri)
        robot = cfg.get("robot") or {}
        inflate = float(robot.get("radius", 0.25)) + float(robot.get("d_s", 0.1))
        length = shortest_path_length(run_scene(rid, uri, cfg), inflate)
        return length / float(robot.get("speed", 0.2))
    except Exception:  # a lower bound for a note only: never fail the report over it
        return math.nan


# -- formatting ----------------------------------------------------------------------
def fmt_round(v: float, max_rounds: int | None = None) -> str:
    """A round number; +inf (never converged) as ``>max_rounds``."""
    if isinstance(v, float) and math.isnan(v):
        return "-"
    if math.isinf(v):
        return f">{max_rounds}" if max_rounds else "never"
    return f"{v:g}"


def fmt_pct_ci(iv: Interval) -> str:
    """``95% [84, 99]``."""
    if not iv.defined:
        return "-"
    return f"{iv.est:.0%} [{iv.lo * 100:.0f}, {iv.hi * 100:.0f}]"


def fmt_pts(v: float) -> str:
    """A difference of rates in percentage points: ``+14``."""
    return "-" if math.isnan(v) else f"{v * 100:+.0f}"


def _fmt_ci(est: float, lo: float, hi: float, digits: int = 1, n: int | None = None) -> str:
    if math.isnan(est):
        return "-"
    s = f"{est:.{digits}f}"
    if not (math.isnan(lo) or math.isnan(hi)):  # one seed: no interval to show
        s += f" [{lo:.{digits}f}, {hi:.{digits}f}]"
    return s if n is None else f"{s} (n={n})"


def summary_markdown(summary: pd.DataFrame) -> str:
    """The summary as one Markdown table per scene."""
    parts = []
    for scene in _order(summary["scene"], SCENES):
        s = summary[summary["scene"] == scene]
        parts.append(f"### {scene}\n")
        parts.append("| learner | runs | success rate [Wilson 95%] | converged round median "
                     "[IQR] | convergence time s, mean [bootstrap 95%] | eval path ratio "
                     "[bootstrap 95%] | eval reached goal | eval collisions, median | "
                     "collisions in round 1 |")
        parts.append("|---|---|---|---|---|---|---|---|---|")
        for _, r in s.iterrows():
            mr = r["max_rounds"] if isinstance(r["max_rounds"], int | np.integer) else None
            name = label(r["learner"]) + (f" ({r['phase']})" if r.get("phase") else "")
            succ = fmt_pct_ci(Interval(r["success_rate"], r["success_lo"], r["success_hi"]))
            parts.append(
                f"| {name} | {r['runs']} | {succ} ({r['successes']}/{r['runs']}) | "
                f"{fmt_round(r['converged_round_median'], mr)} "
                f"[{fmt_round(r['converged_round_q25'], mr)}, "
                f"{fmt_round(r['converged_round_q75'], mr)}] | "
                f"{_fmt_ci(r['convergence_time_mean'], r['convergence_time_lo'], r['convergence_time_hi'], 0, r['converged_n'])} | "
                f"{_fmt_ci(r['eval_path_ratio_mean'], r['eval_path_ratio_lo'], r['eval_path_ratio_hi'], 2, r['eval_path_ratio_n'])} | "
                f"{'-' if math.isnan(r['eval_success_rate']) else format(r['eval_success_rate'], '.0%')} | "
                f"{'-' if math.isnan(r['eval_collisions_median']) else format(r['eval_collisions_median'], 'g')} | "
                f"{_fmt_ci(r['collisions_round1_mean'], r['collisions_round1_lo'], r['collisions_round1_hi'], 1)} |")
        parts.append("")
    return "\n".join(parts)


def claims_markdown(results: Sequence[ClaimResult]) -> str:
    """The claims side by side with the measurements and verdicts."""
    lines = ["| claim | scene | paper | here (95% interval over seeds) | verdict | basis; notes |",
             "|---|---|---|---|---|---|"]
    for c in results:
        why = "; ".join(x for x in (c.basis, c.note) if x)
        lines.append(f"| {c.claim} | {c.scene} | {c.paper} | {c.measured} | "
                     f"**{c.verdict}** | {why} |")
    return "\n".join(lines)


def comparisons_markdown(comp: pd.DataFrame) -> str:
    """HCNM against each baseline per scene."""
    if comp.empty:
        return "_No two learners share a scene._\n"
    lines = ["| scene | HCNM vs | success difference, points [Newcombe 95%] | more "
             "successful | P(HCNM converges in fewer rounds) [95%] | P(HCNM converges "
             "sooner) [95%] | converges sooner | mean convergence time HCNM - other, s [95%] |",
             "|---|---|---|---|---|---|---|---|"]
    for _, r in comp.iterrows():
        lines.append(
            f"| {r['scene']} | {label(r['versus'])} | {fmt_pts(r['success_diff'])} "
            f"[{fmt_pts(r['success_diff_lo'])}, {fmt_pts(r['success_diff_hi'])}] | "
            f"{r['more_successful']} | "
            f"{_fmt_ci(r['p_fewer_rounds'], r['p_fewer_rounds_lo'], r['p_fewer_rounds_hi'], 2)} | "
            f"{_fmt_ci(r['p_sooner'], r['p_sooner_lo'], r['p_sooner_hi'], 2)} | "
            f"{r['converges_sooner']} | "
            f"{_fmt_ci(r['time_diff'], r['time_diff_lo'], r['time_diff_hi'], 0)} |")
    return "\n".join(lines) + "\n"


# -- figures ---------------------------------------------------------------------------
def _panels(n: int, width: float = 3.6, height: float = 3.4, ncols: int | None = None
            ) -> tuple[Figure, list]:
    ncols = min(n, ncols or n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(width * ncols + 0.4, height * nrows), layout="constrained")
    return fig, [fig.add_subplot(nrows, ncols, i + 1) for i in range(n)]


def fig_convergence_time(runs: pd.DataFrame) -> Figure:
    """Convergence time per learner and scene (Figs. 11, 13): every converged seed as a
    dot, the mean with its bootstrap 95% interval, and how many seeds converged."""
    runs = study(runs)
    scenes, learners = scenes_of(runs), learners_of(runs)
    fig, axes = _panels(len(scenes))
    rng = np.random.default_rng(0)  # jitter only
    for ax, scene in zip(axes, scenes, strict=True):
        top = 0.0
        for i, le in enumerate(learners):
            g = _group(runs, scene, le)
            if g.empty:
                continue
            t = convergence_times(g)
            ax.scatter(i + rng.uniform(-0.18, 0.18, len(t)), t, s=12, alpha=0.55,
                       color=COLORS.get(le, "0.4"), zorder=2)
            if len(t):
                top = max(top, float(t.max()))
            iv = stats.bootstrap(t, "mean")
            if iv.defined:  # one converged seed has no interval: its dot says it all
                ax.errorbar([i + 0.3], [iv.est], yerr=[[iv.est - iv.lo], [iv.hi - iv.est]],
                            fmt="D", ms=5, color="black", capsize=4, zorder=3)
                top = max(top, iv.hi)
            ax.annotate(f"{len(t)}/{len(g)}\nconverged", (i, 0), xycoords=("data", "axes fraction"),
                        xytext=(0, 3), textcoords="offset points", ha="center", va="bottom",
                        fontsize=7)
        if top == 0.0:  # convergence times are positive: nothing was drawn
            ax.text(0.5, 0.5, "no seed converged", transform=ax.transAxes, ha="center",
                    va="center", fontsize=9, color="0.4")
        ax.set_xticks(range(len(learners)), [label(le) for le in learners], fontsize=8)
        ax.set_xlim(-0.6, len(learners) - 0.3)
        ax.set_ylim(bottom=-0.14 * max(top, 1.0), top=1.08 * max(top, 1.0))
        ax.set_title(scene)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("convergence time (simulated s)")
    fig.suptitle("Convergence time over converged seeds: dots = seeds, "
                 "diamond = mean with bootstrap 95% interval", fontsize=9)
    return fig


def fig_success_rate(summary: pd.DataFrame) -> Figure:
    """Success rate per learner and scene with Wilson 95% intervals; the paper's 94% and
    80% (mixed scene) as stars. Transfer phases are left out (see the summary table)."""
    if "phase" in summary and (summary["phase"] == "").any():
        summary = summary[summary["phase"] == ""]
    scenes = _order(summary["scene"], SCENES)
    learners = _order(summary["learner"], LEARNERS)
    fig = Figure(figsize=(1.9 * len(scenes) + 2.2, 3.6), layout="constrained")
    ax = fig.add_subplot()
    width = 0.8 / max(len(learners), 1)
    paper = {("mixed", "hcnm"): 0.94, ("mixed", "cnm"): 0.80}
    starred = False
    for j, le in enumerate(learners):
        for i, scene in enumerate(scenes):
            r = summary[(summary["scene"] == scene) & (summary["learner"] == le)]
            if r.empty:
                continue
            r = r.iloc[0]
            x = i + (j - (len(learners) - 1) / 2) * width
            ax.bar(x, r["success_rate"], width * 0.9, color=COLORS.get(le, "0.5"),
                   label=label(le))
            ax.errorbar([x], [r["success_rate"]],
                        yerr=[[r["success_rate"] - r["success_lo"]],
                              [r["success_hi"] - r["success_rate"]]],
                        fmt="none", color="black", capsize=3)
            ax.text(x, r["success_hi"] + 0.015, f"{r['successes']}/{r['runs']}",
                    ha="center", va="bottom", fontsize=7)
            if (scene, le) in paper:
                ax.plot([x], [paper[(scene, le)]], marker="*", ms=11, color="gold",
                        mec="black", ls="",
                        label=None if starred else "paper (mixed: HCNM 94%, single 80%)")
                starred = True
    handles, names = ax.get_legend_handles_labels()
    seen = dict(zip(names, handles, strict=True))
    ax.legend(seen.values(), seen.keys(), fontsize=8, loc="upper left",
              bbox_to_anchor=(1.01, 1.0))
    ax.set_xticks(range(len(scenes)), scenes)
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("success rate (converged within max_rounds)")
    ax.set_title("Success rate over seeds, Wilson 95% intervals", fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    return fig


def fig_converged_rounds(runs: pd.DataFrame) -> Figure:
    """Distribution of the converged round per scene and learner (share of seeds; the
    last bin is "never converged within max_rounds")."""
    runs = study(runs)
    scenes, learners = scenes_of(runs), learners_of(runs)
    mr = _max_rounds(runs) or 1
    fig, axes = _panels(len(scenes), width=min(7.0, max(3.6, 0.2 * (mr + 1) * len(learners))),
                        ncols=2)
    width = 0.8 / max(len(learners), 1)
    for ax, scene in zip(axes, scenes, strict=True):
        for j, le in enumerate(learners):
            g = _group(runs, scene, le)
            if g.empty:
                continue
            r = converged_rounds(g)
            counts = [(r == k).sum() for k in range(1, mr + 1)] + [np.isinf(r).sum()]
            xs = np.arange(1, mr + 2) + (j - (len(learners) - 1) / 2) * width
            ax.bar(xs, np.asarray(counts) / len(g), width * 0.9, color=COLORS.get(le, "0.5"),
                   label=f"{label(le)} (n={len(g)})")
        ax.set_xticks(range(1, mr + 2), [str(k) for k in range(1, mr + 1)] + ["never"],
                      fontsize=7)
        ax.set_xlabel("converged round")
        ax.set_ylim(0, 1.05)
        ax.set_title(scene)
        ax.legend(fontsize=7)
        ax.grid(axis="y", alpha=0.3)
    for ax in axes[::2]:
        ax.set_ylabel("share of seeds")
    return fig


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


def run_figures(run: pd.Series, uri: str | None = None) -> tuple[Figure, Figure]:
    """A run's path figure (every round over the scene) and behaviour-path probability
    evolution, recomputed from its trajectory artifacts and ``paths/*`` metrics with
    :mod:`hcnm_lab.figures`."""
    from hcnm_lab.figures import path_figure, probability_figure

    rid = str(run["run_id"])
    cr = run["converged_round"]
    cr = math.inf if cr is None or math.isnan(float(cr)) else float(cr)
    ph = run.get("phase") or ""
    phase = "" if not ph else " (transfer)" if ph == run["scene"] else f" (transfer: {ph})"
    title = (f"{label(run['learner'])}, {run['scene']}{phase}, seed {int(run['seed'])}: "
             f"converged round {fmt_round(cr, _mr(run))}")
    scene = run_scene(rid, uri)
    tr = trajectories(rid, uri)
    labels = [f"{'eval' if t.evaluation else 'round'} {t.step}" for t in tr]
    paths = path_figure(scene, [t.table for t in tr], labels=labels,
                        evaluation=[t.evaluation for t in tr], title=title)
    rounds, hist = path_history(rid, uri)
    probs = probability_figure(hist, rounds=rounds, title=title)
    return paths, probs


def _mr(run: pd.Series) -> int | None:
    v = run.get("max_rounds")
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else int(v)


# -- the whole report --------------------------------------------------------------------
@dataclass
class Analysis:
    """Everything the report shows, as data."""

    runs: pd.DataFrame
    summary: pd.DataFrame
    claims: list[ClaimResult]
    comparisons: pd.DataFrame
    transfer: pd.DataFrame = field(default_factory=pd.DataFrame)
    figures: dict[str, Path] = field(default_factory=dict)
    representatives: pd.DataFrame | None = None
    problems: list[str] = field(default_factory=list)
    sections: list[Section] = field(default_factory=list)


def analyse(runs: pd.DataFrame) -> Analysis:
    """Summary, claims and comparisons of ``runs`` (no files written)."""
    return Analysis(runs, summarize(runs), claims(runs), comparisons(runs),
                    transfer_comparison(runs))


def claims_frame(results: Sequence[ClaimResult]) -> pd.DataFrame:
    """The claims as a table (one row per claim)."""
    return pd.DataFrame([asdict(c) for c in results])


def write_figures(a: Analysis, out: Path, uri: str | None = None,
                  log: Callable[[str], None] | None = None) -> dict[str, Path]:
    """The study's PNGs into ``out``; per learner and scene, its representative seed's
    path and probability figures. Returns name -> path; problems go to ``a.problems``."""
    out.mkdir(parents=True, exist_ok=True)
    made: dict[str, Path] = {}

    def save(name: str, fig: Figure) -> None:
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110)
        made[name] = path

    save("convergence_time", fig_convergence_time(a.runs))
    save("success_rate", fig_success_rate(a.summary))
    save("converged_rounds", fig_converged_rounds(a.runs))
    reps = []
    groups = [(sc, le, None) for sc in scenes_of(study(a.runs))
              for le in learners_of(study(a.runs))]
    transfer = a.runs[a.runs["phase"] != ""] if (a.runs["phase"] == "").any() else \
        a.runs.iloc[0:0]
    groups += [(sc, le, ph) for sc, le, ph in transfer[["scene", "learner", "phase"]]
               .drop_duplicates().itertuples(index=False)]
    for scene, le, phase in groups:
        g = _group(study(a.runs), scene, le) if phase is None else \
            _group(a.runs, scene, le, phase)
        if g.empty:
            continue
        run = representative(g)
        key = f"{scene}_{le}" + (f"_{phase.replace('/', '-')}" if phase else "")
        reps.append({"key": key, "scene": scene, "learner": le, "phase": phase or "",
                     "seed": int(run["seed"]), "run_id": run["run_id"],
                     "converged_round": run["converged_round"]})
        try:
            paths, probs = run_figures(run, uri)
        except Exception as e:  # one run's artifacts must not sink the report
            a.problems.append(f"figures of {le} {scene} seed {int(run['seed'])} "
                              f"(run {run['run_id']}): {type(e).__name__}: {e}")
            continue
        save(f"paths_{key}", paths)
        save(f"probabilities_{key}", probs)
        if log:
            log(f"figures of {le} {scene} seed {int(run['seed'])}")
    a.representatives = pd.DataFrame(reps)
    a.figures = made
    return made


def report_markdown(a: Analysis) -> str:
    """``report.md``: provenance, method, claims, summary, comparisons, figures."""
    r = a.runs
    at = r.attrs
    lines = [f"# HCNM Lab: the comparison ({', '.join(at.get('experiments', [at.get('experiment', '')]))})",
             "",
             f"- Store: `{at.get('uri', '')}`; sweeps: {', '.join(at.get('sweeps') or []) or 'none tagged'}",
             f"- Runs used: {len(r)} finished (one per scene, learner and seed); "
             f"not finished and left out: {at.get('n_not_finished', 0)}; runs of another "
             f"configuration left out: {at.get('n_other_config', 0)}; older duplicates of "
             f"a seed left out: {at.get('n_duplicates', 0)}",
             f"- Code: {_commits(r)}",
             f"- Seeds per group: {', '.join(sorted({str(n) for n in a.summary['runs']}))}; "
             f"max_rounds: {', '.join(sorted({str(v) for v in a.summary['max_rounds']}))}",
             *_few_seeds(a.summary),
             "",
             "## How to read this",
             "",
             "A run is one seed. It *succeeds* when it converges, i.e. some learning round "
             "reaches the goal with zero collisions, within `max_rounds` (SPEC 6). Every "
             "interval is a 95% interval over seeds, never over rounds: Wilson for a "
             "success rate; Newcombe's hybrid score interval (built from the two Wilson "
             "intervals) for a difference of success rates; a seeded percentile bootstrap "
             f"({stats.N_RESAMPLES:,} resamples) for means and medians; for \"converges "
             "sooner\" the probability that a random seed of one learner beats a random "
             "seed of the other (ties count half; a run that never converged ranks last), "
             "with a bootstrap interval. Convergence times are means over the seeds that "
             "converged (n given).",
             "",
             "Verdicts follow the intervals. A comparison (\"A better than B\") **holds** "
             "when the whole interval of the improvement is above no-difference, **does "
             "not hold** when none of it is, and otherwise we **cannot tell**. A point "
             "value (\"3 rounds\") holds when the whole interval lies within the paper's "
             f"value +- a band ({TOLERANCE['rounds']:g} round; "
             f"{TOLERANCE['share'] * 100:.0f} points for shares; "
             f"{TOLERANCE['time_rel']:.0%} for times), does not hold when the whole "
             "interval lies outside the band, and otherwise we cannot tell.",
             "",
             "## The paper's claims",
             "",
             claims_markdown(a.claims),
             "",
             "## Per scene and learner",
             "",
             summary_markdown(a.summary),
             "## HCNM against the baselines",
             "",
             comparisons_markdown(a.comparisons),
             transfer_markdown(a.transfer),
             heldout_markdown(a.summary),
             "## Figures",
             ""]
    captions = {
        "convergence_time": "Convergence time per learner (Figs. 11, 13)",
        "success_rate": "Success rate per learner and scene",
        "converged_rounds": "Converged-round distributions",
    }
    for name, cap in captions.items():
        if name in a.figures:
            lines += [f"### {cap}", "", f"![{cap}]({a.figures[name].name})", ""]
    if a.representatives is not None and len(a.representatives):
        lines += ["### Representative seeds", "",
                  "Per scene and learner, the seed whose converged round is closest to the "
                  "group's median (then its convergence time, then the lowest seed): its "
                  "paths over the scene (every round; evaluation in black; collisions as "
                  "red crosses, drawn where the robot was put back) and the Eq. 4 "
                  "behaviour-path probabilities of each sub-task's most visited state by "
                  "round (Figs. 5, 6, 8, 9). The state is the most visited one of the run "
                  "up to that round (it is written above each panel), so it seldom "
                  "changes; when it does, a jump is a change of state, not of learning. "
                  "HRLM has no operant probabilities: its curves are the "
                  "epsilon-greedy action probabilities of its Q-table, which jump between 0 "
                  "and 1 whenever the greedy action changes.", ""]
        for _, rep in a.representatives.iterrows():
            key = rep["key"]
            mr = _max_rounds(_group(r, rep["scene"], rep["learner"]))
            cr = fmt_round(math.inf if math.isnan(rep["converged_round"])
                           else rep["converged_round"], mr)
            ph = f" (transfer phase {rep['phase']})" if rep["phase"] else ""
            lines.append(f"- {rep['scene']}{ph}, {label(rep['learner'])}: seed {rep['seed']} "
                         f"(converged round {cr}), run `{rep['run_id']}`")
            for kind in ("paths", "probabilities"):
                if f"{kind}_{key}" in a.figures:
                    lines.append(f"  ![{kind} {key}]({kind}_{key}.png)")
        lines.append("")
    problems = list(at.get("problems", [])) + a.problems
    if problems:
        lines[lines.index("## How to read this"):lines.index("## How to read this")] = [
            "## Provenance warnings", "",
            "Read these first: the runs below do not all come from one configuration.", "",
            *[f"- {p}" for p in problems], ""]
    return "\n".join(lines)


def _commits(runs: pd.DataFrame) -> str:
    pairs = runs.groupby(["git_commit", "git_dirty"]).size()
    if pairs.empty:
        return "not recorded"
    return "; ".join(f"`{c[:10] or '?'}`{' (uncommitted changes)' if d == 'true' else ''}: "
                     f"{n} runs" for (c, d), n in pairs.items())


def _few_seeds(summary: pd.DataFrame) -> list[str]:
    few = summary[summary["runs"] < 10]
    if few.empty:
        return []
    return [f"- **Few seeds**: {len(few)} of {len(summary)} groups have fewer than 10 "
            "seeds; with so few the percentile bootstrap is too narrow and the verdicts "
            "below are weak evidence either way."]


def load(experiments: Sequence[str] | str, uri: str | None = None,
         sweep: str | None = None) -> pd.DataFrame:
    """:func:`hcnm_lab.report.runs.load_runs` for one or more experiments, concatenated."""
    names = [experiments] if isinstance(experiments, str) else list(experiments)
    frames = [load_runs(n, uri, sweep, latest_only=False) for n in names]
    runs = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    attrs = dict(frames[0].attrs)
    attrs["experiments"] = names
    for k in ("n_found", "n_not_finished"):
        attrs[k] = sum(f.attrs.get(k, 0) for f in frames)
    attrs["sweeps"] = sorted({s for f in frames for s in f.attrs.get("sweeps", [])})
    runs.attrs = attrs
    from hcnm_lab.seedsets import check_report_seeds

    try:
        check_report_seeds(int(v) for v in runs["seed"].dropna())
    except UserError as e:
        raise ReportError(str(e)) from None
    return consistent(runs)


def write_report(experiments: Sequence[str] | str, out: str | Path, uri: str | None = None,
                 sweep: str | None = None, figures: bool = True,
                 log: Callable[[str], None] | None = None) -> Analysis:
    """Read the runs, analyse them and write ``summary.csv``, ``claims.csv``,
    ``comparisons.csv``, ``runs.csv``, the PNGs and ``report.md`` into ``out``; then
    every registered report section (:mod:`hcnm_lab.report.sections`, plugins loaded
    first) appends its own.

    Raises:
        ReportError: No such store, experiment or sweep, or no finished runs.
    """
    runs = load(experiments, uri, sweep)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    a = analyse(runs)
    a.summary.to_csv(out / "summary.csv", index=False)
    claims_frame(a.claims).to_csv(out / "claims.csv", index=False)
    a.comparisons.to_csv(out / "comparisons.csv", index=False)
    runs.to_csv(out / "runs.csv", index=False)
    if figures:
        write_figures(a, out, runs.attrs.get("uri"), log)
    ctx = SectionContext(runs.attrs.get("uri"), list(runs.attrs.get("experiments", [])),
                         figures)
    extra, failed = run_sections(runs, out, ctx)
    a.problems += failed
    a.sections = extra
    text = report_markdown(a)
    if extra:
        text = text.rstrip("\n") + "\n\n" + sections_markdown(extra, out)
    (out / "report.md").write_text(text)
    return a
