"""The Hydra app: ``python -m hcnm_lab env=mixed learner=hcnm``.

:func:`run` is a plain function (config in, summary out); :func:`main` wraps it with
``hydra.main`` and turns user errors into one line and exit status 2. In a multirun a
failing job does not stop the sweep: its run is marked FAILED (traceback attached) and
the sweep ends with a one-line count of failed jobs (:mod:`hcnm_lab.tracking.sweep`).
"""

from __future__ import annotations

import contextlib
import math
import signal
import sys
import threading
import traceback
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from hcnm_lab.errors import UserError

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


def compose(overrides: Sequence[str] = ()) -> DictConfig:
    """The app's config composed with ``overrides``, plugins loaded, without starting a
    Hydra job (no output folder): for benchmarks, notebooks, tests and the Gymnasium
    environment. Inside a running Hydra app, that app's config loader is used. A scene
    file can be given by path: ``env=path/to/scene.yaml`` or ``env.file=...``
    (:mod:`hcnm_lab.scene_file`)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from hcnm_lab.plugins import load_plugins
    from hcnm_lab.scene_file import path_overrides, resolve

    load_plugins()
    overrides = path_overrides(overrides)  # env=path/to/scene.yaml -> env.file=...
    if GlobalHydra.instance().is_initialized():
        cfg = hydra_compose("config", overrides=overrides, return_hydra_config=True)
    else:
        with initialize_config_dir(CONF_DIR, version_base="1.3"):
            cfg = hydra_compose("config", overrides=overrides, return_hydra_config=True)
    return resolve(cfg, overrides)  # env.file read, env.name checked; hydra block dropped


def run(cfg: DictConfig, job: dict[str, str] | None = None) -> dict[str, Any]:
    """One run: validate ``cfg``, build the world, play the rounds, log them.

    The writer is built first, so an unreachable tracking store fails before any
    simulation. Whatever happens afterwards the run is ended in the store: FINISHED,
    FAILED (with the traceback) or KILLED (Ctrl-C or SIGTERM; finished rounds are kept).

    Args:
        cfg: The composed config.
        job: Tags and routing for the run (see :func:`hcnm_lab.tracking.sweep.job_context`);
            ``run_id`` is added once the store holds the run.

    Returns:
        The run summary (``run/*`` and ``eval/*`` values, and ``rounds``); with
        ``resume=true`` and an identical finished run in the experiment, that run's
        ``run/*`` metrics and ``resumed_from`` instead, without simulating.

    Raises:
        UserError: Bad config, file or name, or an unreachable store (one line).
    """
    from hcnm_lab.build import build_world
    from hcnm_lab.config import settings_from
    from hcnm_lab.plugins import load_plugins
    from hcnm_lab.registry import TRACKERS
    from hcnm_lab.runner import run_rounds

    job = job if job is not None else {}
    load_plugins()
    s = settings_from(cfg)
    writer = TRACKERS.get(s.tracking.name).obj(s, cfg, job)
    if s.resume:
        done = writer.finished_run()
        if done is not None:
            writer.close()  # nothing was started: this only frees the writer
            print(f"resume: skipped; identical config finished in run {done['resumed_from']}",
                  file=sys.stderr)
            return done
    status, world = "FAILED", None
    with _sigterm_as_interrupt():
        try:
            writer.start()
            if writer.run_id:
                job["run_id"] = writer.run_id
            world = build_world(s)
            writer.bind(world)
            summary = run_rounds(world, s.max_rounds, s.eval_rounds, writer)
            if job.get("save_state"):  # a phase hands its learner on (experiments.py)
                world.learner.save(job["save_state"])
            status = "FINISHED"
            return summary
        except KeyboardInterrupt:
            status = "KILLED"
            raise
        except BaseException:
            writer.log_error(traceback.format_exc())
            raise
        finally:
            with _signals_held():  # a second Ctrl-C must not cut the final status short
                if world is not None:
                    try:
                        writer.log_learner_state(world.learner)
                    except Exception as e:
                        print(f"warning: learner state not saved: {type(e).__name__}: {e}",
                              file=sys.stderr)
                writer.close(status)
                if writer.run_id:  # a background writer learns it on the way
                    job["run_id"] = writer.run_id


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM (a scheduler's stop, ``kill``) ends the run like Ctrl-C: as KILLED."""
    if not _in_main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Ignore SIGINT and SIGTERM while the run's final status is written."""
    if not _in_main_thread():
        yield
        return
    old = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _task(cfg: DictConfig) -> float:
    from hcnm_lab.tracking.sweep import job_context, record_job

    job = job_context()
    in_sweep = bool(job.get("sweep_id"))
    label = f"job {job.get('job_num')} ({job.get('overrides') or 'no overrides'})"
    try:
        summary = _run_job(cfg, job)
    except UserError as e:
        if not in_sweep:
            print(f"error: {e}", file=sys.stderr)
            sys.exit(2)
        record_job(job, "FAILED", str(e), traceback.format_exc())
        print(f"error: {label}: {e}", file=sys.stderr)
        return math.nan
    except KeyboardInterrupt:
        record_job(job, "KILLED", "interrupted")
        raise
    except Exception as e:
        if not in_sweep:
            raise
        record_job(job, "FAILED", f"{type(e).__name__}: {e}", traceback.format_exc())
        where = Path(job["output_dir"]) / "error.txt" if job.get("output_dir") else "the run"
        print(f"error: {label} failed: {type(e).__name__}: {e} (traceback: {where})",
              file=sys.stderr)
        return math.nan
    record_job(job, "SKIPPED" if "resumed_from" in summary else "FINISHED")
    return float(summary["run/success"])


def _run_job(cfg: DictConfig, job: dict[str, Any]) -> dict[str, Any]:
    """One job: a plain run, or every phase of a multi-phase experiment (transfer)."""
    exp = cfg.get("experiment", {})
    if not (exp.get("phases") or exp.get("arms")):
        return run(cfg, job)
    from hydra import compose
    from hydra.core.hydra_config import HydraConfig

    from hcnm_lab.experiments import run_phases

    overrides = list(HydraConfig.get().overrides.task)
    summaries = run_phases(cfg, job, overrides, run,
                           lambda ovs: compose(config_name="config", overrides=ovs),
                           state_dir=job.get("output_dir"))
    return summaries[-1]


def main() -> None:
    """Console entry point (``python -m hcnm_lab`` / ``hcnm-lab``)."""
    if len(sys.argv) > 1 and sys.argv[1] == "plugins":
        from hcnm_lab.plugins import describe

        try:
            print(describe())
        except UserError as e:
            print(f"error: {e}", file=sys.stderr)
            sys.exit(2)
        return
    import hydra

    from hcnm_lab.scene_file import path_overrides

    sys.argv[1:] = path_overrides(sys.argv[1:])  # env=path/to/scene.yaml: a scene file
    try:
        hydra.main(version_base="1.3", config_path=CONF_DIR, config_name="config")(_task)()
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        sys.exit(130)
