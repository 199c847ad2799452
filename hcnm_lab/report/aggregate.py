"""Aggregates across scenes, the way rliable computes them (Agarwal et al. 2021, "Deep RL
at the Edge of the Statistical Precipice"): the interquartile mean (IQM), performance
profiles and the probability of improvement, each with a stratified bootstrap interval.

A learner's scores are one array per scene (a *task* in rliable's words), one value per
run (seed). *Stratified*: a bootstrap resample draws each scene's runs from that scene's
own runs, with replacement, so every resample keeps every scene; the runs of a scene may
be fewer than another's (rliable asks for a full runs x tasks matrix; with one as full
as that, the resample is the one rliable draws). The definitions are rliable 1.2.0's
(``rliable/metrics.py``, ``rliable/library.py``):

- IQM: the 25% trimmed mean of every run's score pooled over the scenes
  (``scipy.stats.trim_mean(scores, 0.25, axis=None)``);
- performance profile at tau: the share of runs, pooled over the scenes, whose score is
  above tau (``score_distributions``);
- probability of improvement P(X > Y): per scene, the probability that a random run of
  X scores above a random run of Y (ties half: Mann-Whitney's U over the pairs), then the
  mean over the scenes; its resample draws X's and Y's runs independently, scene by scene
  (``StratifiedIndependentBootstrap``).

rliable itself installs with the pinned versions but does not import: its dependency
``arch`` (``>= 5.3.1, < 8``; 7.2.0 resolved) fails on pandas 3 (``deprecate_kwarg()
missing 1 required positional argument``). Hence these few functions, tested against
rliable's numbers on worked examples (tests/test_report_aggregate.py). Percentile
intervals, seeded numpy, as the rest of :mod:`hcnm_lab.report.stats`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd
from scipy.stats import trim_mean

from hcnm_lab.report import stats
from hcnm_lab.report.format import fmt_ci
from hcnm_lab.report.stats import LEVEL, N_RESAMPLES, NAN, Interval, _bounds
from hcnm_lab.report.tables import (
    HELDOUT_PREFIX,
    SCENES,
    group,
    label,
    learners_of,
    scenes_of,
    study,
)

#: One learner's scores: one array of run scores per scene.
Scores = Sequence[Sequence[float] | np.ndarray]


def _tasks(scores: Scores) -> list[np.ndarray]:
    """Each scene's scores as a float array, NaN dropped; scenes left empty are left out."""
    out = [np.asarray(s, dtype=float).ravel() for s in scores]
    out = [s[~np.isnan(s)] for s in out]
    return [s for s in out if len(s)]


def iqm(scores: Scores) -> float:
    """The interquartile mean of every run's score pooled over the scenes; NaN if none."""
    pooled = np.concatenate(_tasks(scores) or [np.empty(0)])
    return float(trim_mean(pooled, 0.25)) if len(pooled) else math.nan


def mean(scores: Scores) -> float:
    """The mean over the scenes of each scene's mean score (rliable's ``aggregate_mean``;
    every scene weighs the same)."""
    tasks = _tasks(scores)
    return float(np.mean([t.mean() for t in tasks])) if tasks else math.nan


def profile(scores: Scores, taus: Sequence[float] | np.ndarray) -> np.ndarray:
    """The performance profile at each tau: the share of runs, pooled over the scenes,
    whose score is above tau."""
    pooled = np.concatenate(_tasks(scores) or [np.empty(0)])
    taus = np.asarray(taus, dtype=float)
    if not len(pooled):
        return np.full(len(taus), math.nan)
    return (pooled[None, :] > taus[:, None]).mean(axis=1)


def _codes(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """``x`` and ``y`` as integer codes of their values' order (equal values share one),
    and how many codes there are."""
    values, codes = np.unique(np.concatenate([x, y]), return_inverse=True)
    return codes[:len(x)], codes[len(x):], len(values)


def _superiority(x: np.ndarray, y: np.ndarray) -> float:
    """P(a random x > a random y), ties half (Mann-Whitney's U over the pairs)."""
    xc, yc, k = _codes(x, y)
    return float(_superiorities(xc[None, :], yc[None, :], k)[0])


def _superiorities(xc: np.ndarray, yc: np.ndarray, k: int) -> np.ndarray:
    """:func:`_superiority` of each row of codes ``xc`` (R, n) against the same row of
    ``yc`` (R, m), ``k`` codes, at once: per row, how many y fall below each x and how
    many equal it (counts, no floats)."""
    rows, n = xc.shape
    m = yc.shape[1]
    offset = (np.arange(rows) * k)[:, None]
    hist = np.bincount((yc + offset).ravel(), minlength=rows * k).reshape(rows, k)
    below = np.cumsum(hist, axis=1) - hist  # per row and code: how many y are below it
    r = np.arange(rows)[:, None]
    return (below[r, xc] + 0.5 * hist[r, xc]).sum(axis=1) / (n * m)


def prob_improvement(x: Scores, y: Scores) -> float:
    """P(X > Y): per scene, P(a random run of X scores above one of Y), ties half; the
    mean over the scenes both have runs in (``x`` and ``y`` list the same scenes)."""
    pairs = _pairs(x, y)
    return float(np.mean([_superiority(a, b) for a, b in pairs])) if pairs else math.nan


def _pairs(x: Scores, y: Scores) -> list[tuple[np.ndarray, np.ndarray]]:
    """The scenes both learners have runs in: (x's scores, y's scores) each."""
    return [(a, b) for a, b in zip(_clean_each(x), _clean_each(y), strict=True)
            if len(a) and len(b)]


def _clean_each(scores: Scores) -> list[np.ndarray]:
    """Each scene's scores, NaN dropped, keeping the empty scenes in their place."""
    out = [np.asarray(s, dtype=float).ravel() for s in scores]
    return [s[~np.isnan(s)] for s in out]


def _resample(tasks: list[np.ndarray], rng: np.random.Generator,
              n_resamples: int) -> list[np.ndarray]:
    """Per scene, ``n_resamples`` resamples of its runs: (n_resamples, runs) arrays."""
    return [t[rng.integers(0, len(t), size=(n_resamples, len(t)))] if len(t) else
            np.empty((n_resamples, 0)) for t in tasks]


#: The statistics :func:`interval` computes on every resample at once: (n_resamples, runs)
#: arrays, one per scene -> (n_resamples,).
_VECTORIZED: dict[str, Callable[[list[np.ndarray]], np.ndarray]] = {
    "iqm": lambda b: trim_mean(np.concatenate(b, axis=1), 0.25, axis=1),
    "mean": lambda b: np.mean([t.mean(axis=1) for t in b], axis=0),
}
_POINT = {"iqm": iqm, "mean": mean}


def interval(scores: Scores, stat: str = "iqm", level: float = LEVEL,
             n_resamples: int = N_RESAMPLES, seed: int = 0) -> Interval:
    """``stat`` (``"iqm"`` or ``"mean"``) of ``scores`` with its stratified percentile
    bootstrap interval; ``n`` is the number of runs over every scene. NaN bounds with
    fewer than two runs in every scene."""
    if stat not in _POINT:
        raise ValueError(f"unknown statistic {stat!r}; known: {', '.join(_POINT)}")
    tasks = _tasks(scores)
    if not tasks:
        return NAN
    n = sum(len(t) for t in tasks)
    est = _POINT[stat](tasks)
    if all(len(t) < 2 for t in tasks):
        return Interval(est, math.nan, math.nan, n)
    boots = _resample(tasks, np.random.default_rng(seed), n_resamples)
    lo, hi = _bounds(np.asarray(_VECTORIZED[stat](boots), dtype=float), level)
    return Interval(est, lo, hi, n)


def profile_band(scores: Scores, taus: Sequence[float] | np.ndarray, level: float = LEVEL,
                 n_resamples: int = 2_000, seed: int = 0
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The performance profile at ``taus`` with its pointwise stratified bootstrap band
    (rliable's default of 2,000 resamples): (profile, lower, upper)."""
    tasks = _tasks(scores)
    taus = np.asarray(taus, dtype=float)
    est = profile(tasks, taus)
    if not tasks or all(len(t) < 2 for t in tasks):
        return est, np.full(len(taus), math.nan), np.full(len(taus), math.nan)
    boots = np.concatenate(_resample(tasks, np.random.default_rng(seed), n_resamples),
                           axis=1)  # (n_resamples, every run)
    shares = (boots[:, :, None] > taus[None, None, :]).mean(axis=1)  # (n_resamples, taus)
    alpha = (1 - level) / 2
    lo, hi = np.quantile(shares, [alpha, 1 - alpha], axis=0, method="inverted_cdf")
    return est, lo, hi


def prob_improvement_interval(x: Scores, y: Scores, level: float = LEVEL,
                              n_resamples: int = N_RESAMPLES, seed: int = 0) -> Interval:
    """:func:`prob_improvement` with its interval: X's and Y's runs resampled
    independently within each scene. ``n``: the scenes both have runs in."""
    pairs = _pairs(x, y)
    if not pairs:
        return NAN
    est = prob_improvement(x, y)
    if all(len(a) < 2 and len(b) < 2 for a, b in pairs):
        return Interval(est, math.nan, math.nan, len(pairs))
    rng = np.random.default_rng(seed)
    per_scene = []
    for a, b in pairs:
        ac, bc, k = _codes(a, b)
        per_scene.append(_superiorities(ac[rng.integers(0, len(a), size=(n_resamples, len(a)))],
                                        bc[rng.integers(0, len(b), size=(n_resamples, len(b)))],
                                        k))
    lo, hi = _bounds(np.mean(per_scene, axis=0), level)
    return Interval(est, lo, hi, len(pairs))


# -- the report's tables: learners over a set of scenes ----------------------------------
#: The per-run scores the aggregates are of: report column -> what the tables call it.
MEASURES = {"eval_spl": "SPL", "success": "converged share"}
#: The scene sets: the paper's four, and the held-out ones (``heldout_*``).
PAPER_SET, HELDOUT_SET = "paper scenes", "held-out scenes"


def scene_sets(runs: pd.DataFrame) -> dict[str, list[str]]:
    """The scene sets ``runs`` has scenes of, each with its scenes in display order."""
    scenes = scenes_of(runs)
    sets = {PAPER_SET: [s for s in scenes if s in SCENES],
            HELDOUT_SET: [s for s in scenes if s.startswith(HELDOUT_PREFIX)]}
    return {name: s for name, s in sets.items() if s}


def scores_of(runs: pd.DataFrame, learner: str, scenes: Sequence[str],
              measure: str) -> list[np.ndarray]:
    """``learner``'s per-run ``measure`` in each of ``scenes`` (NaN left in: dropped by
    the statistics; a column the runs did not store gives NaN)."""
    out = []
    for scene in scenes:
        g = group(runs, scene, learner)
        out.append(g[measure].to_numpy(dtype=float) if measure in g
                   else np.full(len(g), math.nan))
    return out


def across_scenes(runs: pd.DataFrame) -> pd.DataFrame:
    """Per scene set, learner and measure (:data:`MEASURES`): the IQM and the mean over
    scenes with stratified bootstrap 95% intervals. Columns: ``set``, ``learner``,
    ``measure``, ``scenes``, ``runs``, ``iqm``, ``iqm_lo``, ``iqm_hi``, ``mean``,
    ``mean_lo``, ``mean_hi``. Rows without a single measured run are left out."""
    runs = study(runs)
    rows = []
    for name, scenes in scene_sets(runs).items():
        for learner in learners_of(runs):
            for col, measure in MEASURES.items():
                sc = scores_of(runs, learner, scenes, col)
                q, m = interval(sc, "iqm"), interval(sc, "mean")
                if q.n == 0:
                    continue
                rows.append({"set": name, "learner": learner, "measure": measure,
                             "scenes": len(_tasks(sc)), "runs": q.n, "iqm": q.est,
                             "iqm_lo": q.lo, "iqm_hi": q.hi, "mean": m.est,
                             "mean_lo": m.lo, "mean_hi": m.hi})
    return pd.DataFrame(rows)


def outcome_split(runs: pd.DataFrame) -> pd.DataFrame:
    """Per scene set and learner, the evaluation round's outcome split (success,
    collision, timeout: docs/metrics.md) and this project's reached-goal share, each the
    mean over the set's scenes of the scene's mean over seeds (every scene weighs the
    same). Columns: ``set``, ``learner``, ``scenes``, ``success``, ``collision``,
    ``timeout``, ``reached``; empty if no run stored the outcomes."""
    runs = study(runs)
    cols = {"success": "eval_outcome_success", "collision": "eval_outcome_collision",
            "timeout": "eval_outcome_timeout", "reached": "eval_success"}
    if any(c not in runs for c in cols.values()):
        return pd.DataFrame()
    rows = []
    for name, scenes in scene_sets(runs).items():
        for learner in learners_of(runs):
            row: dict[str, object] = {"set": name, "learner": learner}
            for key, col in cols.items():
                row[key] = mean(scores_of(runs, learner, scenes, col))
            row["scenes"] = len(_tasks(scores_of(runs, learner, scenes, cols["success"])))
            if row["scenes"]:
                rows.append(row)
    return pd.DataFrame(rows)


def improvements(runs: pd.DataFrame) -> pd.DataFrame:
    """Per scene set and measure, P(X > Y) for every pair of learners (X before Y in
    display order) with its stratified bootstrap 95% interval. Columns: ``set``,
    ``measure``, ``x``, ``y``, ``scenes``, ``p``, ``lo``, ``hi``."""
    runs = study(runs)
    learners = learners_of(runs)
    rows = []
    for name, scenes in scene_sets(runs).items():
        for col, measure in MEASURES.items():
            for i, x in enumerate(learners):
                for y in learners[i + 1:]:
                    iv = prob_improvement_interval(scores_of(runs, x, scenes, col),
                                                   scores_of(runs, y, scenes, col))
                    if iv.n == 0:
                        continue
                    rows.append({"set": name, "measure": measure, "x": x, "y": y,
                                 "scenes": iv.n, "p": iv.est, "lo": iv.lo, "hi": iv.hi})
    return pd.DataFrame(rows)


# -- as Markdown ----------------------------------------------------------------------
def aggregates_markdown(across: pd.DataFrame, improvements: pd.DataFrame,
                        outcomes: pd.DataFrame | None = None) -> str:
    """The learners over each set of scenes (:mod:`hcnm_lab.report.aggregate`): IQM and
    mean with stratified bootstrap intervals, and the probability of improvement of each
    pair; empty without them."""
    if across.empty:
        return ""
    lines = ["## Across scenes", "",
             "Each learner over the paper's scenes and over the held-out ones, the way "
             "rliable aggregates (Agarwal et al. 2021): every seed's score in every scene "
             "pooled. *IQM*: the mean of the middle 50% of those scores; *mean*: the mean "
             "over scenes of each scene's mean (each scene weighs the same). Intervals are "
             "stratified bootstrap 95% intervals: a resample draws each scene's seeds from "
             "that scene's. SPL is the evaluation round's; *converged share* scores a seed "
             "1 or 0, so its IQM is a clipped rescaling of its mean (the middle half of "
             "0s and 1s): read the mean. P(X > Y): per scene the probability that a random "
             "seed of X scores above one of Y (ties half), averaged over the scenes.", "",
             "| scenes | learner | measure | IQM [95%] | mean [95%] | scenes, seeds |",
             "|---|---|---|---|---|---|"]
    for _, r in across.iterrows():
        lines.append(f"| {r['set']} | {label(r['learner'])} | {r['measure']} | "
                     f"{fmt_ci(r['iqm'], r['iqm_lo'], r['iqm_hi'], 2)} | "
                     f"{fmt_ci(r['mean'], r['mean_lo'], r['mean_hi'], 2)} | "
                     f"{r['scenes']}, {r['runs']} |")
    if outcomes is not None and not outcomes.empty:
        lines += ["", "The evaluation round's outcome, mean over the scenes: *success* without "
                  "a collision / *collision* / *timeout*, and this project's *reached goal* "
                  "(collisions counted apart).", "",
                  "| scenes | learner | success / collision / timeout | reached goal |",
                  "|---|---|---|---|"]
        for _, r in outcomes.iterrows():
            lines.append(f"| {r['set']} | {label(r['learner'])} | {r['success']:.1%} / "
                         f"{r['collision']:.1%} / {r['timeout']:.1%} | {r['reached']:.1%} |")
    if not improvements.empty:
        lines += ["", "| scenes | measure | X vs Y | P(X > Y) [95%] | verdict |",
                  "|---|---|---|---|---|"]
        for _, r in improvements.iterrows():
            iv = Interval(r["p"], r["lo"], r["hi"])
            verdict = stats.verdict_above(Interval(iv.est - 0.5, iv.lo - 0.5, iv.hi - 0.5))
            lines.append(f"| {r['set']} | {r['measure']} | {label(r['x'])} vs "
                         f"{label(r['y'])} | {fmt_ci(iv.est, iv.lo, iv.hi, 2)} | "
                         f"X better: {verdict} |")
    return "\n".join([*lines, ""])


def power_markdown(runs: pd.DataFrame) -> str:
    """How many seeds: for the seeds per scene and learner, the smallest difference in
    converged share and in SPL a two-sided test at alpha 0.05 detects with 80% power
    (Henderson et al. 2018; Colas et al. 2018). Over the main comparison's runs (the
    transfer phases left out); empty without runs."""
    runs = study(runs)
    if runs.empty:
        return ""
    groups = runs.groupby(["scene", "learner"])
    n = int(groups.size().median())
    p = float(groups["success"].mean().mean())
    a, pw = stats.POWER_ALPHA, stats.POWER
    share = stats.detectable_share_difference(n, p)
    half = stats.detectable_share_difference(n, 0.5)
    spreads = [g.var(ddof=1) for _, g in runs.dropna(subset=["eval_spl"])
               .groupby(["scene", "learner"])["eval_spl"] if len(g) > 1] \
        if "eval_spl" in runs else []
    sd = math.sqrt(float(np.mean(spreads))) if spreads else math.nan
    spl_diff = stats.detectable_mean_difference(n, sd)
    def pts(d: float) -> str:
        return "no difference within 0-100%" if math.isnan(d) else f"{d * 100:.0f} points"
    text = (f"With {n} seeds per scene and learner (the median group), a two-sided test "
            f"at alpha {a:g} has {pw:.0%} power to detect a difference in converged share "
            f"of {pts(share)} from the groups' mean share of {p:.0%} ({pts(half)} from 50%, "
            f"the hardest case; Cohen's h)")
    if not math.isnan(spl_diff):
        text += (f", and a difference in SPL of {spl_diff:.3f} (the spread of a seed's SPL "
                 f"within a group, pooled: {sd:.3f})")
    text += (": smaller true differences may be missed, so a \"cannot tell\" in a scene "
             "is not evidence of no difference (Henderson et al. 2018, Colas et al. 2018).")
    return "## How many seeds\n\n" + text + "\n"


# -- the command line -------------------------------------------------------------------
#: A CSV of runs handed to :func:`main`: ``bench learning --runs-csv`` writes about 200
#: bytes a run, so 64 MB is some 300,000 runs.
RUNS_BOUND = 64 << 20
#: The columns a CSV of runs must have.
REQUIRED = ("scene", "learner", "success")


def read_runs_csv(path: str) -> pd.DataFrame:
    """A CSV of runs (``bench learning --runs-csv``), read within :data:`RUNS_BOUND`.

    Raises:
        UserError: One line naming the file and what is wrong with it.
    """
    import io

    from hcnm_lab.core.errors import UserError
    from hcnm_lab.core.files import Bound, read_text

    text = read_text(path, "", "CSV of runs", Bound(bytes=RUNS_BOUND))
    try:
        runs = pd.read_csv(io.StringIO(text), dtype={c: str for c in ("scene", "learner",
                                                                      "phase")})
    except (ValueError, pd.errors.ParserError) as e:
        raise UserError(f"{path}: not a CSV of runs ({str(e).splitlines()[0][:120]})") from None
    missing = [c for c in REQUIRED if c not in runs]
    if missing:
        raise UserError(f"{path}: no column {', '.join(missing)}; a CSV of runs has one row "
                        "per run with scene, learner, success and eval_spl (python -m "
                        "hcnm_lab.bench learning --runs-csv PATH writes one)")
    runs["phase"] = runs["phase"].fillna("") if "phase" in runs else ""
    for col in ("success", "eval_spl"):
        if col in runs:
            runs[col] = pd.to_numeric(runs[col], errors="coerce")
    return runs


def main(argv: list[str] | None = None) -> int:
    """``python -m hcnm_lab.report.aggregate RUNS.csv [...]``: the learners across scenes
    (IQM, mean, P(X > Y), the power line) of the runs in the CSV files, as Markdown."""
    import argparse

    from hcnm_lab.core.errors import one_line_errors

    p = argparse.ArgumentParser(prog="python -m hcnm_lab.report.aggregate",
                                description=main.__doc__)
    p.add_argument("csv", nargs="+", help="CSV files of runs (bench learning --runs-csv)")
    a = p.parse_args(argv)

    @one_line_errors
    def run() -> int:
        runs = pd.concat([read_runs_csv(f) for f in a.csv], ignore_index=True)
        print(aggregates_markdown(across_scenes(runs), improvements(runs),
                                  outcome_split(runs)))
        print(power_markdown(runs))
        return 0

    return run()


if __name__ == "__main__":
    raise SystemExit(main())
