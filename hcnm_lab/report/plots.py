"""The report's figures, what each shows: convergence time, success rate and
converged-round distributions per scene and learner, performance profiles, and a
representative seed's path and probability figures, computed from the report's tables
and the stored runs. The drawing is :mod:`hcnm_lab.figures` (:mod:`~hcnm_lab.figures.charts`,
:mod:`~hcnm_lab.figures.run`); every figure is a plain :class:`matplotlib.figure.Figure`."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from hcnm_lab.figures import charts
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


def shown(learners: list[str]) -> list[charts.Learner]:
    """How each of ``learners`` is shown: its label and colour."""
    colors = colors_for(learners)
    return [charts.Learner(le, label(le), colors[le]) for le in learners]


def fig_convergence_time(runs: pd.DataFrame) -> Figure:
    """Convergence time per learner and scene (Figs. 11, 13): every converged seed as a
    dot, the mean with its bootstrap 95% interval, and how many seeds converged."""
    runs = study(runs)
    scenes, learners = scenes_of(runs), learners_of(runs)
    panels = {scene: [_dots(group(runs, scene, le)) for le in learners] for scene in scenes}
    return charts.convergence_time(panels, shown(learners))


def _dots(g: pd.DataFrame) -> charts.Dots | None:
    """A group's convergence times, its seeds, and the mean's bootstrap interval."""
    if g.empty:
        return None
    t = convergence_times(g)
    iv = stats.bootstrap(t, "mean")
    return charts.Dots(t, len(g), (iv.est, iv.lo, iv.hi) if iv.defined else None)


#: The paper's success rates (Sec. 4.2.2), starred on the bars.
PAPER_SUCCESS = {("mixed", "hcnm"): 0.94, ("mixed", "cnm"): 0.80}


def fig_success_rate(summary: pd.DataFrame) -> Figure:
    """Success rate per learner and scene with Wilson 95% intervals; the paper's 94% and
    80% (mixed scene) as stars. Transfer phases are left out (see the summary table)."""
    if "phase" in summary and (summary["phase"] == "").any():
        summary = summary[summary["phase"] == ""]
    return charts.success_rate(summary, order(summary["scene"], SCENES),
                               shown(order(summary["learner"], LEARNERS)), PAPER_SUCCESS,
                               "paper (mixed: HCNM 94%, single 80%)")


def fig_converged_rounds(runs: pd.DataFrame) -> Figure:
    """Distribution of the converged round per scene and learner (share of seeds; the
    last bin is "never converged within max_rounds")."""
    runs = study(runs)
    scenes, learners = scenes_of(runs), learners_of(runs)
    mr = max_rounds_of(runs) or 1

    def shares(g: pd.DataFrame) -> tuple[np.ndarray, int] | None:
        if g.empty:
            return None
        r = converged_rounds(g)
        counts = [(r == k).sum() for k in range(1, mr + 1)] + [np.isinf(r).sum()]
        return np.asarray(counts) / len(g), len(g)

    panels = {scene: [shares(group(runs, scene, le)) for le in learners] for scene in scenes}
    return charts.converged_rounds(panels, shown(learners), mr)


def fig_profiles(runs: pd.DataFrame, measure: str = "eval_spl") -> Figure:
    """Performance profiles (rliable): per scene set, the share of seeds, pooled over
    its scenes, whose evaluation SPL is above tau, per learner, with a pointwise
    stratified bootstrap 95% band. A curve above another is better at every tau."""
    from hcnm_lab.report.aggregate import profile_band, scene_sets, scores_of

    runs = study(runs)
    sets, learners = scene_sets(runs), learners_of(runs)
    taus = np.linspace(0.0, 1.0, 101)

    def band(le: str, scenes: list[str]) -> charts.Band | None:
        est, lo, hi = profile_band(scores_of(runs, le, scenes, measure), taus)
        return None if np.isnan(est).all() else charts.Band(taus, est, lo, hi)

    panels = {f"{name} ({len(scenes)})": [band(le, scenes) for le in learners]
              for name, scenes in sets.items()}
    return charts.profiles(panels, shown(learners))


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
