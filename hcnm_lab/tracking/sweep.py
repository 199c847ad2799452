"""Multirun glue: one parent MLflow run per sweep, job context, and the failure count.

:class:`SweepCallback` is registered in ``conf/config.yaml`` (``hydra.callbacks``). When
a multirun starts, in the launching process and before any job, it has the sweep's
parent run created (so the SQLite store and the experiment are created once, and jobs
never race to create them) by a helper process
(:class:`~hcnm_lab.tracking.parent_run.ParentRun`), while the covering sweeper checks the
jobs' configs; right before the launch (:func:`before_launch`) it hands every job the
sweep id, the parent run, the experiment and the store URI through
``hydra.job.env_set``, which every launcher (basic, joblib, Ray,
submitit) ships with the job's config and which Hydra restores after each job, so nothing
leaks into the next job of a reused worker. Each job writes ``hcnm_status.json`` into its
output folder. While the jobs run, a thread of the launching process watches those files
and prints a line whenever a job ends (:class:`Progress`: jobs done of total, failures so
far), whichever launcher runs the jobs, as long as their output folders are on a file
system the launching process sees. When the multirun ends the callback prints one line
counting the failed jobs, lists them in ``<sweep dir>/failed_jobs.txt``, ends the parent
run and exits with status 1 if any job failed.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import math
import os
import signal
import sys
import threading
import time
import uuid
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from hcnm_lab.core.errors import UserError, os_line
from hcnm_lab.tracking import store

ENV_SWEEP_ID = "HCNM_SWEEP_ID"
ENV_PARENT_RUN = "HCNM_PARENT_RUN_ID"
ENV_EXPERIMENT = "HCNM_EXPERIMENT_ID"
ENV_URI = "HCNM_TRACKING_URI"
#: Environment variable -> key of the job dict handed to :func:`hcnm_lab.app.run`.
ENV_TO_JOB = {ENV_SWEEP_ID: "sweep_id", ENV_PARENT_RUN: "parent_run_id",
              ENV_EXPERIMENT: "experiment_id", ENV_URI: "tracking_uri"}
STATUS_FILE = "hcnm_status.json"
FAILED_LIST = "failed_jobs.txt"
#: Seconds between two looks at the sweep folder for finished jobs.
PROGRESS_INTERVAL_S = 1.0


def new_sweep_id() -> str:
    """A sortable, unique sweep id: ``YYYYmmdd-HHMMSS-<6 hex>``."""
    return time.strftime("%Y%m%d-%H%M%S") + "-" + uuid.uuid4().hex[:6]


def overrides_of(node: Any) -> list[str]:
    """Hydra's override strings as typed (``seed=${foo}`` is an override, not an
    interpolation to resolve here: the run reports it, with its key)."""
    return [str(o) for o in OmegaConf.to_container(node, resolve=False)]


def job_context() -> dict[str, str]:
    """The running Hydra job as a ``job`` dict for :func:`hcnm_lab.app.run` (its tags and
    routing; the run reads it and never writes to it).

    Keys: ``overrides`` (the job's override string), ``output_dir``, ``worker_pid``; in
    a multirun also ``job_num``, ``sweep_id`` and, when the sweep logs to MLflow,
    ``parent_run_id``, ``experiment_id`` and ``tracking_uri``. Empty outside Hydra.
    """
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized():
        return {}
    hc = HydraConfig.get()
    job = {"overrides": " ".join(overrides_of(hc.overrides.task)), "output_dir": str(hc.runtime.output_dir),
           "worker_pid": str(os.getpid())}
    if hc.mode == RunMode.MULTIRUN:
        job["job_num"] = str(hc.job.num)
        job["sweep_id"] = Path(str(hc.sweep.dir)).name
        for env, key in ENV_TO_JOB.items():
            if os.environ.get(env):
                job[key] = os.environ[env]
    return job


def record_job(job: dict[str, str], status: str, error: str = "", trace: str = "",
               run_id: str | None = None) -> None:
    """Write the job's ``hcnm_status.json`` (with ``run_id``, the job's stored run); for
    a sweep job that failed before its MLflow run existed (a config error, say), create
    that run as FAILED with the traceback."""
    if not job.get("output_dir"):
        return
    job = {**job, "run_id": run_id or ""}
    if status == "FAILED" and not run_id and job.get("parent_run_id"):
        try:
            job["run_id"] = _failed_run(job, error, trace)
        except Exception as e:  # the status file below still records the failure
            print(f"warning: could not log failed job {job.get('job_num')} to MLflow: "
                  f"{type(e).__name__}: {e}", file=sys.stderr)
    out = Path(job["output_dir"])
    out.mkdir(parents=True, exist_ok=True)
    if trace:
        (out / "error.txt").write_text(trace)
    info = {k: job.get(k, "") for k in ("sweep_id", "job_num", "overrides", "run_id")}
    info.update(status=status, error=error)
    (out / STATUS_FILE).write_text(json.dumps(info))


def _status(path: Path) -> dict[str, Any] | None:
    """A job's status file, or None while it is being written (or is not one)."""
    from hcnm_lab.core.files import Bound, load_json

    try:
        info = load_json(path, "sweep", "job status", Bound(bytes=1 << 16))
    except UserError:
        return None
    return info if isinstance(info, dict) else None


def _failed_run(job: dict[str, str], error: str, trace: str) -> str:
    c = store.open_store(job["tracking_uri"])
    tags = store.base_tags()
    tags.update({k: job[k] for k in ("sweep_id", "job_num", "overrides", "worker_pid")
                 if k in job})
    tags.update({"mlflow.parentRunId": job["parent_run_id"], "error": error})
    run = c.create_run(job["experiment_id"], tags=store.clip_tags(tags),
                       run_name=f"job-{job.get('job_num', '?')}")
    tmp = Path(job["output_dir"]) / "error.txt"
    tmp.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text(trace or error)
    c.log_artifact(run.info.run_id, str(tmp))
    c.set_terminated(run.info.run_id, "FAILED")
    return run.info.run_id


class Progress:
    """Prints ``sweep <id>: 3 of 12 jobs done, 1 failed (42 s)`` each time another job of
    the sweep has written its status file.

    :meth:`check` looks once (each file is read once); :meth:`start` looks every
    :data:`PROGRESS_INTERVAL_S` seconds from a daemon thread until :meth:`stop`.
    """

    def __init__(self, sweep_dir: Path, sweep_id: str, total: int | None,
                 stream: Any = None, interval: float = PROGRESS_INTERVAL_S):
        self.sweep_dir, self.sweep_id, self.total = Path(sweep_dir), sweep_id, total
        self.stream = stream or sys.stderr
        self.interval = interval
        self.status: dict[Path, str] = {}
        self._shown: tuple[int, int] = (0, 0)
        self._t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    def counts(self) -> tuple[int, int]:
        """(jobs done, of which failed or killed) so far."""
        failed = sum(1 for st in self.status.values() if st in ("FAILED", "KILLED"))
        return len(self.status), failed

    def _read(self) -> None:
        for f in self.sweep_dir.rglob(STATUS_FILE) if self.sweep_dir.is_dir() else ():
            if f in self.status:
                continue
            info = _status(f)
            if info is None:
                continue  # being written: read at the next look
            if info.get("sweep_id") == self.sweep_id:
                self.status[f] = str(info.get("status", ""))

    def finished(self) -> int:
        """Jobs whose status file says FINISHED or SKIPPED (read again, nothing shown): a
        job of several phases is several runs, one job."""
        with self._lock:
            self._read()
            return sum(1 for st in self.status.values() if st in ("FINISHED", "SKIPPED"))

    def check(self) -> None:
        """Read the status files not read yet; print a line if more jobs are done."""
        with self._lock:
            self._read()
            done, failed = self.counts()
            if (done, failed) == self._shown:
                return
            self._shown = (done, failed)
            of = "?" if self.total is None else str(max(self.total, done))
            print(f"sweep {self.sweep_id}: {done} of {of} jobs done, {failed} failed "
                  f"({time.perf_counter() - self._t0:.0f} s)", file=self.stream, flush=True)

    def start(self) -> None:
        """Look every :attr:`interval` seconds until :meth:`stop`."""
        def watch() -> None:
            while not self._stop.wait(self.interval):
                with contextlib.suppress(Exception):  # progress must never end a sweep
                    self.check()

        self._thread = threading.Thread(target=watch, name="hcnm-sweep-progress", daemon=True)
        self._thread.start()

    def stop(self, last_look: bool = True) -> None:
        """Stop watching, after a last look unless ``last_look`` is false."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if last_look:
            with contextlib.suppress(Exception):
                self.check()


def _quote(value: str) -> str:
    """``value`` as a quoted Hydra override value."""
    return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"


def _sweep_values(config: DictConfig, key: str) -> list[str] | None:
    """The values a sweep override gives ``key`` (``env=static,mixed``), or None."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    for o in parser.parse_overrides(overrides_of(config.hydra.overrides.task)):
        if o.get_key_element().lstrip("+~") == key and o.is_sweep_override():
            return [str(v) for v in o.sweep_string_iterator()]
    return None


def _sweeper(config: DictConfig) -> Any:
    """The sweep's sweeper class, or None if it cannot be imported here."""
    from hydra.utils import get_class

    try:
        return get_class(OmegaConf.select(config, "hydra.sweeper._target_") or "")
    except (ImportError, ValueError):
        return None


def count_jobs(config: DictConfig) -> int | None:
    """How many jobs the basic sweeper, or one built on it (``hydra/sweeper=covering``),
    will launch (None for other sweepers)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from hcnm_lab.core.hydra_internals import basic_sweeper

    BasicSweeper, _ = basic_sweeper()

    sweeper = _sweeper(config)
    if not (isinstance(sweeper, type) and issubclass(sweeper, BasicSweeper)):
        return None
    params = OmegaConf.select(config, "hydra.sweeper.params") or {}
    args = [f"{k}={v}" for k, v in params.items()] + overrides_of(config.hydra.overrides.task)
    overrides = OverridesParser.create().parse_overrides(args)
    batches = BasicSweeper.split_arguments(overrides, None)
    return sum(len(b) for b in batches)


def _jobs_run_here(config: DictConfig) -> bool:
    """Whether the sweep's jobs run in this process (the basic launcher)."""
    from hcnm_lab.core.hydra_internals import BASIC_LAUNCHER

    return OmegaConf.select(config, "hydra.launcher._target_") == BASIC_LAUNCHER


class SweepCallback(Callback):
    """Creates the sweep's parent MLflow run before the jobs start and ends it after,
    with a one-line count of the failed jobs."""

    def __init__(self) -> None:
        self.sweep_id = ""
        self.parent_run_id: str | None = None
        self.uri = ""
        self._t0 = 0.0
        self._old_term: Any = None
        self._progress: Progress | None = None
        self._parent: Any = None  # the ParentRun while the sweep runs
        self._experiment = ""
        self._n_jobs: int | None = None

    def __getstate__(self) -> dict[str, Any]:
        """Launchers ship the callback to their workers: without the progress watcher,
        a thread of the launching process, and without the parent run's helper, which
        only the launching process talks to. (An MLflow client held here once made every
        worker import MLflow to unpickle it, about 1.5 s of each worker's start.)"""
        state = dict(self.__dict__)
        state["_progress"] = None
        state["_parent"] = None  # the launching process's helper
        return state

    # -- Hydra hooks -----------------------------------------------------------------
    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        """Parent run, job environment, SIGTERM as Ctrl-C. A user error exits (2) here,
        in one line, before any job runs."""
        try:
            self._start(config)
        except UserError as e:
            print(f"error: {e}", file=sys.stderr)
            raise SystemExit(2) from None

    def on_job_end(self, config: DictConfig, job_return: Any, **kwargs: Any) -> None:
        """The job's result goes back to the launching process without its two configs,
        which nothing there reads (the sweepers read the return value): a few hundred
        bytes instead of about 40 KB, so joblib sends it in one write. A worker killed
        while it sent a larger one left half a message in the result pipe, on which
        joblib's reader then waited forever, and the sweep hung (2 of 132 kills of a
        worker here; tests/test_sweep.py kills one)."""
        job_return.cfg = None
        job_return.hydra_cfg = None

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        """Count the jobs' outcomes, end the parent run, exit 1 if any job failed."""
        failed = self._finish(config)
        if failed:
            raise SystemExit(1)

    # -- the work --------------------------------------------------------------------
    def _start(self, config: DictConfig) -> None:
        self._t0 = time.perf_counter()
        self.sweep_id = new_sweep_id()
        self._n_jobs = n_jobs = count_jobs(config)
        t = config.get("tracking") or {}
        if t.get("name") == "mlflow":
            from hcnm_lab.tracking.parent_run import ParentRun

            self.uri = store.resolve_uri(t.get("uri"))
            store.check_reachable(self.uri)  # a bad store fails here, in one line
            scenes = _sweep_values(config, "env") or [str(config.env.name)]
            name = store.experiment_name(t.get("experiment"),
                                         OmegaConf.select(config, "experiment.name"),
                                         "+".join(scenes))
            tags = store.base_tags()
            tags.update({
                "sweep_id": self.sweep_id, "sweep_parent": "true",
                "overrides": " ".join(overrides_of(config.hydra.overrides.task)),
                "launcher": str(OmegaConf.select(config, "hydra.launcher._target_") or ""),
                "sweep_dir": str(Path(str(config.hydra.sweep.dir)).resolve()),
                "jobs": "" if n_jobs is None else str(n_jobs),
            })
            # made by a helper process while this one checks the jobs' configs: the
            # jobs' own helper when they run here (MLflow imported once, not twice)
            here = bool(t.get("background", True)) and _jobs_run_here(config)
            self._parent = ParentRun(self.uri, name, store.clip_tags(tags),
                                     f"sweep-{self.sweep_id}", jobs_here=here)
            self._experiment = name
            atexit.register(self._abandon)
        if threading.current_thread() is threading.main_thread():
            self._old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
        if getattr(_sweeper(config), "calls_before_launch", False):
            _BEFORE_LAUNCH[:] = [lambda: self._launching(config)]  # none of an earlier sweep
        else:
            self._launching(config)

    def _launching(self, config: DictConfig) -> None:
        """Right before the jobs are launched: wait for the parent run, hand every job
        the sweep's environment, say where the runs go, start the progress lines."""
        env = {ENV_SWEEP_ID: self.sweep_id}
        where = "tracking off"
        if self._parent is not None:
            try:
                self._parent.ready()
            except UserError:
                self._parent.close()
                self._parent = None
                raise
            self.parent_run_id = self._parent.run_id
            env.update({ENV_PARENT_RUN: self.parent_run_id,
                        ENV_EXPERIMENT: self._parent.experiment_id, ENV_URI: self.uri})
            where = (f"mlflow experiment {self._experiment!r} at {self.uri}, parent run "
                     f"{self.parent_run_id}")
        with read_write(config.hydra), open_dict(config.hydra):
            hydra_overrides = overrides_of(config.hydra.overrides.hydra)
            hydra_overrides += [f"++hydra.job.env_set.{k}={_quote(v)}" for k, v in env.items()]
            config.hydra.overrides.hydra = hydra_overrides
        n_jobs = self._n_jobs
        jobs = "?" if n_jobs is None else str(n_jobs)
        print(f"sweep {self.sweep_id}: {jobs} jobs -> {where}", file=sys.stderr, flush=True)
        self._progress = Progress(Path(str(config.hydra.sweep.dir)), self.sweep_id, n_jobs)
        self._progress.start()

    def _finish(self, config: DictConfig) -> int:
        self._stop_watching()
        sweep_dir = Path(str(config.hydra.sweep.dir))
        n_expected = count_jobs(config)
        jobs = self._collect(sweep_dir, n_expected)
        total = max(n_expected or 0, len(jobs))
        by = {s: [j for j in jobs.values() if j["status"] == s]
              for s in ("FINISHED", "SKIPPED", "FAILED", "KILLED")}
        failed = by["FAILED"] + by["KILLED"]
        missing = total - len(jobs)
        if failed or missing:
            line, bad_listing = self._list_failed(sweep_dir, failed, missing, total)
        else:
            bad_listing = None
            skipped = f" ({len(by['SKIPPED'])} skipped by resume)" if by["SKIPPED"] else ""
            line = f"sweep {self.sweep_id}: all {total} jobs finished{skipped}"
        print(line, file=sys.stderr, flush=True)
        if self.parent_run_id is not None:
            parent = self.parent_run_id
            self._end_parent(total, by, missing, bad_listing)
            self._say_where(parent)
        return len(failed) + missing

    def _stop_watching(self) -> None:
        """Stop the progress lines (with a last look) and give SIGTERM back its handler."""
        if self._progress is not None:
            self._progress.stop()
            self._progress = None
        if self._old_term is not None:
            signal.signal(signal.SIGTERM, self._old_term)
            self._old_term = None

    def _list_failed(self, sweep_dir: Path, failed: list[dict[str, str]], missing: int,
                     total: int) -> tuple[str, Path | None]:
        """Write :data:`FAILED_LIST`; the line that counts the failed jobs, and the list
        for the parent run (None if it could not be written)."""
        listing = sweep_dir / FAILED_LIST
        rows = [f"{j['job_num']}\t{j['status']}\t{j.get('run_id', '')}\t{j['overrides']}"
                f"\t{j.get('error', '')}" for j in sorted(failed, key=_num)]
        extra = f", {missing} did not report" if missing else ""
        try:
            listing.write_text("job\tstatus\trun_id\toverrides\terror\n"
                               + "\n".join(rows) + "\n")
            where, written = f"see {listing}", listing
        except OSError as e:  # a full disk: the parent run is still ended below
            where, written = os_line(e, f"{listing.name} not written"), None
        return (f"sweep {self.sweep_id}: {len(failed)} of {total} jobs failed{extra}; "
                f"{where}"), written

    def _say_where(self, parent: str) -> None:
        """The line that says where the sweep's runs are (its parent run ``parent``)."""
        from hcnm_lab.tracking.ui import where_line

        print(where_line(f"sweep {self.sweep_id} (parent run {parent})",
                         self._experiment or "", self.uri or "", sweep_id=self.sweep_id),
              flush=True)

    def _collect(self, sweep_dir: Path,
                 expected: int | None = None) -> dict[str, dict[str, str]]:
        """Job number -> outcome, from the status files, and from MLflow for jobs whose
        file is not here (a cluster node without the shared folder). MLflow is not asked
        when every one of the ``expected`` jobs has its file: its search reads every
        child run whole (2 s for the paper sweep's 240)."""
        jobs = self._reported(sweep_dir)
        if expected is not None and all(str(n) in jobs for n in range(expected)):
            return jobs
        if self._parent is not None:
            self._add_unreported(jobs)
        return jobs

    def _reported(self, sweep_dir: Path) -> dict[str, dict[str, str]]:
        """Job number -> outcome, from this sweep's status files in ``sweep_dir``."""
        jobs: dict[str, dict[str, str]] = {}
        for f in sweep_dir.rglob(STATUS_FILE):
            info = _status(f)
            if info is None:
                continue
            if info.get("sweep_id") == self.sweep_id:
                jobs[str(info.get("job_num"))] = info
        return jobs

    def _add_unreported(self, jobs: dict[str, dict[str, str]]) -> None:
        """Add to ``jobs`` the outcomes the store holds of jobs without a status file (a
        run left RUNNING or SCHEDULED failed)."""
        try:
            children = self._parent.children()
        except UserError:
            children = []
        for r in children:
            num = r["job_num"]
            if num is not None and num not in jobs:
                status = {"RUNNING": "FAILED", "SCHEDULED": "FAILED"}.get(
                    r["status"], r["status"])
                jobs[num] = {**r, "status": status}

    def _end_parent(self, total: int, by: dict[str, list], missing: int,
                    listing: Path | None) -> None:
        values = {"sweep/jobs": total, "sweep/finished": len(by["FINISHED"]),
                  "sweep/skipped": len(by["SKIPPED"]), "sweep/failed": len(by["FAILED"]),
                  "sweep/killed": len(by["KILLED"]), "sweep/missing": missing,
                  "sweep/wall_time_s": time.perf_counter() - self._t0}
        status = "FINISHED" if not (by["FAILED"] or by["KILLED"] or missing) else "FAILED"
        parent, self._parent = self._parent, None
        try:
            parent.end(values, status, listing)
        except UserError as e:
            print(f"warning: could not end sweep parent run {self.parent_run_id}: {e}",
                  file=sys.stderr)
        self.parent_run_id = None

    def _abandon(self) -> None:
        """At exit without :meth:`on_multirun_end` (Ctrl-C, a launcher error such as a
        worker killed): the parent run ends as KILLED rather than staying RUNNING, and so
        do the job runs left RUNNING; one line says how many jobs the store holds
        FINISHED and how to run the others."""
        if self._parent is not None and self.parent_run_id is None:  # before the launch
            parent, self._parent = self._parent, None
            try:
                parent.ready()
                parent.end({}, "KILLED")
            except UserError:  # the store refused the run: there is none to end
                parent.close()
                return
            print(f"sweep {self.sweep_id}: stopped before any job ran; parent run "
                  f"{parent.run_id} ended as KILLED", file=sys.stderr)
            return
        if self.parent_run_id is None:
            return
        prog = self._progress
        total = self._stop_progress()
        parent, self._parent = self._parent, None
        if parent is None:
            return
        try:
            done, killed = parent.abandon()  # done: the job runs the store holds FINISHED
            if prog is not None:  # the jobs, by their status files
                with contextlib.suppress(OSError):
                    done = prog.finished()
            print(f"sweep {self.sweep_id}: interrupted after {done} of {total or '?'} jobs "
                  f"finished; parent run {self.parent_run_id} and {killed} unfinished "
                  "job runs ended as KILLED; the same command with resume=true runs the "
                  "jobs that did not finish", file=sys.stderr)
        except (UserError, OSError, ValueError) as e:
            print(f"warning: sweep {self.sweep_id}: parent run {self.parent_run_id} may be "
                  f"left RUNNING ({e})", file=sys.stderr)
        finally:
            parent.close()
        self.parent_run_id = None

    def _stop_progress(self) -> int | None:
        """Stop the progress lines (with no last one: a line that says more follows); the
        number of jobs the sweep has, if known."""
        prog, self._progress = self._progress, None
        if prog is None:
            return None
        prog.stop(last_look=False)
        return prog.total


#: What runs right before the jobs are launched (:func:`before_launch`).
_BEFORE_LAUNCH: list[Any] = []


def before_launch() -> None:
    """Called by a sweeper whose class says ``calls_before_launch = True`` (the covering
    one) once it has checked a batch, before it launches it (with another sweeper the
    callback does this before the sweep starts): the sweep's parent run, made
    meanwhile, is waited for and its ids handed to the jobs. A user error exits (2) here,
    in one line, before any job runs."""
    while _BEFORE_LAUNCH:
        step = _BEFORE_LAUNCH.pop(0)
        try:
            step()
        except UserError as e:
            print(f"error: {e}", file=sys.stderr)
            raise SystemExit(2) from None


def _num(job: dict[str, str]) -> float:
    try:
        return float(job["job_num"])
    except (KeyError, ValueError):
        return math.inf


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")
