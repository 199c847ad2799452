"""The report's charts, drawn from plain data: what each shows is computed by the report
(:mod:`hcnm_lab.report.plots`, from its tables) and handed here as numbers per panel and
learner. Every chart is a plain :class:`matplotlib.figure.Figure` built without ``pyplot``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

#: Small multiples wrap after this many panels (a figure stays readable at 100% zoom).
PANELS_PER_ROW = 4
#: The success-rate bars wrap after this many scenes.
SCENES_PER_ROW = 7


@dataclass(frozen=True)
class Learner:
    """How a learner is shown: its key in the data, its legend label, its colour."""

    name: str
    label: str
    color: str


@dataclass(frozen=True)
class Dots:
    """One learner's seeds in one panel: a value per seed that has one (its convergence
    time), how many seeds the group has, and the mean's interval (est, lo, hi) if defined."""

    values: np.ndarray
    seeds: int
    interval: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Band:
    """A line with a band around it: x, the estimate, and the band's low and high."""

    x: np.ndarray
    est: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def _panels(n: int, width: float = 3.6, height: float = 3.4, ncols: int | None = None
            ) -> tuple[Figure, list]:
    ncols = min(n, ncols or n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(width * ncols + 0.4, height * nrows), layout="constrained")
    return fig, [fig.add_subplot(nrows, ncols, i + 1) for i in range(n)]


def _legend(fig: Figure, learners: Sequence[Learner]) -> None:
    """One legend entry per learner, in its colour, below the panels."""
    from matplotlib.patches import Patch

    fig.legend([Patch(color=le.color) for le in learners], [le.label for le in learners],
               loc="outside lower center", ncols=len(learners), fontsize=9, frameon=False)


def convergence_time(panels: Mapping[str, Sequence[Dots | None]],
                     learners: Sequence[Learner]) -> Figure:
    """Per panel (a scene), per learner (None: no runs): every converged seed as a dot,
    the mean with its interval, and how many seeds converged (Figs. 11, 13)."""
    fig, axes = _panels(len(panels), ncols=PANELS_PER_ROW)
    rng = np.random.default_rng(0)  # jitter only
    for ax, (scene, row) in zip(axes, panels.items(), strict=True):
        top = 0.0
        for i, (le, d) in enumerate(zip(learners, row, strict=True)):
            if d is None:
                continue
            t = d.values
            ax.scatter(i + rng.uniform(-0.18, 0.18, len(t)), t, s=12, alpha=0.55,
                       color=le.color, zorder=2, label=le.label)
            if len(t):
                top = max(top, float(t.max()))
            if d.interval is not None:  # one converged seed has no interval: its dot says it all
                est, lo, hi = d.interval
                ax.errorbar([i + 0.3], [est], yerr=[[est - lo], [hi - est]],
                            fmt="D", ms=5, color="black", capsize=4, zorder=3)
                top = max(top, hi)
            ax.annotate(f"{len(t)}/{d.seeds}\nconverged", (i, 0),
                        xycoords=("data", "axes fraction"), xytext=(0, 3),
                        textcoords="offset points", ha="center", va="bottom", fontsize=7)
        if top == 0.0:  # convergence times are positive: nothing was drawn
            ax.text(0.5, 0.5, "no seed converged", transform=ax.transAxes, ha="center",
                    va="center", fontsize=9, color="0.4")
        ax.set_xticks(range(len(learners)), [le.label for le in learners], fontsize=8)
        ax.set_xlim(-0.6, len(learners) - 0.3)
        ax.set_ylim(bottom=-0.14 * max(top, 1.0), top=1.08 * max(top, 1.0))
        ax.set_title(scene)
        ax.grid(axis="y", alpha=0.3)
    for ax in axes[::PANELS_PER_ROW]:
        ax.set_ylabel("convergence time (simulated s)")
    _legend(fig, learners)
    fig.suptitle("Convergence time over converged seeds: dots = seeds, "
                 "diamond = mean with bootstrap 95% interval", fontsize=9)
    return fig


def success_rate(summary: pd.DataFrame, scenes: Sequence[str], learners: Sequence[Learner],
                 paper: Mapping[tuple[str, str], float], paper_label: str) -> Figure:
    """Success rate per learner and scene with its interval (``summary``'s columns scene,
    learner, success_rate, success_lo, success_hi, successes, runs), ``paper``'s values
    as stars."""
    rows = [scenes[i:i + SCENES_PER_ROW] for i in range(0, len(scenes), SCENES_PER_ROW)]
    fig = Figure(figsize=(1.9 * len(rows[0]) + 2.2, 3.6 * len(rows)), layout="constrained")
    axes = [fig.add_subplot(len(rows), 1, k + 1) for k in range(len(rows))]
    starred = False
    for ax, row in zip(axes, rows, strict=True):
        for j, le in enumerate(learners):
            starred = _success_bars(ax, summary, row, le, (j, len(learners)), paper,
                                    None if starred else paper_label)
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


def _success_bars(ax, summary: pd.DataFrame, row: Sequence[str], le: Learner,
                  place: tuple[int, int], paper: Mapping[tuple[str, str], float],
                  star_label: str | None) -> bool:
    """Learner ``le``'s bars (the ``j``-th of ``n``, ``place``) over the scenes of
    ``row``, with their intervals and ``paper``'s value starred (labelled ``star_label``
    unless None); whether a star is drawn, now or before (``star_label`` None)."""
    j, n = place
    width = 0.8 / max(n, 1)
    starred = star_label is None
    for i, scene in enumerate(row):
        r = summary[(summary["scene"] == scene) & (summary["learner"] == le.name)]
        if r.empty:
            continue
        r = r.iloc[0]
        x = i + (j - (n - 1) / 2) * width
        ax.bar(x, r["success_rate"], width * 0.9, color=le.color, label=le.label)
        ax.errorbar([x], [r["success_rate"]], yerr=[[r["success_rate"] - r["success_lo"]],
                                                    [r["success_hi"] - r["success_rate"]]],
                    fmt="none", color="black", capsize=3)
        ax.text(x, r["success_hi"] + 0.015, f"{r['successes']}/{r['runs']}", ha="center",
                va="bottom", fontsize=7)
        if (scene, le.name) in paper:
            ax.plot([x], [paper[(scene, le.name)]], marker="*", ms=11, color="gold",
                    mec="black", ls="", label=None if starred else star_label)
            starred = True
    return starred


def converged_rounds(panels: Mapping[str, Sequence[tuple[np.ndarray, int] | None]],
                     learners: Sequence[Learner], max_rounds: int) -> Figure:
    """Per panel (a scene), per learner (None: no runs), the share of its seeds (how
    many: the pair's second) that converged in each round 1..``max_rounds`` and, last,
    that never did."""
    mr = max_rounds
    fig, axes = _panels(len(panels), width=min(7.0, max(3.6, 0.2 * (mr + 1) * len(learners))),
                        ncols=2)
    width = 0.8 / max(len(learners), 1)
    for ax, (scene, row) in zip(axes, panels.items(), strict=True):
        for j, (le, bars) in enumerate(zip(learners, row, strict=True)):
            if bars is None:
                continue
            shares, n = bars
            xs = np.arange(1, mr + 2) + (j - (len(learners) - 1) / 2) * width
            ax.bar(xs, shares, width * 0.9, color=le.color, label=f"{le.label} (n={n})")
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


def profiles(panels: Mapping[str, Sequence[Band | None]], learners: Sequence[Learner]
             ) -> Figure:
    """Performance profiles: per panel (its title), per learner (None: nothing to draw),
    the share of seeds whose score is above tau, with its band."""
    fig, axes = _panels(len(panels), width=4.4, height=3.6)
    for ax, (title, row) in zip(axes, panels.items(), strict=True):
        for le, b in zip(learners, row, strict=True):
            if b is None:
                continue
            ax.plot(b.x, b.est, color=le.color, label=le.label)
            ax.fill_between(b.x, b.lo, b.hi, color=le.color, alpha=0.2, lw=0)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("SPL tau")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    axes[0].set_ylabel("share of seeds with SPL > tau")
    fig.suptitle("Performance profiles of the evaluation round's SPL, stratified "
                 "bootstrap 95% bands", fontsize=9)
    return fig


def curves(rows: Sequence[tuple[str, Mapping[str, Sequence[Band | None]]]],
           learners: Sequence[Learner], paper_rounds: int) -> Figure:
    """Sample-efficiency curves: a row per measure (its name, then per scene and learner
    a line of means with the seeds' range as its band; None: no runs), a dotted line at
    the paper's ``paper_rounds``."""
    scenes = list(rows[0][1]) if rows else []
    fig = Figure(figsize=(4.2 * len(scenes), 3.1 * len(rows) + 0.2))
    axes = fig.subplots(len(rows), len(scenes), squeeze=False, sharex=True, sharey="row")
    for row, (name, panels) in enumerate(rows):
        for j, scene in enumerate(scenes):
            ax = axes[row][j]
            for le, b in zip(learners, panels[scene], strict=True):
                if b is None:
                    continue
                ax.plot(b.x, b.est, color=le.color, label=le.label, lw=1.6)
                ax.fill_between(b.x, b.lo, b.hi, color=le.color, alpha=0.15, lw=0)
            ax.axvline(paper_rounds, color="0.5", ls=":", lw=1)
            ax.set_xscale("log")
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(scene)
            if row == len(rows) - 1:
                ax.set_xlabel("learning round (log; windows widen with it)")
            if j == 0:
                ax.set_ylabel(name)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(learners), frameon=False)
    fig.suptitle(f"Sample efficiency: learning rounds, mean over seeds (band: the seeds' "
                 f"range); dotted: the paper's {paper_rounds} rounds", y=0.005, va="bottom",
                 fontsize=9)
    fig.tight_layout(rect=(0, 0.03, 1, 0.94))
    return fig
