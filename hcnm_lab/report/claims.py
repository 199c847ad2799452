"""The paper's claims (docs/model.md §7, and Fig. 11's HCNM-vs-single convergence time) as
data, and the one evaluator that measures them.

A claim is a :class:`Claim`: what the paper says and its number, the scene, the learners
compared (the first against the second) and the *measure*, a name in :data:`MEASURES`
that says how the runs are compared and which interval the verdict follows. A new claim
is a few lines of data in :data:`CLAIMS`; a new way of comparing is one function in
:data:`MEASURES`. :func:`claims` evaluates every claim on a table of runs
(:func:`hcnm_lab.report.runs.load_runs`); a claim whose runs are missing is reported as
not measured, never guessed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import pandas as pd

from hcnm_lab.report import stats
from hcnm_lab.report.format import fmt_pct_ci, fmt_pts, fmt_round, fmt_time
from hcnm_lab.report.stats import Interval
from hcnm_lab.report.tables import (
    converged_rounds,
    convergence_times,
    group,
    label,
    max_rounds_of,
    study,
    transfer_runs,
)

#: Bands for point claims: a claim "x = v" holds when the whole 95% interval lies in
#: v +- tolerance. Rounds are counted in whole rounds; rates and shares in absolute
#: points; times relative to the paper's value.
TOLERANCE = {"rounds": 1.0, "share": 0.10, "time_rel": 0.25}


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, as data.

    Attributes:
        id: Short name (the ``claims.csv`` key).
        claim: What the paper says, in words.
        paper: The paper's number as the paper gives it (``"3 rounds"``).
        scene: The scene it is measured in.
        measure: How it is measured: a name in :data:`MEASURES`.
        learners: The learners compared, the claimed-better one first.
        target: The number the verdict compares with (the paper's value for a point
            claim, no-difference for a comparison).
        tolerance: The band around ``target`` of a point claim.
        paper_rates: The paper's success rate of each learner (noted beside the
            measured ones).
        runs: ``study`` (runs without a phase) or ``transfer`` (the transfer
            experiment's dynamic phase, else the dynamic scene from scratch).
        note: Added to the measurement's own note.
    """

    id: str
    claim: str
    paper: str
    scene: str
    measure: str
    learners: tuple[str, ...] = ("hcnm",)
    target: float = math.nan
    tolerance: float = 0.0
    paper_rates: tuple[float, ...] = ()
    runs: str = "study"
    note: str = ""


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


@dataclass
class Measured:
    """What a measure found: the text shown, how it was found, the verdict's kind and
    interval, and a note."""

    measured: str
    basis: str
    kind: str
    iv: Interval
    note: str = ""


#: The paper's claims, in the order the report lists them.
CLAIMS: list[Claim] = [
    # Figs. 5-6: HCNM converges in 3 rounds in the static scene.
    Claim("static_rounds", "HCNM, static scene: rounds to converge", "3 rounds", "static",
          "median_rounds", target=3.0, tolerance=TOLERANCE["rounds"]),
    # Figs. 8-9: with the dynamic obstacle added and lambda = 0.95, 4 rounds.
    Claim("dynamic_rounds", "HCNM with a dynamic obstacle, lambda 0.95: rounds to converge",
          "4 rounds", "dynamic", "median_rounds", target=4.0,
          tolerance=TOLERANCE["rounds"], runs="transfer"),
    # Sec. 4.2.2: success over 20 runs, hierarchical 94% vs single 80% (Fig. 10 scene).
    Claim("success_hcnm_cnm", "success rate over 20 runs: hierarchical vs single",
          "94% vs 80% (+14 points)", "mixed", "success_difference", ("hcnm", "cnm"),
          target=0.0, paper_rates=(0.94, 0.80)),
    # Fig. 13 / abstract: HCNM converges in 25 s, 86.5% (160 s) sooner than HRLM.
    Claim("time_hcnm_hrlm", "convergence time: HCNM sooner than HRLM", "25 s vs 185 s",
          "utrap", "p_sooner", ("hcnm", "hrlm"), target=0.5),
    Claim("time_reduction", "convergence time HCNM vs HRLM: reduction", "86.5% lower",
          "utrap", "time_reduction", ("hcnm", "hrlm"), target=0.865,
          tolerance=TOLERANCE["share"]),
    Claim("time_hcnm", "convergence time HCNM", "25 s", "utrap", "mean_time",
          ("hcnm", "hrlm"), target=25.0, tolerance=25.0 * TOLERANCE["time_rel"]),
    # Fig. 11: the single structure converges much more slowly than the hierarchy.
    Claim("time_hcnm_cnm", "convergence time: HCNM sooner than single CNM (Fig. 11)",
          "single structure much slower (Fig. 11)", "mixed", "p_sooner", ("hcnm", "cnm"),
          target=0.5),
    # Fig. 18: robotic fish, simulated vs physical navigation error.
    Claim("fish_error", "robotic fish (3 m x 2 m pond): navigation error simulated < "
          "physical", "sim < physical (Fig. 18)", "fishpond", "not_measured", (),
          note="needs the physical robotic fish; not part of this study"),
]


# -- the measures ------------------------------------------------------------------------
def _median_rounds(c: Claim, groups: Sequence[pd.DataFrame], ctx: dict[str, Any]) -> Measured:
    """Median converged round over seeds, bootstrap 95%, near the paper's rounds."""
    (g,) = groups
    iv = stats.bootstrap(converged_rounds(g), "median", keep_inf=True)
    k = int((g["success"] == 1).sum())
    mr = max_rounds_of(g)
    measured = (f"median {fmt_round(iv.est, mr)} [{fmt_round(iv.lo, mr)}, "
                f"{fmt_round(iv.hi, mr)}]; {k} of {len(g)} seeds converged")
    # "never converged" is censored at max_rounds: it says "at least max_rounds + 1", not
    # "infinitely many", so a censored lower bound enters the verdict as max_rounds + 1.
    # (With max_rounds = 4 and the paper's 4 +- 1, a median beyond 4 cannot rule out 5.)
    if mr is not None and math.isinf(iv.lo):
        iv = Interval(iv.est, float(mr + 1), iv.hi, iv.n)
    return Measured(measured, "median converged round over seeds (never converged = beyond "
                    "max_rounds, at least max_rounds + 1), bootstrap 95%", "near", iv,
                    ctx.get("how", ""))


def _success_difference(c: Claim, groups: Sequence[pd.DataFrame],
                        ctx: dict[str, Any]) -> Measured:
    """Difference of success rates, Newcombe 95%; holds above no-difference."""
    a, b = groups
    ka, kb = int((a["success"] == 1).sum()), int((b["success"] == 1).sum())
    wa, wb = stats.wilson(ka, len(a)), stats.wilson(kb, len(b))
    d = stats.newcombe_difference(ka, len(a), kb, len(b))
    measured = (f"{fmt_pct_ci(wa)} vs {fmt_pct_ci(wb)} (Wilson); difference "
                f"{fmt_pts(d.est)} [{fmt_pts(d.lo)}, {fmt_pts(d.hi)}]")
    pa, pb = c.paper_rates
    note = (f"{ka}/{len(a)} vs {kb}/{len(b)} seeds; paper's {pa:.0%} "
            f"{'inside' if wa.contains(pa) else 'outside'} the {label(c.learners[0])} "
            f"interval, {pb:.0%} {'inside' if wb.contains(pb) else 'outside'} the "
            f"{label(c.learners[1]).replace(' ', '-')} interval")
    return Measured(measured, f"difference of success rates ({label(c.learners[0])} - "
                    f"{_short(c.learners[1])}), Newcombe 95%, over seeds; holds if above 0",
                    "above", d, note)


def _p_sooner(c: Claim, groups: Sequence[pd.DataFrame], ctx: dict[str, Any]) -> Measured:
    """P(a random seed of the first converges sooner than one of the second)."""
    a, b = groups
    p = stats.prob_improvement(convergence_times(a, True), convergence_times(b, True))
    first, second = label(c.learners[0]), label(c.learners[1]).replace(" ", "-")
    return Measured(f"P({first} sooner) {p.est:.2f} [{p.lo:.2f}, {p.hi:.2f}]; mean "
                    f"{fmt_time(a)} vs {fmt_time(b)}",
                    f"probability a {first} seed converges sooner than a {second} seed "
                    f"(never = last), bootstrap 95%; holds if above 0.5", "above", p)


def _time_reduction(c: Claim, groups: Sequence[pd.DataFrame],
                    ctx: dict[str, Any]) -> Measured:
    """1 - mean(first) / mean(second) over converged seeds, near the paper's share."""
    a, b = groups
    r = stats.relative_reduction(convergence_times(a), convergence_times(b))
    na, nb = len(convergence_times(a)), len(convergence_times(b))
    first, second = label(c.learners[0]), label(c.learners[1])
    if r.defined:
        measured = f"{r.est:.0%} [{r.lo:.0%}, {r.hi:.0%}]"
    elif na == 0 or nb == 0:
        measured = f"undefined: {first if na == 0 else second} never converged"
    else:  # one converged seed on a side: an estimate, no interval over seeds
        measured = (f"{r.est:.0%}, no interval: {first if na == 1 else second} converged "
                    "in one seed only")
    return Measured(measured, f"1 - mean({first}) / mean({second}) over converged seeds "
                    f"(n={na} vs {nb}), bootstrap 95%; band +-{c.tolerance:.0%}", "near", r)


def _mean_time(c: Claim, groups: Sequence[pd.DataFrame], ctx: dict[str, Any]) -> Measured:
    """Mean convergence time of the first learner, near the paper's seconds."""
    a = groups[0]
    note = ("docs/model.md §6 counts simulated time from the start of round 1 to the end of the "
            "converged round")
    floor = _shortest_round_s(a, ctx.get("uri"))
    if not math.isnan(floor):
        note += f"; the shortest path alone takes {floor:.0f} s at the robot's speed"
    return Measured(fmt_time(a), f"mean over converged seeds, bootstrap 95%; band "
                    f"+-{c.tolerance / c.target:.0%}", "near",
                    stats.bootstrap(convergence_times(a), "mean"), note)


def _not_measured(c: Claim, groups: Sequence[pd.DataFrame],
                  ctx: dict[str, Any]) -> Measured:
    """A claim this study cannot measure."""
    return Measured("not measured", "", "none", stats.NAN)


#: Measure name -> function(claim, one group of runs per learner, context) -> Measured.
MEASURES: dict[str, Callable[[Claim, Sequence[pd.DataFrame], dict[str, Any]], Measured]] = {
    "median_rounds": _median_rounds,
    "success_difference": _success_difference,
    "p_sooner": _p_sooner,
    "time_reduction": _time_reduction,
    "mean_time": _mean_time,
    "not_measured": _not_measured,
}


def _short(learner: str) -> str:
    """``single`` for the single CNM (as the paper says it), else the label."""
    return "single" if learner == "cnm" else label(learner)


def _shortest_round_s(g: pd.DataFrame, uri: str | None) -> float:
    """Seconds one round takes along the shortest collision-free path at ``robot.speed``
    (a lower bound on any convergence time), from one run's logged config."""
    try:
        from hcnm_lab.planning import shortest_path_length
        from hcnm_lab.report.runs import run_config, run_scene

        rid = str(g["run_id"].iloc[0])
        cfg = run_config(rid, uri)
        robot = cfg.get("robot") or {}
        inflate = float(robot.get("radius", 0.25)) + float(robot.get("d_s", 0.1))
        length = shortest_path_length(run_scene(rid, uri, cfg), inflate)
        return length / float(robot.get("speed", 0.2))
    except Exception:  # a lower bound for a note only: never fail the report over it
        return math.nan


# -- the evaluator -----------------------------------------------------------------------
def _verdict(kind: str, iv: Interval, target: float, tol: float) -> str:
    if kind == "above":
        return stats.verdict_above(iv, target)
    if kind == "near":
        return stats.verdict_near(iv, target, tol)
    return stats.CANNOT_TELL


def _groups(c: Claim, runs: pd.DataFrame, ctx: dict[str, Any]) -> list[pd.DataFrame]:
    """The runs of each of the claim's learners in its scene."""
    if c.runs == "transfer":
        g, ctx["how"] = transfer_runs(runs)
        lam = sorted({float(v) for v in g["cooling"].dropna()})
        lam_s = "/".join(f"{v:g}" for v in lam) or "unknown"
        ctx["how"] += f"; cooling lambda logged: {lam_s}"
        if lam and lam != [0.95]:
            ctx["how"] += " (the paper's is 0.95)"
        return [g]
    return [group(study(runs), c.scene, le) for le in c.learners]


def evaluate(c: Claim, runs: pd.DataFrame) -> ClaimResult:
    """Measure claim ``c`` on ``runs`` and give its verdict."""
    ctx: dict[str, Any] = {"uri": runs.attrs.get("uri")}
    groups = _groups(c, runs, ctx)
    if any(g.empty for g in groups):
        names = " and ".join(label(le) for le in c.learners)
        m = Measured(f"no runs of {names} in {c.scene}", "", "none", stats.NAN,
                     "not measured in this experiment")
    else:
        m = MEASURES[c.measure](c, groups, ctx)
    note = "; ".join(x for x in (m.note, c.note) if x)
    target = c.target if m.kind != "none" else math.nan
    tol = c.tolerance if m.kind != "none" else 0.0
    return ClaimResult(c.id, c.claim, c.paper, c.scene, m.measured, m.basis, m.kind, target,
                       tol, m.iv.est, m.iv.lo, m.iv.hi, m.iv.n,
                       _verdict(m.kind, m.iv, target, tol), note)


def claims(runs: pd.DataFrame, table: Sequence[Claim] = CLAIMS) -> list[ClaimResult]:
    """Every claim of ``table`` measured on ``runs``, with its interval over seeds and a
    verdict that follows it."""
    return [evaluate(c, runs) for c in table]


def claims_frame(results: Sequence[ClaimResult]) -> pd.DataFrame:
    """The claims as a table (one row per claim)."""
    return pd.DataFrame([asdict(c) for c in results])
