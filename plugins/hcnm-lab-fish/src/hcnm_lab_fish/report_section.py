"""The report section ``fish_navigation``: Fig. 18 from the logged ``+experiment=fish`` runs.

Registered in :data:`hcnm_lab.core.registry.REPORT_SECTIONS` by :func:`hcnm_lab_fish.register`,
so ``python -m hcnm_lab.report --experiment fish ...`` ends in the figure of navigation
error per round for the particle robot (``robot=disk``) and the fish (``robot=fish``).
The navigation error is :func:`hcnm_lab_fish.navigation.navigation_error`, computed from
each run's trajectory artifacts (:func:`hcnm_lab_fish.navigation.run_result`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hcnm_lab_fish.navigation import (
    LABELS,
    ROBOTS,
    evaluation_errors,
    figure,
    per_round,
    run_result,
)

#: The scene of Figs. 15-16 (``env=fishpond``).
SCENE = "fishpond"
#: File name of the figure in the report folder.
FIGURE = "fig18_navigation_error.png"

if TYPE_CHECKING:  # pandas is imported where a report runs, not when the plugin loads
    import pandas as pd


def fishpond_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The HCNM runs in the fish pond with ``robot=disk`` or ``robot=fish``, with a
    ``robot`` column."""
    import pandas as pd

    if runs.empty:
        return runs
    cfg = runs["config"] if "config" in runs else pd.Series([{}] * len(runs), index=runs.index)
    env = [c.get("env.name", s) for c, s in zip(cfg, runs["scene"], strict=True)]
    robot = [c.get("robot.name", "") for c in cfg]
    out = runs.assign(robot=robot, _env=env)
    keep = (out["_env"] == SCENE) & out["robot"].isin(ROBOTS) & (out["learner"] == "hcnm")
    return out[keep].drop(columns="_env")


def fish_navigation(runs: pd.DataFrame, out_dir: Path, context) -> list:
    """Fig. 18: navigation error per round of the particle robot and the fish (mean, 95%
    bootstrap interval over seeds) from the fish-pond runs; nothing without them."""
    from hcnm_lab.report.sections import Section

    mine = fishpond_runs(runs)
    if mine.empty:
        return []
    uri = getattr(context, "uri", None) or runs.attrs.get("uri")
    results: dict[str, list[dict]] = {}
    for robot in [r for r in ROBOTS if r in set(mine["robot"])]:
        g = mine[mine["robot"] == robot].sort_values("seed")
        results[robot] = [{**run_result(str(r.run_id), uri),
                           "converged_round": float(r.converged_round)}
                          for r in g.itertuples(index=False)]
    pngs = []
    if getattr(context, "figures", True):
        import matplotlib.pyplot as plt

        png = Path(out_dir) / FIGURE
        plt.close(figure(results, png, stat="mean"))
        pngs.append(png)
    return [Section("Fig. 18: navigation error (fish pond)", markdown(results), pngs)]


def markdown(results: dict[str, list[dict]]) -> str:
    """The definition in one paragraph and a table: mean navigation error of the first
    and last learning rounds and of the evaluation rounds, per robot, with 95% bootstrap
    intervals over seeds."""
    from hcnm_lab.report.stats import bootstrap

    def ci(iv) -> str:
        if math.isnan(iv.est):
            return "-"
        if math.isnan(iv.lo):
            return f"{iv.est:.3f}"
        return f"{iv.est:.3f} [{iv.lo:.3f}, {iv.hi:.3f}]"

    lines = ["Navigation error per round (m): the mean of the distance from the robot's "
             "position to the ideal path (the shortest collision-free path for "
             "`body_radius + d_s`) and of the distance from the ideal path to the "
             "robot's track (`hcnm_lab_fish.navigation`). HCNM in the 3 m x 2 m pond; "
             "intervals are 95% percentile bootstrap over seeds. A round that does not "
             "reach the goal strays for as long as it lasts, so the comparison of the two "
             "robots is made on the runs that navigate: the evaluation rounds that "
             "reached the goal.", "",
             "| robot | seeds | round 1 | last round | evaluation | evaluation, reached the "
             "goal | converged |",
             "|---|---|---|---|---|---|---|"]
    for robot, jobs in results.items():
        pr = per_round(jobs)
        first = _interval(pr, 0)
        last = _interval(pr, len(pr["round"]) - 1)
        evals = evaluation_errors(jobs)
        arrived = evaluation_errors(jobs, reached_only=True)
        conv = sum(not math.isnan(j["converged_round"]) for j in jobs)
        lines.append(f"| {LABELS.get(robot, robot)} | {len(jobs)} | {ci(first)} | "
                     f"{ci(last)} (round {int(pr['round'][-1])}) | "
                     f"{ci(bootstrap(evals, 'mean'))} | "
                     f"{ci(bootstrap(arrived, 'mean'))} ({len(arrived)} of {len(evals)}) | "
                     f"{conv} of {len(jobs)} |")
    return "\n".join(lines)


def _interval(pr: dict[str, np.ndarray], i: int):
    from hcnm_lab.report.stats import Interval

    return Interval(float(pr["mean"][i]), float(pr["lo"][i]), float(pr["hi"][i]),
                    int(pr["n"][i]))
