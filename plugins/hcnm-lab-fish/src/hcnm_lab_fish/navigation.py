"""Navigation error per round (the paper's Fig. 18) for the particle robot and the fish.

The paper calls navigation error the robot's deviation from the expected navigation and
does not define it further. Here it is, per round, in metres:

    navigation error = (1/2) [ mean over the round's recorded ticks of the distance from
                               the robot's position to the ideal path
                             + mean over the ideal path, sampled every SAMPLE_M metres
                               of arc length, of the distance to the robot's track ]

The ideal path is the shortest collision-free polyline from start to goal for a disk of
radius ``body_radius + d_s`` (:func:`hcnm_lab.planning.shortest_path`, the path
whose length is the denominator of ``path_ratio``); the robot's position is the disk's
centre or the fish's body centre, and its track the polyline through those positions.
The first term is how far the robot strayed from the ideal path; the second how much of
the ideal path it left unswum, so a robot that stays near the start does not score well.
It is 0 only when the robot swims exactly the ideal path. Ticks where the robot was put
back after a collision count at the position it was put back to; a round that times out
counts with all its ticks.

``python -m hcnm_lab_fish.navigation`` runs the jobs of ``+experiment=fish`` (both robots,
20 seeds, composed from that preset, so the numbers are those of the multirun) in this
process and writes the figure and the numbers behind it. The report of a logged
``+experiment=fish`` multirun computes the same from the runs' trajectory artifacts
(:func:`run_result`, used by :mod:`hcnm_lab_fish.report_section`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import shapely

#: Arc-length spacing (m) of the points sampled along the ideal path.
SAMPLE_M = 0.01
#: The preset whose jobs the figure shows.
EXPERIMENT = "+experiment=fish"
ROBOTS = ("disk", "fish")
LABELS = {"disk": "particle (robot=disk)", "fish": "robotic fish (robot=fish)"}


def navigation_error(trajectory: np.ndarray, ideal: np.ndarray) -> float:
    """The symmetric mean deviation (m) of a round's track from the ideal path (module
    docstring).

    Args:
        trajectory: (n, >= 3) rows of tick, x, y, ... as :meth:`Engine.trajectory` gives.
        ideal: (k, 2) waypoints of the ideal path, k >= 2.

    Raises:
        ValueError: The trajectory is empty or the path has fewer than two waypoints.
    """
    tr = np.asarray(trajectory, dtype=float)
    ideal = np.asarray(ideal, dtype=float)
    if tr.ndim != 2 or len(tr) == 0:
        raise ValueError("navigation_error: the trajectory has no rows")
    if ideal.ndim != 2 or len(ideal) < 2:
        raise ValueError("navigation_error: the ideal path needs at least two waypoints")
    line = shapely.LineString(ideal)
    strayed = shapely.distance(line, shapely.points(tr[:, 1], tr[:, 2])).mean()
    xy = tr[:, 1:3]
    track = shapely.LineString(xy) if len(np.unique(xy, axis=0)) > 1 else shapely.Point(xy[0])
    n = max(2, int(np.ceil(line.length / SAMPLE_M)) + 1)
    samples = shapely.line_interpolate_point(line, np.linspace(0.0, line.length, n))
    unswum = shapely.distance(track, samples).mean()
    return float(0.5 * (strayed + unswum))


def reached_goal(trajectory: np.ndarray, world) -> bool:
    """Whether a round's track ends at the goal: its last recorded position within the
    scene's ``goal_tolerance`` of the target (the engine ends a round on the tick of
    arrival, and records that tick)."""
    tr = np.asarray(trajectory, dtype=float)
    scene = world.engine.scene
    gx, gy = scene.goal
    return bool(len(tr)) and math.hypot(tr[-1, 1] - gx, tr[-1, 2] - gy) <= scene.goal_tolerance


def ideal_path(world) -> np.ndarray:
    """The ideal path of a :class:`hcnm_lab.runner.World`: the shortest collision-free
    polyline for its robot's ``body_radius + d_s``.

    Raises:
        ValueError: The scene has no collision-free path.
    """
    from hcnm_lab.planning import shortest_path

    path = shortest_path(world.engine.scene, world.engine.inflate)
    if path is None:
        raise ValueError(f"scene {world.engine.scene.name!r} has no collision-free path")
    return path


def run_job(overrides: Sequence[str]) -> dict:
    """One job: its rounds' navigation errors and records.

    Returns:
        ``nav_error_m`` (one per learning round, then the evaluation rounds), ``success``
        and ``reached`` (the round reached the goal: the same, one from the records and
        one from the track), ``collisions`` per round, ``converged_round`` and the ideal
        path's length.
    """
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.runner import play_round

    s, world = assemble(overrides)
    ideal = ideal_path(world)
    out: dict = {"overrides": list(overrides), "nav_error_m": [], "success": [],
                 "reached": [], "collisions": [], "evaluation": []}
    converged = math.nan
    for i in range(s.max_rounds + s.eval_rounds):
        greedy = i >= s.max_rounds
        res = play_round(world, greedy=greedy)
        out["nav_error_m"].append(navigation_error(res.trajectory, ideal))
        out["success"].append(res.records["round/success"])
        out["reached"].append(reached_goal(res.trajectory, world))
        out["collisions"].append(res.records["round/collisions"])
        out["evaluation"].append(greedy)
        if not greedy and math.isnan(converged) and res.records["round/converged"]:
            converged = float(i + 1)
    out["converged_round"] = converged
    out["ideal_length_m"] = float(np.hypot(*np.diff(ideal, axis=0).T).sum())
    return out


def run_result(run_id: str, uri: str | None = None) -> dict:
    """One logged MLflow run's rounds, as :func:`run_job` gives them, from its
    ``config.yaml`` and ``trajectories/*.parquet`` artifacts (nothing is simulated).

    Returns:
        ``run_id``, ``nav_error_m``, ``reached`` and ``evaluation`` (per logged round,
        learning rounds first) and ``ideal_length_m``; ``converged_round`` is the
        caller's to add (it is a column of :func:`hcnm_lab.report.runs.load_runs`).

    Raises:
        ReportError: The run logged no trajectories.
    """
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.config.composition import compose
    from hcnm_lab.config.plugins import load_plugins
    from hcnm_lab.config.settings import TOP_KEYS
    from hcnm_lab.report.runs import run_config, trajectories
    from omegaconf import OmegaConf

    load_plugins()
    cfg = {k: v for k, v in run_config(run_id, uri).items() if k in TOP_KEYS}
    cfg["tracking"] = OmegaConf.to_container(compose(["tracking=none"]).tracking)  # conf/'s
    if isinstance(cfg.get("learner"), dict):
        cfg["learner"] = {**cfg["learner"], "init_from": None}  # the scene is all we need
    world = assemble(cfg=cfg, record=False, path_ratio=False)[1]
    ideal = ideal_path(world)
    out: dict = {"run_id": run_id, "nav_error_m": [], "reached": [], "evaluation": []}
    for tr in trajectories(run_id, uri):
        t = tr.table
        rows = np.column_stack([t["time_s"].to_numpy(float), t["x"].to_numpy(float),
                                t["y"].to_numpy(float)])
        out["nav_error_m"].append(navigation_error(rows, ideal))
        out["reached"].append(reached_goal(rows, world))
        out["evaluation"].append(bool(tr.evaluation))
    out["ideal_length_m"] = float(np.hypot(*np.diff(ideal, axis=0).T).sum())
    return out


def learning_errors(jobs: Sequence[dict]) -> np.ndarray:
    """(seeds, rounds) navigation errors of the learning rounds; NaN after a run's last
    round (a run that stopped at convergence logs fewer rounds)."""
    learn = [[e for e, ev in zip(j["nav_error_m"], j["evaluation"], strict=True) if not ev]
             for j in jobs]
    width = max((len(x) for x in learn), default=0)
    return np.array([x + [math.nan] * (width - len(x)) for x in learn], dtype=float)


def per_round(jobs: Sequence[dict]) -> dict[str, np.ndarray]:
    """Mean navigation error per learning round with its 95% percentile bootstrap
    interval over seeds (:func:`hcnm_lab.report.stats.bootstrap`).

    Returns:
        ``round`` (1-based), ``mean``, ``lo``, ``hi`` and ``n`` (seeds with that round).
    """
    from hcnm_lab.report.stats import bootstrap

    errs = learning_errors(jobs)
    ivs = [bootstrap(errs[:, i], "mean") for i in range(errs.shape[1])]
    return {"round": np.arange(1, errs.shape[1] + 1),
            "mean": np.array([iv.est for iv in ivs]), "lo": np.array([iv.lo for iv in ivs]),
            "hi": np.array([iv.hi for iv in ivs]), "n": np.array([iv.n for iv in ivs])}


def run_experiment(seeds: Iterable[int], robots: Sequence[str] = ROBOTS,
                   extra: Sequence[str] = (), jobs: int = 1) -> dict[str, list[dict]]:
    """The ``+experiment=fish`` jobs for ``robots`` x ``seeds``; robot -> job results."""
    work = [(r, [EXPERIMENT, f"robot={r}", f"seed={s}", *extra]) for r in robots for s in seeds]
    if jobs > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(jobs) as pool:
            results = list(pool.map(run_job, [ov for _, ov in work]))
    else:
        results = [run_job(ov) for _, ov in work]
    out: dict[str, list[dict]] = {r: [] for r in robots}
    for (r, _), res in zip(work, results, strict=True):
        out[r].append(res)
    return out


def figure(results: dict[str, list[dict]], path: str | Path, stat: str = "median"):
    """Fig. 18: navigation error per learning round over seeds.

    Args:
        results: robot name -> job results as :func:`run_experiment` or
            :func:`run_result` return.
        path: Where to write the image (any format matplotlib knows).
        stat: ``"median"`` (band: quartiles) or ``"mean"`` (band: 95% bootstrap
            interval over seeds, :func:`per_round`).

    Returns:
        The matplotlib figure (already saved).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    if stat not in ("median", "mean"):
        raise ValueError(f"figure: stat must be 'median' or 'mean'; got {stat!r}")
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for robot, jobs in results.items():
        if stat == "mean":
            pr = per_round(jobs)
            rounds, mid, lo, hi = pr["round"], pr["mean"], pr["lo"], pr["hi"]
        else:
            errs = learning_errors(jobs)
            rounds = np.arange(1, errs.shape[1] + 1)
            mid = np.nanmedian(errs, axis=0)
            lo, hi = np.nanpercentile(errs, [25, 75], axis=0)
        (line,) = ax.plot(rounds, mid, marker="o",
                          label=f"{LABELS.get(robot, robot)}, n = {len(jobs)}")
        ax.fill_between(rounds, lo, hi, alpha=0.2, color=line.get_color())
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("round")
    ax.set_ylabel("navigation error (m)")
    band = "quartiles" if stat == "median" else "95% bootstrap interval over seeds"
    ax.set_title(f"Fig. 18: deviation from the ideal path ({stat}, {band})", fontsize=9)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    return fig


def evaluation_errors(jobs: Sequence[dict], reached_only: bool = False) -> list[float]:
    """Per run with an evaluation round (that reached the goal, if ``reached_only``):
    the mean navigation error of those rounds."""
    out = []
    for j in jobs:
        errs = [e for e, ev, ok in zip(j["nav_error_m"], j["evaluation"], j["reached"],
                                       strict=True) if ev and (ok or not reached_only)]
        if errs:
            out.append(float(np.mean(errs)))
    return out


def summarize(results: dict[str, list[dict]]) -> dict[str, dict[str, float]]:
    """Per robot: mean navigation error of the first and last learning rounds, of the
    evaluation rounds and of the evaluation rounds that reached the goal (the runs that
    navigate), the number of those runs, and the share of converged runs."""
    out = {}
    for robot, jobs in results.items():
        learn = learning_errors(jobs)
        last = np.array([row[~np.isnan(row)][-1] for row in learn])
        evals = evaluation_errors(jobs)
        arrived = evaluation_errors(jobs, reached_only=True)
        out[robot] = {
            "runs": len(jobs),
            "nav_error_round1_m": float(learn[:, 0].mean()),
            "nav_error_last_round_m": float(last.mean()),
            "nav_error_eval_m": float(np.mean(evals)) if evals else math.nan,
            "eval_reached_runs": len(arrived),
            "nav_error_eval_reached_m": float(np.mean(arrived)) if arrived else math.nan,
            "converged_share": float(np.mean([not math.isnan(j["converged_round"])
                                              for j in jobs])),
        }
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m hcnm_lab_fish.navigation [--seeds N] [--seed-offset K] [--out fig18.png]
    [override ...]``."""
    ap = argparse.ArgumentParser(prog="python -m hcnm_lab_fish.navigation",
                                 description="Fig. 18: navigation error of the particle "
                                 "robot and the fish over the +experiment=fish jobs.")
    ap.add_argument("--seeds", type=int, default=20, help="how many seeds (default 20)")
    ap.add_argument("--seed-offset", type=int, default=0,
                    help="the first seed (default 0; fresh seeds: 30000)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--out", default="fig18_navigation_error.png", help="figure file")
    ap.add_argument("--json", default=None, help="also write the per-round numbers here")
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides, e.g. max_rounds=5")
    a = ap.parse_args(argv)
    from hcnm_lab.core.errors import UserError

    try:
        results = run_experiment(range(a.seed_offset, a.seed_offset + a.seeds),
                                 extra=a.overrides, jobs=a.jobs)
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    figure(results, a.out)
    summary = summarize(results)
    if a.json:
        Path(a.json).write_text(json.dumps({"summary": summary, "runs": results}, indent=1))
    print(json.dumps(summary, indent=1))
    print(f"figure: {a.out}")


if __name__ == "__main__":
    main()
