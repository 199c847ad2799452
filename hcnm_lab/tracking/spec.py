"""A run as the MLflow writer sees it: :class:`RunSpec`, plain data built from the
settings, the resolved config and the job's tags and routing, without importing MLflow
(so it can be pickled to the tracking helper process)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from hcnm_lab.tracking import store
from hcnm_lab.tracking.ui import GROUP_TAG

#: Keys of the ``job`` dict that route a job (where its run is stored, under which
#: parent, where its files go) or that the sweep records of it, rather than tags.
ROUTING_KEYS = ("tracking_uri", "experiment_id", "parent_run_id", "output_dir", "run_id")


@dataclass
class RunSpec:
    """Everything a writer needs to log one run, as plain data.

    Attributes:
        uri: The store.
        experiment: Experiment name (found or created when the writer opens), unless
            ``experiment_id`` is given (a sweep's job: the sweep made it).
        run_name, tags: The run's display name and tags.
        config: The resolved config as plain data (logged flattened as params, and as
            ``config.yaml``).
        dt: Seconds per tick (trajectory times are derived from integer ticks).
        output_dir: The Hydra job's output folder (holds ``.hydra/`` and the staging
            folder); None stages in a temporary folder.
        artifacts, figures: Log artifacts at all; draw the two figures (the config's
            ``tracking.figures``; null: not in a sweep's jobs).
        flush_interval_s: How long a deferring writer (the helper's) may hold finished
            rounds before storing them together.
        steps: (step, evaluation) of every round the run will play (the figures are
            laid out for them before the first round).
        cwd: The run's working directory (relative paths, such as MLflow's default
            artifact root ``./mlruns``, are taken from it wherever the writer runs).
    """

    uri: str
    experiment: str | None
    experiment_id: str | None
    run_name: str
    tags: dict[str, str]
    config: dict[str, Any]
    dt: float
    output_dir: str | None = None
    artifacts: bool = True
    figures: bool = True
    flush_interval_s: float = 1.0
    steps: list[tuple[int, bool]] = field(default_factory=list)
    cwd: str = field(default_factory=os.getcwd)


def single_runs_only(setting: bool | None, job: dict | None) -> bool:
    """A tracking setting whose null means on for a single run and off in a sweep's jobs
    (``tracking.figures``, ``tracking.progress``); true or false as set."""
    return bool(setting if setting is not None else not (job or {}).get("sweep_id"))


def run_spec(settings: Any, cfg: Any = None, job: dict | None = None) -> RunSpec:
    """The :class:`RunSpec` of a run from its settings, config and job (tags, routing)."""
    from omegaconf import OmegaConf

    job = dict(job or {})
    t = settings.tracking
    container = OmegaConf.to_container(cfg, resolve=True) if cfg is not None else {}
    tags = store.base_tags()
    tags.update({"learner": settings.learner.name, "scene": settings.env.name,
                 "seed": str(settings.seed), "config_hash": store.config_hash(container),
                 GROUP_TAG: settings.learner.name})  # the UI's group (tracking/ui.py)
    tags.update({k: v for k, v in job.items() if k not in ROUTING_KEYS})
    if job.get("parent_run_id"):
        tags["mlflow.parentRunId"] = job["parent_run_id"]
    name = f"{settings.learner.name}-{settings.env.name}-s{settings.seed}"
    if job.get("job_num"):
        name += f"-j{job['job_num']}"
    m, e = int(settings.max_rounds), int(settings.eval_rounds)
    return RunSpec(
        uri=store.resolve_uri(t.uri, job.get("tracking_uri")),
        experiment=store.experiment_name(t.experiment, settings.experiment.name,
                                         settings.env.name),
        experiment_id=job.get("experiment_id") or None,
        run_name=name, tags=store.clip_tags(tags), config=container, dt=settings.sim.dt,
        output_dir=job.get("output_dir"), artifacts=bool(t.artifacts),
        figures=single_runs_only(t.figures, job),
        flush_interval_s=float(t.flush_interval_s),
        steps=[(i, False) for i in range(1, m + 1)] + [(m + i, True) for i in range(1, e + 1)])
