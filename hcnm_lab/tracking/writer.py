"""The writer protocol, the writer that keeps nothing, and the fan-out of several.

A run hands its records to one :class:`Writer` and never knows where they go (SB3's
logger is the model): :class:`NullWriter` keeps nothing,
:class:`~hcnm_lab.tracking.console.ConsoleWriter` prints a row per round,
:class:`~hcnm_lab.tracking.mlflow_writer.MlflowWriter` and its helper-process client
:class:`~hcnm_lab.tracking.background.BackgroundWriter` store the run in MLflow, and
:class:`FanOut` hands every call to a list of them (the MLflow writer and the console,
say). Writers see plain data only: records, a :class:`~hcnm_lab.core.layout.RunLayout`, a
learner's ``state_dict()``, never the simulation's objects.

This module imports nothing but the standard library, so the runner may name the
protocol without depending on any writer.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Writer(Protocol):
    """Where a run's records go: a writer writes and closes. Calls come in this order:
    :meth:`start`, :meth:`describe`, :meth:`ready`, :meth:`log_round` per round,
    :meth:`log_summary`, :meth:`log_learner_state`, :meth:`log_error` (on failure),
    :meth:`close`. Only :meth:`close` is sure to be called. (What a store already holds,
    for ``resume=true``, is asked of the store: :mod:`hcnm_lab.tracking.resume`.)"""

    #: The store's id of the run once :meth:`start` (or :meth:`ready`) made it; None
    #: when nothing is stored.
    run_id: str | None

    def start(self) -> None:
        """Begin the run (create it in the store, log its params)."""

    def describe(self, layout: Any) -> None:
        """The run's :class:`~hcnm_lab.core.layout.RunLayout` (scene, behaviour paths), once
        the world is built and before the first round."""

    def ready(self) -> None:
        """Return once the store holds the run, so that a store failure stops the run
        before its first tick."""

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """One finished round (``step`` counts learning and evaluation rounds from 1).

        ``result`` is a :class:`hcnm_lab.runner.RoundResult` or any object with its
        ``trajectory``, ``decisions``, ``path_probs``, ``states`` and ``evaluation``."""

    def log_summary(self, summary: dict[str, Any]) -> None:
        """The run's summary (``run/*``, ``eval/*``) once all rounds are done."""

    def log_learner_state(self, state: dict[str, Any]) -> None:
        """The learner's final ``state_dict()`` (``learner.init_from`` can load it)."""

    def log_error(self, text: str) -> None:
        """A failure's traceback."""

    def close(self, status: str = "FINISHED") -> None:
        """End the run with ``status`` (FINISHED, FAILED or KILLED).

        Raises:
            StoreError: The run's records were not all stored and ``status`` is
                FINISHED: a run whose records were lost never ends as if they were not.
        """


class NullWriter:
    """Keeps nothing (``tracking=none`` without progress). Writers that ignore some calls
    (the console keeps no run) take its do-nothing methods for those."""

    run_id: str | None = None

    def start(self) -> None:
        """Nothing to begin."""

    def describe(self, layout: Any) -> None:
        """Nothing to lay out."""

    def ready(self) -> None:
        """Nothing to wait for."""

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """Nothing to keep."""

    def log_summary(self, summary: dict[str, Any]) -> None:
        """Nothing to keep."""

    def log_learner_state(self, state: dict[str, Any]) -> None:
        """Nothing to keep."""

    def log_error(self, text: str) -> None:
        """Nothing to keep."""

    def close(self, status: str = "FINISHED") -> None:
        """Nothing to close."""


class FanOut:
    """Hands every call to each of ``writers`` in order (a store first, the console
    after: a round whose records the store refused is not printed as if kept).

    :meth:`close` closes every writer even if one raises, then raises the first error.
    """

    def __init__(self, writers: Sequence[Any]):
        self.writers = list(writers)

    @property
    def run_id(self) -> str | None:
        """The first writer's run id that is set (one run is stored at most once)."""
        return next((w.run_id for w in self.writers if w.run_id), None)

    def start(self) -> None:
        """Start each writer's run."""
        for w in self.writers:
            w.start()

    def describe(self, layout: Any) -> None:
        """Hand each writer the layout."""
        for w in self.writers:
            w.describe(layout)

    def ready(self) -> None:
        """Wait for each writer's store."""
        for w in self.writers:
            w.ready()

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """Hand each writer the round."""
        for w in self.writers:
            w.log_round(step, records, result)

    def log_summary(self, summary: dict[str, Any]) -> None:
        """Hand each writer the summary."""
        for w in self.writers:
            w.log_summary(summary)

    def log_learner_state(self, state: dict[str, Any]) -> None:
        """Hand each writer the learner's state."""
        for w in self.writers:
            w.log_learner_state(state)

    def log_error(self, text: str) -> None:
        """Hand each writer the traceback."""
        for w in self.writers:
            w.log_error(text)

    def close(self, status: str = "FINISHED") -> None:
        """Close every writer, then raise the first error one of them raised."""
        first: BaseException | None = None
        for w in self.writers:
            try:
                w.close(status)
            except BaseException as e:  # the others still end their run
                first = first or e
        if first is not None:
            raise first


def fan_out(writers: Sequence[Any]) -> Any:
    """One writer for ``writers``: the only one, a :class:`FanOut` of several, or a
    :class:`NullWriter` for none."""
    if not writers:
        return NullWriter()
    return writers[0] if len(writers) == 1 else FanOut(writers)
