"""The Hydra app: ``python -m hcnm_lab env=mixed learner=hcnm``.

:func:`run` is a plain function (config in, summary out); :func:`main` wraps it with
``hydra.main`` and turns user errors into one line and exit status 2: this package's
own (:class:`~hcnm_lab.core.errors.UserError`, store failures included) and Hydra's (an
unknown key, a misspelt option, an override it cannot parse, a YAML syntax error in a
config file), whose full message ``HYDRA_FULL_ERROR=1`` keeps. In a multirun a failing
job does not stop the sweep: its run is marked FAILED (traceback attached) and the sweep
ends with a one-line count of failed jobs (:mod:`hcnm_lab.tracking.sweep`).
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from hcnm_lab.config import composition
from hcnm_lab.config.composition import CONF_DIR
from hcnm_lab.core.errors import UserError
from hcnm_lab.core.foreign_errors import (
    CONFIG_VALUE_ERRORS,
    hydra_line,
    omegaconf_line,
    os_error_line,
    worker_death_line,
)

#: Config groups ``--help`` leaves out: the tuner's own (``python -m hcnm_lab.tune``).
TUNER_GROUPS = ("search", "tune")


def help_groups() -> str:
    """The config groups a run is chosen from, each with its options, for ``--help``
    (``${hcnm_lab.help_groups:}`` in conf/config.yaml): Hydra's list without its own
    groups, the nested ones (``learner/base``, ``*/tuned``: files the configs and the
    tuner's results include) and the tuner's (:data:`TUNER_GROUPS`)."""
    from hydra.core.global_hydra import GlobalHydra

    return GlobalHydra.instance().hydra.format_config_groups(
        lambda g: "/" not in g and not g.startswith("hydra") and g not in TUNER_GROUPS)


if not OmegaConf.has_resolver("hcnm_lab.help_groups"):
    OmegaConf.register_new_resolver("hcnm_lab.help_groups", help_groups)


@dataclass
class RunResult:
    """What a run returns.

    Attributes:
        summary: ``run/*`` and ``eval/*`` values (:mod:`hcnm_lab.core.metrics`); a resumed
            run's has the same keys, read back from the store.
        rounds: Each learning round's records (none for a resumed run: nothing played).
        run_id: The store's id of the run (None when nothing is stored).
        where: With a run stored, the line that says where and how to look at it
            (:func:`hcnm_lab.tracking.ui.where_line`).
        resumed_from: With ``resume=true``, the finished run that stood in for this one.
        phase: The phase of a multi-phase experiment (``job["phase"]``), or "".
    """

    summary: dict[str, float]
    rounds: list[dict[str, float]] = field(default_factory=list)
    run_id: str | None = None
    resumed_from: str | None = None
    phase: str = ""
    where: str | None = None


def run(cfg: DictConfig, job: dict[str, str] | None = None,
        save_state: str | Path | None = None) -> RunResult:
    """One run: validate ``cfg``, build the world, play the rounds, log them.

    The store is reached before any simulation (by ``resume=true``'s question, then by
    building the writer), so an unreachable one fails first. Whatever happens afterwards the run is ended in the store: FINISHED,
    FAILED (with the traceback) or KILLED (Ctrl-C or SIGTERM; finished rounds are kept).

    Args:
        cfg: The composed config.
        job: Tags and routing for the run (see :func:`hcnm_lab.tracking.sweep.job_context`);
            read, never written.
        save_state: Write the learner's final state there (a phase hands its learner on
            to the next, :mod:`hcnm_lab.config.experiments`).

    Returns:
        The run's :class:`RunResult`; with ``resume=true`` and an identical finished run
        in the experiment, that run's summary and ``resumed_from``, without simulating.

    Raises:
        UserError: Bad config, file or name, or an unreachable store (one line).
        BaseException: Whatever stopped the run; once the store held the run, the
            exception's ``run_id`` attribute names it (:func:`run_id_of`).
    """
    from hcnm_lab.core.startup import loading

    with loading():  # imports, checks and the writer, without the collector
        from hcnm_lab.config.build import build_world
        from hcnm_lab.config.plugins import load_plugins
        from hcnm_lab.config.settings import settings_from
        from hcnm_lab.core.layout import run_layout
        from hcnm_lab.core.registry import TRACKERS
        from hcnm_lab.runner import run_rounds

        job = job or {}
        phase = str(job.get("phase", ""))
        load_plugins()
        s = settings_from(cfg)
        tracker = TRACKERS.get(s.tracking.name).obj
    done = _resumed(tracker, s, cfg, job, save_state, phase) if s.resume else None
    if done is not None:
        return done
    with loading():
        writer = tracker(s, cfg, job)  # an unreachable store fails here, before any tick
    status, world, err = "FAILED", None, None
    with _sigterm_as_interrupt():
        try:
            writer.start()
            with loading():  # the compiled kernels load from their cache
                world = build_world(s)
            writer.describe(run_layout(world))
            writer.ready()  # the store holds the run before its first tick
            summary = run_rounds(world, s.max_rounds, s.eval_rounds, writer)
            if save_state:
                world.learner.save(save_state)
            status = "FINISHED"
            rounds = summary.pop("rounds")
            return RunResult(summary, rounds, writer.run_id, phase=phase,
                             where=_where(s, cfg, job, writer.run_id))
        except KeyboardInterrupt as e:
            status, err = "KILLED", e
            raise
        except BaseException as e:
            err = e
            writer.log_error(traceback.format_exc())
            raise
        finally:
            with _signals_held():  # a second Ctrl-C must not cut the final status short
                _log_learner_state(writer, world)
                try:
                    writer.close(status)  # raises if a FINISHED run's records were not stored
                except BaseException as e:
                    err = e
                    raise
                finally:  # a background writer may learn the run's id only on the way
                    if err is not None:
                        _note_run(err, writer)


def _log_learner_state(writer: Any, world: Any) -> None:
    """The learner's final state to ``writer`` (if a world was built); a state that
    cannot be given is one warning line, never the run's outcome."""
    if world is None:
        return
    try:
        writer.log_learner_state(world.learner.state_dict())
    except Exception as e:
        print(f"warning: learner state not saved: {type(e).__name__}: {e}", file=sys.stderr)


def _resumed(tracker: Any, s: Any, cfg: DictConfig, job: dict[str, Any],
             save_state: str | Path | None, phase: str) -> RunResult | None:
    """``resume=true``: the result of a FINISHED run with this config, asked of the store
    (a tracker that keeps one says how: its ``finished_run``), never of a writer; None
    to play the run."""
    finished = getattr(tracker, "finished_run", None)
    done = finished(s, cfg, job, None if save_state is None else str(save_state)) \
        if finished else None
    if done is None:
        return None
    print(f"resume: skipped; identical config finished in run {done['resumed_from']}",
          file=sys.stderr)
    summary = {k: v for k, v in done.items() if k != "resumed_from"}
    return RunResult(summary, run_id=done["resumed_from"], resumed_from=done["resumed_from"],
                     phase=phase, where=_where(s, cfg, job, done["resumed_from"]))


def _where(s: Any, cfg: DictConfig, job: dict[str, Any], run_id: str | None) -> str | None:
    """Where the run is stored and how to look at it, one line (None: nothing stored)."""
    if not run_id:
        return None
    from hcnm_lab.tracking.spec import run_spec
    from hcnm_lab.tracking.ui import where_line

    spec = run_spec(s, None, job)
    return where_line(f"run {run_id}", spec.experiment or "", spec.uri, run_id=run_id)


def _note_run(e: BaseException, writer: Any) -> None:
    """Name the stored run on the exception that ended it."""
    if writer.run_id and getattr(e, "run_id", None) is None:
        with contextlib.suppress(AttributeError):  # (some built-in exceptions refuse)
            e.run_id = writer.run_id


def run_id_of(e: BaseException) -> str | None:
    """The id of the stored run that ``e`` stopped (see :func:`run`), or None."""
    return getattr(e, "run_id", None)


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
    from hcnm_lab.tracking.sweep import job_context

    job = job_context()
    in_sweep = bool(job.get("sweep_id"))
    label = f"job {job.get('job_num')} ({job.get('overrides') or 'no overrides'})"
    try:
        try:
            result = _run_job(cfg, job)
        except CONFIG_VALUE_ERRORS as e:  # e.g. seed=${foo}: resolved in the run
            raise UserError(omegaconf_line(e)) from e
    except UserError as e:
        if not in_sweep:
            print(f"error: {e}", file=sys.stderr)
            sys.exit(2)
        print(f"error: {label}: {e}", file=sys.stderr)  # said before anything can fail
        _record(job, label, "FAILED", str(e), traceback.format_exc(), run_id=run_id_of(e))
        return math.nan
    except KeyboardInterrupt as e:
        _record(job, label, "KILLED", "interrupted", run_id=run_id_of(e))
        raise
    except Exception as e:
        if not in_sweep:
            raise
        return _failed_job(e, job, label)
    _record(job, label, "SKIPPED" if result.resumed_from else "FINISHED", run_id=result.run_id)
    if not in_sweep:
        _say_where(result)
    return float(result.summary["run/success"])


def _say_where(result: RunResult) -> None:
    """A single run's last line: where it is stored and how to look at it."""
    if result.where:
        print(result.where, flush=True)


def _failed_job(e: Exception, job: dict[str, Any], label: str) -> float:
    """A sweep job that raised ``e``: one line naming it and where its traceback is,
    recorded FAILED; the sweep goes on (NaN for the job's result)."""
    where = Path(job["output_dir"]) / "error.txt" if job.get("output_dir") else "the run"
    print(f"error: {label} failed: {type(e).__name__}: {e} (traceback: {where})",
          file=sys.stderr)
    _record(job, label, "FAILED", f"{type(e).__name__}: {e}", traceback.format_exc(),
            run_id=run_id_of(e))
    return math.nan


def _record(job: dict[str, Any], label: str, status: str, *args: Any, **kwargs: Any) -> None:
    """:func:`hcnm_lab.tracking.sweep.record_job`; a status file that cannot be written (a
    full disk) is one warning line, not the job's exception: the sweep then counts the
    job as not reported, asks the store for its run, and exits 1 unless it finished."""
    from hcnm_lab.core.errors import os_line
    from hcnm_lab.tracking.sweep import record_job

    try:
        record_job(job, status, *args, **kwargs)
    except OSError as e:
        print(f"warning: {label}: {os_line(e, f'its {status} status file not written')}",
              file=sys.stderr)


def _run_job(cfg: DictConfig, job: dict[str, Any]) -> RunResult:
    """One job: a plain run, or every phase of a multi-phase experiment (transfer); the
    result of the last."""
    from hcnm_lab.config.scene_file import resolve

    overrides, choice = job_overrides()
    exp = cfg.get("experiment", {})
    if not (exp.get("phases") or exp.get("arms")):
        return run(resolve(cfg, overrides, choice), job)
    from hydra import compose

    from hcnm_lab.config.compose_cache import compose_reusing
    from hcnm_lab.config.experiments import run_phases

    def composed(lines: list[str]) -> DictConfig:
        return compose(config_name="config", overrides=lines)

    # each phase's config composed once per config-group choice in this worker, and
    # resolved with the overrides it was composed from
    results = run_phases(cfg, job, overrides, run,
                         lambda ovs: resolve(compose_reusing(composed, ovs, where="phase"),
                                             ovs),
                         state_dir=job.get("output_dir"))
    return results[-1]


def job_overrides() -> tuple[list[str], str | None]:
    """The running Hydra job's command-line overrides and ``env`` choice: the app's one
    read of Hydra's state for a run (:func:`hcnm_lab.config.scene_file.resolve` takes them as
    arguments). With an experiment preset the choice is None: its phases compose scenes
    of their own, which the job's choice does not describe."""
    from hydra.core.hydra_config import HydraConfig

    from hcnm_lab.tracking.sweep import overrides_of

    hc = HydraConfig.get()
    choices = hc.runtime.choices
    return overrides_of(hc.overrides.task), \
        None if choices.get("experiment") else choices.get("env")


#: Flags after which Hydra runs no job (help, the config printed, shell completion).
_NO_JOB_FLAGS = ("-h", "--help", "-hh", "--hydra-help", "-c", "--cfg", "-i", "--info",
                 "-sc", "--shell-completion", "--version", "-m", "--multirun")
#: Override keys after which this process may run no job of its own, or run a sweep
#: (whose callback starts a helper itself where the jobs run in this process).
_NO_RUN_KEYS = ("experiment", "hydra.mode", "hydra/launcher")
#: The tracking overrides that keep the default, logging to MLflow from a helper.
_BACKGROUND_VALUES = {"tracking": "mlflow", "tracking.name": "mlflow",
                      "tracking.background": "true"}


def _run_tracks_in_background(argv: Sequence[str]) -> bool:
    """Whether this command line is one run that logs to MLflow from a helper process
    (the default), as far as the command line says: then the helper is started before
    Hydra composes the config. A guess only decides when the helper starts: a helper
    no run takes is killed at exit, and a run that finds none starts one."""
    for arg in argv:
        if arg in _NO_JOB_FLAGS or arg.split("=")[0] in _NO_JOB_FLAGS:
            return False
        key, _, value = arg.lstrip("+~").partition("=")
        if key in _NO_RUN_KEYS:
            return False
        if key in _BACKGROUND_VALUES and value.lower() != _BACKGROUND_VALUES[key]:
            return False
    return True


def main() -> None:
    """Console entry point (``python -m hcnm_lab`` / ``hcnm-lab``)."""
    if len(sys.argv) > 1 and sys.argv[1] == "plugins":
        _plugins()
        return
    import hydra

    from hcnm_lab.config.scene_file import path_overrides

    sys.argv[1:] = path_overrides(sys.argv[1:])  # env=path/to/scene.yaml: a scene file
    # Hydra prints its own errors as a trimmed traceback unless HYDRA_FULL_ERROR=1, in
    # which case it raises them: have it raise, and print one line here unless the user
    # asked for the full error. (Processes started meanwhile inherit the variable; they
    # are this app's helpers and workers, whose errors are handled in _task.)
    given = os.environ.get("HYDRA_FULL_ERROR")
    os.environ["HYDRA_FULL_ERROR"] = "1"
    from hcnm_lab.config.compose_cache import compose_once_per_command
    from hcnm_lab.core.files import bound_omegaconf_loads

    bound_omegaconf_loads()  # Hydra reads the config group files within bounds
    compose_once_per_command()  # Hydra composes the command line twice, from scratch
    if _run_tracks_in_background(sys.argv[1:]):
        from hcnm_lab.tracking.background import prewarm

        prewarm()  # the helper imports MLflow while Hydra composes and the world is built
    try:
        hydra.main(version_base="1.3", config_path=CONF_DIR, config_name="config")(_task)()
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        sys.exit(130)
    except Exception as e:
        if given == "1":
            raise
        _exit_in_one_line(e)
    finally:
        if given is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = given


def _plugins() -> None:
    """``python -m hcnm_lab plugins``: what each installed plugin registers."""
    from hcnm_lab.config.plugins import describe

    try:
        print(describe())
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)


def _exit_in_one_line(e: Exception) -> None:
    """Say ``e`` in one line and exit: 1 for a worker that died or a file the system
    refused (not the input's fault, as a sweep with failed jobs), 2 for what Hydra
    refused in the input; re-raise what neither says."""
    died = worker_death_line(e) or os_error_line(e)
    if died is not None:
        print(f"error: {died}", file=sys.stderr)
        sys.exit(1)
    line = hydra_line(e, CONF_DIR, lambda: composition.compose([]))
    if line is None:
        raise e
    print(f"error: {line}", file=sys.stderr)
    sys.exit(2)
