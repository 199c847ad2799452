"""The MLflow writer (``tracking=mlflow``): one MLflow run per Hydra job.

Params are the resolved config flattened to dotted keys; a round's records are logged
with ``step`` = round number, and its trajectory uploaded after them, as the round ends
(inline) or within ``tracking.flush_interval_s`` of it (the helper process: the rounds
that ended meanwhile go in one ``log_batch``), so an interrupted run keeps every finished
round. Artifacts are written to a staging folder as the run goes; the rest (figures,
learner state, resolved config, Hydra's ``.hydra/`` folder, a traceback on failure) is
uploaded when the run ends, whatever its status; if the upload fails the folder is kept
and named.

:class:`MlflowWriter` makes the store calls itself, in the thread that calls it. By
default (``tracking.background=true``) it runs in a helper process instead
(:mod:`hcnm_lab.tracking.helper`, driven by :mod:`hcnm_lab.tracking.background`), so the
simulation never waits for the store; the run is described by a
:class:`~hcnm_lab.tracking.spec.RunSpec`, built without importing MLflow. The console's
rows are another writer beside it (:class:`~hcnm_lab.tracking.writer.FanOut`).

Layout of a run's artifacts::

    config.yaml                      resolved config
    hydra/                           Hydra's .hydra/ folder (config, hydra, overrides)
    trajectories/round_001.parquet   time_s, x, y, heading, subtask, behaviour, collision
    trajectories/eval_011.parquet    evaluation rounds
    path_probabilities.parquet       step, subtask, path, p: Eq. 4, each learning round
    figures/paths.png                rounds overlaid on the scene (Figs. 5, 8, 10)
    figures/path_probabilities.png   behaviour-path probabilities by round (Figs. 6, 9)
    round_states.json                per learning round, each sub-task's most visited state
    learner_state.json               the learner's state at the end (init_from can load it)
    error.txt                        traceback, when the run FAILED

Until uploaded they sit in ``<job output dir>/mlflow_artifacts/<run id>/``. The figures are
drawn by a companion writer of :mod:`hcnm_lab.figures.writer` (:func:`drawing`), when
``tracking.figures`` says so (by default not in a sweep's jobs);
``python -m hcnm_lab.draw`` draws them later from the trajectories,
``path_probabilities.parquet`` and ``round_states.json`` (:mod:`hcnm_lab.draw`). The path
probabilities are a record, stored whatever ``tracking.artifacts`` says, with the
trajectories (within ``flush_interval_s`` of a round).
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hcnm_lab.core import metrics
from hcnm_lab.core.errors import StoreError, os_line
from hcnm_lab.core.registry import TRACKERS
from hcnm_lab.tracking import mlflow_internals, resume, store
from hcnm_lab.tracking.console import progress_writers
from hcnm_lab.tracking.spec import RunSpec, run_spec, single_runs_only
from hcnm_lab.tracking.ui import experiment_tags
from hcnm_lab.tracking.writer import fan_out


class MlflowWriter:
    """Logs one run: params, per-round metrics, summary, artifacts, final status.

    Call :meth:`open` first (it finds the experiment). Each round's metrics are logged,
    then its trajectory uploaded, when the round is handed over, or, with
    ``defer=True``, at the next :meth:`flush`: the helper process flushes once
    :meth:`flush_due_in` says the run's ``flush_interval_s`` has passed since the last
    one, so the rounds that ended meanwhile share one call.

    The first store call that fails raises :class:`~hcnm_lab.core.errors.StoreError` (one
    line: the store, what was not stored, the cause) and leaves the writer *failed*:
    later calls store nothing, so a broken store is not asked again round after round,
    and :meth:`close` only tries to end the run as FAILED.
    """

    def __init__(self, spec: RunSpec, *, defer: bool = False,
                 companions: Sequence[Any] | None = None):
        self.spec = spec
        self.uri = spec.uri
        self.defer = defer
        self.client: Any = None
        #: Where ``log_batch`` and ``set_terminated`` go: the client, or for an SQLite
        #: store MLflow's tables written directly (:mod:`.mlflow_internals`).
        self.writes: Any = None
        #: The run's artifact repository (from the run :meth:`start` made: uploading
        #: through the client would load the whole run from the store to find it).
        self.artifacts: Any = None
        self.experiment_id = spec.experiment_id
        self.run_id: str | None = None
        self.rounds = 0
        self.problems: list[str] = []
        self._staging: Path | None = None
        self._batch: list[Any] = []
        #: Trajectory files written but not uploaded yet: (step, path), in order.
        self._uploads: list[tuple[int, Path]] = []
        self._flushed_at = time.monotonic()
        self._last_step = 0
        #: Writers whose files join the run's artifacts (the figures: :func:`drawing`),
        #: handed what this writer is handed and saved into the staging folder at close.
        self.companions = list(drawing(spec) if companions is None else companions)
        #: The path probabilities of the learning rounds so far, (step, sub-task, behaviour
        #: path, probability) rows of ``path_probabilities.parquet``, and how many of them
        #: the stored table holds.
        self._paths: list[tuple[int, str, str, float]] = []
        self._paths_stored = 0
        #: Per learning round with path probabilities: sub-task -> its most visited
        #: state's description (``round_states.json``; the probability figure's titles).
        self._states: dict[int, dict[str, str]] = {}
        #: What the store failed to take (one line), once a store call has failed.
        self.failed: str | None = None
        self._metrics_lost = False
        #: A traceback from the tracking helper, added to ``error.txt``.
        self.trace = ""

    @contextlib.contextmanager
    def _storing(self, what: str) -> Iterator[None]:
        """Turn a failed store call, or a failed write of an artifact to the staging
        folder (a full disk), into :class:`StoreError` saying ``what`` was not stored,
        and mark the writer failed (with its first failure)."""
        try:
            yield
        except StoreError as e:
            self.failed = self.failed or e.cause
            raise
        except Exception as e:
            cause = (os_line(e, f"{what} not stored") if isinstance(e, OSError)
                     else f"{what} not stored ({store.first_line(e)})")
            self.failed = self.failed or cause
            raise StoreError(self.uri, cause) from e

    # -- before the run ------------------------------------------------------------
    def open(self) -> None:
        """Connect to the store and find (or create) the experiment. The store's
        reachability was checked where the run was configured (:func:`mlflow_writer`).

        Raises:
            StoreError: The store cannot be opened (one line naming the URI).
            UserError: The experiment is deleted.
        """
        if self.experiment_id:  # a sweep job: the parent made the experiment
            self.client = store.open_store(self.uri)
        else:
            self.client, self.experiment_id = store.open_experiment(
                self.uri, str(self.spec.experiment), probe=False, tags=experiment_tags())
        with self._storing("the store's schema"):
            self.writes = mlflow_internals.sqlite_batches(self.client) or self.client

    def start(self) -> None:
        """Create the MLflow run and log the params and the resolved config."""
        from mlflow.entities import Param

        with self._storing("the run"):
            run = self.client.create_run(self.experiment_id, tags=self.spec.tags,
                                         run_name=self.spec.run_name)
            self.artifacts = mlflow_internals.artifact_repository(run.info.artifact_uri,
                                                                  self.uri)
        self.run_id = run.info.run_id
        items = [Param(k[:250], store.param_value(v))
                 for k, v in store.flatten(self.spec.config).items()]
        with self._storing("the params"):
            for i in range(0, len(items), store.MAX_PARAMS_PER_BATCH):
                self.writes.log_batch(self.run_id,
                                      params=items[i:i + store.MAX_PARAMS_PER_BATCH])
        if self.spec.artifacts:  # uploaded now: an unwritable artifact store fails here
            path = self.staging / "config.yaml"
            path.write_text(_yaml(self.spec.config))
            with self._storing("the artifacts (config.yaml)"):
                self.artifacts.log_artifact(str(path))
            path.unlink()

    @property
    def staging(self) -> Path:
        """The folder artifacts are written to before upload (created on first use):
        ``<output dir>/mlflow_artifacts/<run id>``, one per run, since one job can hold
        several runs (an experiment's phases)."""
        if self._staging is None:
            if self.spec.output_dir is not None:
                self._staging = Path(self.spec.output_dir) / "mlflow_artifacts" / str(self.run_id)
                self._staging.mkdir(parents=True, exist_ok=True)
            else:
                self._staging = Path(tempfile.mkdtemp(prefix="hcnm-run-"))
        return self._staging

    def describe(self, layout: Any) -> None:
        """Hand the companions the run's layout (a :class:`~hcnm_lab.core.layout.RunLayout`)."""
        for c in self.companions:
            c.describe(layout)

    def ready(self) -> None:
        """Return at once: :meth:`start` made its store calls in this thread, so the
        store holds the run (or the call raised)."""

    # -- during the run ------------------------------------------------------------
    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """The round's records (and its path probabilities) as one batch; its
        trajectory to Parquet, uploaded at once; the round handed to the companions."""
        from mlflow.entities import Metric

        if self.failed:
            return
        ts = int(time.time() * 1000)
        self._batch += [Metric(store.metric_key(k), float(v), ts, step)
                        for k, v in records.items() if metrics.is_number(v)]
        evaluation = bool(getattr(result, "evaluation", False))
        if not evaluation:  # a greedy round learns nothing: its P is the last round's
            self._add_path_probs(step, getattr(result, "path_probs", None) or {}, result)
        self.rounds += 1
        self._last_step = step
        self._stage_trajectory(step, evaluation, result)
        for c in self.companions:
            c.log_round(step, records, result)
        if not self.defer:
            self.flush()

    def _add_path_probs(self, step: int, probs: dict[str, dict[str, float]],
                        result: Any) -> None:
        """A learning round's path probabilities (rows of ``path_probabilities.parquet``),
        and its states (for ``round_states.json``) when it has any."""
        if probs:
            self._states[step] = dict(getattr(result, "states", None) or {})
        self._paths += [(step, sub, p, float(q)) for sub, ps in probs.items()
                        for p, q in ps.items()]

    def _stage_trajectory(self, step: int, evaluation: bool, result: Any) -> None:
        """The round's trajectory, if it has one and artifacts are kept, to Parquet in the
        staging folder, queued for upload."""
        traj = getattr(result, "trajectory", None)
        if traj is None or len(traj) == 0 or not self.spec.artifacts:
            return
        tr = np.asarray(traj, dtype=float).reshape(len(traj), -1)
        name = f"{'eval' if evaluation else 'round'}_{step:03d}.parquet"
        with self._storing(f"the trajectory of round {step}"):
            path = self.staging / "trajectories" / name
            write_trajectory(path, tr, list(getattr(result, "decisions", [])),
                             self.spec.dt)
        self._uploads.append((step, path))

    @property
    def pending(self) -> bool:
        """Rounds handed over and not stored yet, by a writer that may still store
        them (a failed one stores only the metrics, once, at :meth:`close`)."""
        return not self.failed and bool(self._batch or self._uploads
                                        or len(self._paths) > self._paths_stored)

    def flush_due_in(self) -> float:
        """Seconds until :meth:`flush` is due (0: now)."""
        return max(0.0, self._flushed_at + self.spec.flush_interval_s - time.monotonic())

    def flush(self, force: bool = False) -> None:
        """Log the metrics handed over since the last call, in one call (MLflow takes
        at most 1000 metrics per call), then upload the trajectories written since (a
        trajectory is never stored before its metrics). A failed writer logs the
        metrics only when ``force``d (at :meth:`close`, once: an artifact failure must
        not cost the rounds' metrics) and never after the metrics themselves failed;
        it uploads nothing more."""
        self._flushed_at = time.monotonic()
        self._log_metrics(force)
        if self._uploads and not self.failed:
            # the staging folder holds just these (a stored file is deleted): one call
            steps = [step for step, _ in self._uploads]
            what = (f"the trajectory of round {steps[0]}" if len(steps) == 1 else
                    f"the trajectories of rounds {steps[0]}-{steps[-1]}")
            with self._storing(what):
                self.artifacts.log_artifacts(str(self.staging / "trajectories"),
                                             "trajectories")
            for _, path in self._uploads:
                path.unlink()  # stored: what stays in staging is what is left to upload
            self._uploads.clear()
        if len(self._paths) > self._paths_stored and not self.failed:
            self._store_paths()

    def _store_paths(self) -> None:
        """``path_probabilities.parquet``, every learning round's so far, uploaded (it
        replaces the stored one: a table holds all of them, so a later flush rewrites it)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        steps, subs, paths, ps = zip(*self._paths, strict=True)
        step = self._paths[-1][0]
        with self._storing(f"the path probabilities of round {step}"):
            path = self.staging / metrics.PATHS_TABLE
            columns = (pa.array(steps, pa.int64()), pa.array(subs, pa.string()),
                       pa.array(paths, pa.string()), pa.array(ps, pa.float64()))
            pq.write_table(pa.table(dict(zip(metrics.PATHS_COLUMNS, columns, strict=True))),
                           path)
            self.artifacts.log_artifact(str(path))
            path.unlink()
        self._paths_stored = len(self._paths)

    def _log_metrics(self, force: bool) -> None:
        if not self._batch or self._metrics_lost or (self.failed and not force):
            return
        batch, self._batch = self._batch, []
        last = max(m.step for m in batch)
        try:
            for i in range(0, len(batch), store.MAX_METRICS_PER_BATCH):
                chunk = batch[i:i + store.MAX_METRICS_PER_BATCH]
                # what a failure here leaves unstored: this call's steps and every later
                # one (the calls before it are stored)
                first = min(m.step for m in chunk)
                what = (f"the metrics of steps {first}-{last}" if first < last else
                        f"the metrics of step {first}")
                with self._storing(what):
                    self.writes.log_batch(self.run_id, metrics=chunk)
        except StoreError:
            self._metrics_lost = True
            raise

    def log_summary(self, summary: dict[str, Any]) -> None:
        """The summary under its stored names (:func:`hcnm_lab.core.metrics.stored_summary`:
        ``run/*``, and the evaluation means as ``eval_mean/*`` beside the per-round
        ``eval/*`` history)."""
        from mlflow.entities import Metric

        if self.failed:
            return
        ts = int(time.time() * 1000)
        self._batch += [Metric(store.metric_key(k), v, ts, self._last_step)
                        for k, v in metrics.stored_summary(summary).items()]
        if not self.defer:
            self.flush()

    def log_learner_state(self, state: dict[str, Any]) -> None:
        """The learner's ``state_dict()`` as ``learner_state.json`` (``init_from`` can
        load it)."""
        if self.spec.artifacts and self.run_id is not None:  # kept if not stored
            with self._storing("learner_state.json"):
                (self.staging / "learner_state.json").write_text(json.dumps(state))

    def log_error(self, text: str) -> None:
        """A failure's traceback, logged as ``error.txt`` whatever ``artifacts`` says. It
        is written while the run's own error is on its way, so a file that cannot be
        written (a full disk) is a warning at :meth:`close`, never an error in its place."""
        if self.run_id is not None:
            extra = f"\nIn the tracking helper process:\n{self.trace}" if self.trace else ""
            try:
                (self.staging / "error.txt").write_text(text + extra)
            except OSError as e:
                self.problems.append(os_line(e, "error.txt not written"))

    # -- after the run ---------------------------------------------------------------
    def close(self, status: str = "FINISHED") -> None:
        """Log what is left, upload the artifacts, and end the run with ``status``
        (FINISHED, FAILED or KILLED).

        If the store failed to take any of the run's records (now or earlier), nothing
        more is uploaded (the artifacts stay in the staging folder, named) and the run
        ends FAILED. Figure problems only warn.

        Raises:
            StoreError: Records were not stored and ``status`` was FINISHED. A run that
                is already failing or interrupted keeps its own outcome: a store failure
                found here is printed as one warning line (a failure raised earlier was
                the run's error line already).
        """
        if self.run_id is None:
            return
        failed_before = self.failed
        also = self._flush_last()
        self._write_round_states()
        self._save_companions()
        staged = self._staging is not None and any(f.is_file() for f in self._staging.rglob("*"))
        self._upload_artifacts(staged)
        ended, status_stored = self._terminate(status)
        self._clean_staging()
        self._say_how_it_ended(status)
        if not self.failed:
            return
        kept = f"; artifacts kept in {self._staging}" if staged else ""
        err = StoreError(self.uri, f"{self.failed}{also}; {ended}{kept}")
        if status == "FINISHED":
            raise err
        if not failed_before or not status_stored:
            print(f"warning: {err}", file=sys.stderr)

    def _flush_last(self) -> str:
        """The last flush, forced: what it could not store besides the first failure
        (``"; <cause>"``), or ``""``."""
        try:
            self.flush(force=True)
        except StoreError as e:
            return "" if e.cause == self.failed else f"; {e.cause}"
        return ""

    def _upload_artifacts(self, staged: bool) -> None:
        """The staging folder's files and Hydra's ``.hydra`` folder, unless the store
        failed (a failure here is kept in :attr:`failed`)."""
        hydra_dir = Path(self.spec.output_dir) / ".hydra" if self.spec.output_dir else None
        with contextlib.suppress(StoreError):
            if staged and not self.failed:
                with self._storing("the artifacts"):
                    self.artifacts.log_artifacts(str(self._staging))
            if (not self.failed and self.spec.artifacts and hydra_dir is not None
                    and hydra_dir.is_dir()):
                with self._storing("Hydra's .hydra folder"):
                    self.artifacts.log_artifacts(str(hydra_dir), "hydra")

    def _terminate(self, status: str) -> tuple[str, bool]:
        """End the run: ``status``, or FAILED if a record was not stored. Returns how it
        ended, for the error line, and whether the store took the status."""
        final = "FAILED" if self.failed and status == "FINISHED" else status
        try:
            self.writes.set_terminated(self.run_id, final)
            return f"run {self.run_id} ended {final}", True
        except Exception as e:
            self.failed = self.failed or f"the final status not stored ({store.first_line(e)})"
            return f"run {self.run_id} may be left RUNNING", False

    def _clean_staging(self) -> None:
        """Remove the staging folder once everything in it is stored."""
        if self._staging is None or self.failed:
            return
        shutil.rmtree(self._staging, ignore_errors=True)
        if self.spec.output_dir is not None:
            with contextlib.suppress(OSError):  # other runs' kept artifacts stay
                self._staging.parent.rmdir()

    def _say_how_it_ended(self, status: str) -> None:
        """The interrupted line and the figure warnings, on stderr."""
        if status == "KILLED" and not self.failed:
            print(f"interrupted: mlflow run {self.run_id} ended as KILLED; {self.rounds} "
                  "finished rounds kept", file=sys.stderr)
        for p in self.problems:
            print(f"warning: mlflow run {self.run_id} ({self.uri}): {p}", file=sys.stderr)

    def _save_companions(self) -> None:
        """Each companion's files into its folder of the staging folder (kept and named
        if the store failed); their problems are warnings at :meth:`close`."""
        for c in self.companions:
            c.save(self.staging / c.artifact_path)
            self.problems += c.problems

    def _write_round_states(self) -> None:
        """Into the staging folder: ``round_states.json`` (what the probability figure
        shows of the states, for drawing it later); a problem is a warning at
        :meth:`close`."""
        if self._states and self.spec.artifacts and not self.failed:
            try:
                (self.staging / "round_states.json").write_text(json.dumps(
                    {str(k): v for k, v in self._states.items()}))
            except OSError as e:
                self.problems.append(os_line(e, "round_states.json not written"))


def drawing(spec: RunSpec) -> list[Any]:
    """The companions that draw the run's figures (:mod:`hcnm_lab.figures.writer`), if
    ``tracking.figures`` and ``tracking.artifacts`` say so; none otherwise."""
    if not (spec.artifacts and spec.figures):
        return []
    from hcnm_lab.figures.writer import FigureWriter

    return [FigureWriter(spec.steps, spec.run_name)]


def _yaml(data: dict[str, Any]) -> str:
    """``data`` as YAML, with libyaml when present (OmegaConf.to_yaml takes ~60 ms on this
    config, a tenth of a short run)."""
    import yaml

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(data, Dumper=dumper, sort_keys=False, default_flow_style=False)


def write_trajectory(path: Path, traj: np.ndarray, decisions: list[tuple], dt: float) -> None:
    """One round's trajectory as Parquet: time_s, x, y, heading, subtask, behaviour,
    collision. Each tick's decision index is joined with ``decisions`` (tick started,
    sub-task, behaviour path, delta); ticks before the first decision get ``""``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    idx = traj[:, 4].astype(np.int64)
    idx = np.where((idx >= 0) & (idx < len(decisions)), idx, len(decisions))
    subs = np.array([d[1] for d in decisions] + [""], dtype=object)
    paths = np.array([d[2] for d in decisions] + [""], dtype=object)
    table = pa.table({
        "time_s": traj[:, 0].astype(np.int64) * dt,
        "x": traj[:, 1],
        "y": traj[:, 2],
        "heading": traj[:, 3],
        "subtask": pa.array(subs[idx].tolist(), type=pa.string()),
        "behaviour": pa.array(paths[idx].tolist(), type=pa.string()),
        "collision": traj[:, 5] != 0,
    })
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, path)


@TRACKERS.register("mlflow")
def mlflow_writer(settings: Any, cfg: Any = None, job: dict | None = None) -> Any:
    """Every round of every run to MLflow (embedded SQLite unless tracking.uri is set),
    from a helper process unless ``tracking.background=false``; fanned out with the
    console's rows when ``tracking.progress`` (default: on outside a sweep).

    Raises:
        UserError: The store is unreachable (one line naming the URI), before any
            simulation.
    """
    spec = run_spec(settings, cfg, job)
    store.check_reachable(spec.uri)
    t = settings.tracking
    progress = single_runs_only(t.progress, job)
    if t.background:
        from hcnm_lab.tracking.background import BackgroundWriter

        writer: Any = BackgroundWriter(spec)
    else:
        writer = MlflowWriter(spec)
        writer.open()
    return fan_out([writer, *progress_writers(progress)])


#: What ``resume=true`` asks, before any writer is built: the store (tracking/resume.py).
mlflow_writer.finished_run = resume.finished_run  # type: ignore[attr-defined]
