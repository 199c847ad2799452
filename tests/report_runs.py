"""A small in-memory table of runs shaped like :func:`hcnm_lab.report.runs.load_runs`'s:
every paper scene and learner over a few seeds, the transfer experiment's arms, and a
held-out scene, drawn from a seeded generator (no store, no simulation)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hcnm_lab.core import metrics

#: (scene, learner) -> (share of seeds that converge, median converged round, seconds
#: per round): the study's shape, roughly the paper's.
SHAPE = {
    ("static", "hcnm"): (1.0, 3, 20.0), ("static", "cnm"): (0.8, 5, 30.0),
    ("static", "hrlm"): (0.5, 7, 40.0),
    ("dynamic", "hcnm"): (0.9, 4, 25.0), ("dynamic", "cnm"): (0.6, 6, 35.0),
    ("dynamic", "hrlm"): (0.4, 8, 45.0),
    ("mixed", "hcnm"): (0.9, 4, 25.0), ("mixed", "cnm"): (0.7, 6, 40.0),
    ("mixed", "hrlm"): (0.3, 8, 50.0),
    ("utrap", "hcnm"): (0.9, 2, 12.0), ("utrap", "cnm"): (0.6, 5, 30.0),
    ("utrap", "hrlm"): (0.5, 8, 25.0),
    ("heldout_clutter", "hcnm"): (0.7, 5, 30.0), ("heldout_clutter", "cnm"): (0.5, 6, 35.0),
    ("heldout_clutter", "hrlm"): (0.2, 9, 50.0),
}
#: The transfer experiment's arms: phase -> (share converged, median round).
TRANSFER = {"both/static": (1.0, 3), "both/dynamic": (0.9, 3), "scratch/dynamic": (0.8, 5),
            "P/dynamic": (0.8, 4)}
MAX_ROUNDS = 10


def _row(scene: str, learner: str, seed: int, phase: str, share: float, median: int,
         per_round: float, rng: np.random.Generator) -> dict:
    converged = rng.random() < share
    rnd = float(max(1, min(MAX_ROUNDS, median + int(rng.integers(-1, 2))))) if converged \
        else math.nan
    time_s = rnd * per_round * (0.8 + 0.4 * rng.random()) if converged else math.nan
    config = {"max_rounds": str(MAX_ROUNDS), "sim.dt": "0.1", "learner.name": learner}
    row = {
        "run_id": f"{scene}-{learner}-{phase.replace('/', '-')}-{seed}",
        "status": "FINISHED",
        "start_time": pd.Timestamp("2026-12-16") + pd.Timedelta(seconds=seed),
        "scene": scene, "learner": learner, "seed": float(seed),
        "sweep_id": "s", "phase": phase,
        "max_rounds": float(MAX_ROUNDS), "round_time_limit_s": 300.0,
        "cooling": 0.95 if phase else 0.99, "init_from": "<file>" if phase.endswith(
            "/dynamic") and not phase.startswith("scratch") else None,
        "experiment_preset": "transfer" if phase else "paper", "robot": "disk",
        "git_commit": "abc", "git_dirty": "false", "config": config,
    }
    values = {
        "success": float(converged), "converged_round": rnd,
        "convergence_time_s": time_s,
        # derived without drawing from rng: the other values stay as they were
        "converged_round_time_s": time_s / rnd if converged else math.nan,
        "paths_converged_round": rnd, "paths_branches": 3.0,
        "rounds": rnd if converged else float(MAX_ROUNDS),
        "collisions_round1": float(rng.integers(0, 20)),
        "eval_success": float(converged), "eval_path_ratio": 1.0 + rng.random() / 3
        if converged else math.nan,
        "eval_collisions": float(0 if converged else rng.integers(1, 5)),
        "eval_sim_time_s": 40.0 + 10 * rng.random(),
    }
    # the field's measures, derived without drawing from rng (the values above stay)
    ratio = values["eval_path_ratio"]
    values.update({
        "eval_spl": 1.0 / max(ratio, 1.0) if converged else 0.0,
        "eval_outcome_success": float(converged), "eval_outcome_collision":
        float(not converged), "eval_outcome_timeout": 0.0,
        "eval_near_misses_25cm": float(seed % 3), "eval_near_misses_50cm": float(seed % 7),
        "eval_min_clearance_m": 0.05 + 0.01 * (seed % 5),
        "eval_time_to_goal_s": values["eval_sim_time_s"] if converged else math.nan,
        "eval_path_length_m": 10.0 * ratio if converged else 12.0,
    })
    assert set(values) == set(metrics.REPORT_COLUMNS)  # the columns load_runs makes
    return {**row, **values}


def table_of_runs(seeds: int = 10, seed: int = 0) -> pd.DataFrame:
    """The runs, one row per scene, learner, phase and seed."""
    rng = np.random.default_rng(seed)
    rows = [_row(sc, le, s, "", *shape, rng) for (sc, le), shape in SHAPE.items()
            for s in range(seeds)]
    for phase, (share, median) in TRANSFER.items():
        scene = phase.split("/")[1]
        rows += [_row(scene, "hcnm", s, phase, share, median, 25.0, rng) for s in range(seeds)]
    out = pd.DataFrame(rows)
    out["condition"] = [f"{sc}-{le}-{ph}" for sc, le, ph in
                        zip(out["scene"], out["learner"], out["phase"], strict=True)]
    out.attrs.update(uri=None, experiment="paper", experiments=["paper", "transfer"],
                     experiment_id="1", sweeps=["s"], n_found=len(out), n_not_finished=0,
                     n_duplicates=0, n_other_config=0, problems=[])
    return out
