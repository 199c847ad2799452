"""The report's figures: convergence time, success rate and converged-round
distributions per scene and learner, and a representative seed's path and probability
figures (drawn with :mod:`hcnm_lab.figures.run`). Every figure is a plain
:class:`matplotlib.figure.Figure` built without ``pyplot``."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from hcnm_lab.report import stats
from hcnm_lab.report.analysis import Analysis
from hcnm_lab.report.format import fmt_round
from hcnm_lab.report.runs import path_history, run_scene, trajectories
from hcnm_lab.report.tables import (
    LEARNERS,
    SCENES,
    colors_for,
    converged_rounds,
    convergence_times,
    group,
    label,
    learners_of,
    max_rounds_of,
    order,
    representative,
    scenes_of,
    study,
)

#: Small multiples wrap after this many panels (a figure stays readable at 100% zoom).
PANELS_PER_ROW = 4
#: The success-rate bars wrap after this many scenes.
SCENES_PER_ROW = 7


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
    colors = colors_for(learners)
    fig, axes = _panels(len(scenes), ncols=PANELS_PER_ROW)
    rng = np.random.default_rng(0)  # jitter only
    for ax, scene in zip(axes, scenes, strict=True):
        top = 0.0
        for i, le in enumerate(learners):
            g = group(runs, scene, le)
            if g.empty:
                continue
            t = convergence_times(g)
            ax.scatter(i + rng.uniform(-0.18, 0.18, len(t)), t, s=12, alpha=0.55,
                       color=colors[le], zorder=2, label=label(le))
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
    for ax in axes[::PANELS_PER_ROW]:
        ax.set_ylabel("convergence time (simulated s)")
    _legend(fig, learners, colors)
    fig.suptitle("Convergence time over converged seeds: dots = seeds, "
                 "diamond = mean with bootstrap 95% interval", fontsize=9)
    return fig


def _legend(fig: Figure, learners: list[str], colors: dict[str, str]) -> None:
    """One legend entry per learner, in its colour, below the panels."""
    from matplotlib.patches import Patch

    fig.legend([Patch(color=colors[le]) for le in learners], [label(le) for le in learners],
               loc="outside lower center", ncols=len(learners), fontsize=9, frameon=False)


def fig_success_rate(summary: pd.DataFrame) -> Figure:
    """Success rate per learner and scene with Wilson 95% intervals; the paper's 94% and
    80% (mixed scene) as stars. Transfer phases are left out (see the summary table)."""
    if "phase" in summary and (summary["phase"] == "").any():
        summary = summary[summary["phase"] == ""]
    scenes = order(summary["scene"], SCENES)
    learners = order(summary["learner"], LEARNERS)
    colors = colors_for(learners)
    rows = [scenes[i:i + SCENES_PER_ROW] for i in range(0, len(scenes), SCENES_PER_ROW)]
    fig = Figure(figsize=(1.9 * len(rows[0]) + 2.2, 3.6 * len(rows)), layout="constrained")
    axes = [fig.add_subplot(len(rows), 1, k + 1) for k in range(len(rows))]
    starred = False
    for ax, row in zip(axes, rows, strict=True):
        for j, le in enumerate(learners):
            starred = _success_bars(ax, summary, row, le, j, len(learners), colors[le],
                                    starred)
        ax.set_xticks(range(len(row)), row, fontsize=8 if len(row) > 4 else 10)
        ax.set_xlim(-0.6, len(rows[0]) - 0.4)
        ax.set_ylim(0, 1.1)
        ax.set_ylabel("success rate (converged within max_rounds)", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    handles, names = [], []
    for ax in axes:
        h, n = ax.get_legend_handles_labels()
        handles, names = handles + h, names + n
    seen = dict(zip(names, handles, strict=True))
    axes[0].legend(seen.values(), seen.keys(), fontsize=8, loc="upper left",
                   bbox_to_anchor=(1.01, 1.0))
    axes[0].set_title("Success rate over seeds, Wilson 95% intervals", fontsize=10)
    return fig


#: The paper's success rates (Sec. 4.2.2), starred on the bars.
PAPER_SUCCESS = {("mixed", "hcnm"): 0.94, ("mixed", "cnm"): 0.80}


def _success_bars(ax, summary: pd.DataFrame, row: list[str], le: str, j: int, n: int,
                  color: str, starred: bool) -> bool:
    """Learner ``le``'s bars (the ``j``-th of ``n``) over the scenes of ``row``, with
    their Wilson intervals and the paper's value starred; whether a star is drawn yet."""
    width = 0.8 / max(n, 1)
    for i, scene in enumerate(row):
        r = summary[(summary["scene"] == scene) & (summary["learner"] == le)]
        if r.empty:
            continue
        r = r.iloc[0]
        x = i + (j - (n - 1) / 2) * width
        ax.bar(x, r["success_rate"], width * 0.9, color=color, label=label(le))
        ax.errorbar([x], [r["success_rate"]], yerr=[[r["success_rate"] - r["success_lo"]],
                                                    [r["success_hi"] - r["success_rate"]]],
                    fmt="none", color="black", capsize=3)
        ax.text(x, r["success_hi"] + 0.015, f"{r['successes']}/{r['runs']}", ha="center",
                va="bottom", fontsize=7)
        if (scene, le) in PAPER_SUCCESS:
            ax.plot([x], [PAPER_SUCCESS[(scene, le)]], marker="*", ms=11, color="gold",
                    mec="black", ls="",
                    label=None if starred else "paper (mixed: HCNM 94%, single 80%)")
            starred = True
    return starred


def fig_converged_rounds(runs: pd.DataFrame) -> Figure:
    """Distribution of the converged round per scene and learner (share of seeds; the
    last bin is "never converged within max_rounds")."""
    runs = study(runs)
    scenes, learners = scenes_of(runs), learners_of(runs)
    mr = max_rounds_of(runs) or 1
    colors = colors_for(learners)
    fig, axes = _panels(len(scenes), width=min(7.0, max(3.6, 0.2 * (mr + 1) * len(learners))),
                        ncols=2)
    width = 0.8 / max(len(learners), 1)
    for ax, scene in zip(axes, scenes, strict=True):
        for j, le in enumerate(learners):
            g = group(runs, scene, le)
            if g.empty:
                continue
            r = converged_rounds(g)
            counts = [(r == k).sum() for k in range(1, mr + 1)] + [np.isinf(r).sum()]
            xs = np.arange(1, mr + 2) + (j - (len(learners) - 1) / 2) * width
            ax.bar(xs, np.asarray(counts) / len(g), width * 0.9, color=colors[le],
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


def fig_profiles(runs: pd.DataFrame, measure: str = "eval_spl") -> Figure:
    """Performance profiles (rliable): per scene set, the share of seeds, pooled over
    its scenes, whose evaluation SPL is above tau, per learner, with a pointwise
    stratified bootstrap 95% band. A curve above another is better at every tau."""
    from hcnm_lab.report.aggregate import profile_band, scene_sets, scores_of

    runs = study(runs)
    sets, learners = scene_sets(runs), learners_of(runs)
    colors = colors_for(learners)
    fig, axes = _panels(len(sets), width=4.4, height=3.6)
    taus = np.linspace(0.0, 1.0, 101)
    for ax, (name, scenes) in zip(axes, sets.items(), strict=True):
        for le in learners:
            est, lo, hi = profile_band(scores_of(runs, le, scenes, measure), taus)
            if np.isnan(est).all():
                continue
            ax.plot(taus, est, color=colors[le], label=label(le))
            ax.fill_between(taus, lo, hi, color=colors[le], alpha=0.2, lw=0)
        ax.set_title(f"{name} ({len(scenes)})", fontsize=10)
        ax.set_xlabel("SPL tau")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    axes[0].set_ylabel("share of seeds with SPL > tau")
    fig.suptitle("Performance profiles of the evaluation round's SPL, stratified "
                 "bootstrap 95% bands", fontsize=9)
    return fig


def run_figures(run: pd.Series, uri: str | None = None) -> tuple[Figure, Figure]:
    """A run's path figure (every round over the scene) and behaviour-path probability
    evolution, recomputed from its trajectory artifacts and path probabilities
    (:func:`hcnm_lab.report.runs.path_history`) with :mod:`hcnm_lab.figures.run`."""
    from hcnm_lab.figures.run import path_figure, probability_figure

    rid = str(run["run_id"])
    cr = run["converged_round"]
    cr = math.inf if cr is None or math.isnan(float(cr)) else float(cr)
    ph = run.get("phase") or ""
    phase = "" if not ph else " (transfer)" if ph == run["scene"] else f" (transfer: {ph})"
    title = (f"{label(run['learner'])}, {run['scene']}{phase}, seed {int(run['seed'])}: "
             f"converged round {fmt_round(cr, max_rounds_of_run(run))}")
    scene = run_scene(rid, uri)
    tr = trajectories(rid, uri)
    labels = [f"{'eval' if t.evaluation else 'round'} {t.step}" for t in tr]
    paths = path_figure(scene, [t.table for t in tr], labels=labels,
                        evaluation=[t.evaluation for t in tr], title=title)
    rounds, hist = path_history(rid, uri)
    probs = probability_figure(hist, rounds=rounds, title=title)
    return paths, probs


def max_rounds_of_run(run: pd.Series) -> int | None:
    """The run's ``max_rounds`` (None if not logged)."""
    v = run.get("max_rounds")
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else int(v)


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
    if not a.across.empty and (a.across["measure"] == "SPL").any():
        save("profiles", fig_profiles(a.runs))
    reps = []
    for key, scene, le, phase, run in _representatives(a.runs):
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


def _representatives(runs: pd.DataFrame
                     ) -> Iterator[tuple[str, str, str, str | None, pd.Series]]:
    """Per group of :func:`_representative_groups` that has runs: the name its figures
    take (``<scene>_<learner>[_<phase>]``), its scene, learner and phase, and its
    :func:`~hcnm_lab.report.tables.representative` run."""
    for scene, le, phase in _representative_groups(runs):
        g = group(study(runs), scene, le) if phase is None else \
            group(runs, scene, le, phase)
        if g.empty:
            continue
        run = representative(g)
        key = f"{scene}_{le}" + (f"_{phase.replace('/', '-')}" if phase else "")
        yield key, scene, le, phase, run


def _representative_groups(runs: pd.DataFrame) -> list[tuple[str, str, str | None]]:
    """(scene, learner, phase) of every group that gets a representative seed: the main
    comparison's (phase None), then each transfer phase's when the runs have both."""
    groups = [(sc, le, None) for sc in scenes_of(study(runs))
              for le in learners_of(study(runs))]
    transfer = runs[runs["phase"] != ""] if (runs["phase"] == "").any() else runs.iloc[0:0]
    groups += [(sc, le, ph) for sc, le, ph in transfer[["scene", "learner", "phase"]]
               .drop_duplicates().itertuples(index=False)]
    return groups
