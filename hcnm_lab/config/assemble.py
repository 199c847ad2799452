"""A ready run outside a Hydra job: compose the config (tracking off), validate it,
build the world. Benchmarks, the Gymnasium environment, plugins and tests start here;
the Hydra app (:func:`hcnm_lab.app.run`) does the same from its own composed config.
:func:`one_run` plays a whole run and :func:`check_configs` checks a grid of configs
first: the run the learning benchmark and the tuner share.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

from omegaconf import DictConfig

from hcnm_lab.config.build import build_world
from hcnm_lab.config.composition import compose
from hcnm_lab.config.settings import Settings, settings_from
from hcnm_lab.core.errors import UserError
from hcnm_lab.core.metrics import REPORT_COLUMNS
from hcnm_lab.runner import World
from hcnm_lab.tracking.writer import NullWriter


def assemble(overrides: Sequence[str] = (), *, cfg: DictConfig | dict | None = None,
             record: bool = True, path_ratio: bool = True) -> tuple[Settings, World]:
    """Settings and world for ``overrides`` composed with ``tracking=none`` (or for a
    ``cfg`` composed elsewhere, as given).

    Args:
        overrides: Hydra overrides, e.g. ``["env=static", "learner=hrlm", "seed=3"]``.
        cfg: A config to use instead of composing one (``overrides`` must be empty).
        record: Record trajectories (:class:`hcnm_lab.engine.sim.Engine`).
        path_ratio: Compute the shortest path, for ``round/path_ratio``.

    Raises:
        ConfigError: The config is invalid (one line naming the key).
    """
    if cfg is None:
        cfg = compose(["tracking=none", *overrides])
    elif overrides:
        raise ValueError("assemble: give overrides or cfg, not both")
    s = settings_from(cfg)
    return s, build_world(s, record=record, path_ratio=path_ratio)


def one_run(scene: str, learner: str, seed: int, extra: list[str],
            stop_at_convergence: bool = False) -> dict[str, Any]:
    """One whole run with ``tracking=none``: what the learning benchmark
    (:func:`hcnm_lab.bench.learning`) and the tuner (:mod:`hcnm_lab.tune`) summarise.
    ``stop_at_convergence`` ends the learning rounds at the converged round and plays no
    evaluation round (the tuner's objective needs no more, and its runs take half the
    time)."""
    from hcnm_lab.runner import run_rounds

    s, w = assemble([f"env={scene}", f"learner={learner}", f"seed={seed}", *extra],
                    path_ratio=not stop_at_convergence)
    counts = _Collisions()
    t0 = time.perf_counter()
    summ = run_rounds(w, s.max_rounds, 0 if stop_at_convergence else s.eval_rounds, counts,
                      stop_at_convergence=stop_at_convergence)
    late = [c for i, c in enumerate(counts.learning, 1) if i >= LATE_ROUND]
    return {"scene": scene, "learner": learner, "seed": seed,
            "converged_round": summ["run/converged_round"],
            "convergence_time_s": summ["run/convergence_time_s"],
            "time_limit_s": s.max_rounds * s.sim.round_time_limit_s,
            "eval_success": summ.get("eval/success", math.nan),
            "eval_collisions": summ.get("eval/collisions", math.nan),
            "eval_path_ratio": summ.get("eval/path_ratio", math.nan),
            **{k: summ.get(REPORT_COLUMNS[k], math.nan) for k in EVAL_MEASURES},
            "collisions": sum(counts.learning), "rounds": len(counts.learning),
            "late_collisions": sum(late), "late_rounds": len(late),
            "lock_rounds": sum(c > LOCK_COLLISIONS for c in late),
            "wall_s": time.perf_counter() - t0}


#: The field's measures of the evaluation round a run result carries (its ``eval/*`` mean,
#: NaN without evaluation rounds), named as the report's columns
#: (:data:`hcnm_lab.core.metrics.REPORT_COLUMNS`): SPL, the outcomes, near misses, clearance.
EVAL_MEASURES = ("eval_spl", "eval_outcome_success", "eval_outcome_collision",
                 "eval_outcome_timeout", "eval_near_misses_25cm", "eval_near_misses_50cm",
                 "eval_min_clearance_m")

#: Learning rounds from this one on count as "late" (learning should have settled).
LATE_ROUND = 4
#: A late round with more collisions than this is counted as a lock.
LOCK_COLLISIONS = 100


class _Collisions(NullWriter):
    """A writer that keeps each learning round's collision count (and logs nothing)."""

    def __init__(self):
        self.learning: list[float] = []

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        if "round/collisions" in records:
            self.learning.append(records["round/collisions"])


def check_configs(scenes: list[str], learners: list[str], extra: list[str]) -> None:
    """Compose and validate every (scene, learner) config once, before any run.

    Raises:
        UserError: One line naming the pair and what is wrong (an unknown scene or
            learner, a bad override), instead of a worker's traceback for each run.
    """
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    for sc in scenes:
        for le in learners:
            ov = [f"env={sc}", f"learner={le}", "tracking=none", *extra]
            try:
                settings_from(compose(ov))
            except (UserError, HydraException, OmegaConfBaseException) as e:
                first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                raise UserError(f"env={sc} learner={le}: {first}") from None
