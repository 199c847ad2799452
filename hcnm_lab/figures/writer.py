"""A run's figures as a writer: handed the run's layout and rounds as they come (the
calls of :class:`hcnm_lab.tracking.writer.Writer` it has use for), drawn round by round,
written to a folder when the run is done.

The MLflow writer takes it as a companion (``MlflowWriter(spec, companions=...)``): it
hands it what it is handed and, before uploading the run's artifacts, has it write its
files under ``artifact_path`` of the staging folder. A figure never costs a run its
status: what goes wrong is kept in :attr:`FigureWriter.problems`, one line each, for the
caller to warn about.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np


class FigureWriter:
    """The path and probability figures of one run (:class:`hcnm_lab.figures.run.RunFigures`).

    Args:
        steps: (step, evaluation) of every round the run will play.
        title: Title of both figures (the run's name).
    """

    #: Where under the run's artifacts the figures go.
    artifact_path = "figures"

    def __init__(self, steps: Any, title: str | None = None):
        self.steps, self.title = steps, title
        self.problems: list[str] = []
        self._figures: Any = None

    def describe(self, layout: Any) -> None:
        """Lay out both figures for the run's scene and behaviour paths (a
        :class:`~hcnm_lab.core.layout.RunLayout`)."""
        from hcnm_lab.figures.run import RunFigures  # matplotlib: only for a run that draws

        with self._problem_kept():
            self._figures = RunFigures(layout.scene, layout.paths, self.steps, title=self.title)

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """Draw the round's path, and a learning round's path probabilities."""
        traj = getattr(result, "trajectory", None)
        if self._figures is None or traj is None or len(traj) == 0:
            return
        with self._problem_kept():
            self._figures.add(step, bool(getattr(result, "evaluation", False)),
                              np.asarray(traj, dtype=float).reshape(len(traj), -1),
                              getattr(result, "path_probs", None) or {},
                              getattr(result, "states", None))

    def save(self, folder: str | Path) -> None:
        """Write ``paths.png`` and ``path_probabilities.png`` into ``folder``, if drawn."""
        if self._figures is not None:
            with self._problem_kept():
                self._figures.save(folder)

    @contextlib.contextmanager
    def _problem_kept(self) -> Iterator[None]:
        """A figure that fails is a problem line and no more drawing, never an error:
        a figure must not cost the run its status."""
        try:
            yield
        except Exception as e:
            self.problems.append(f"figures: {type(e).__name__}: {e}")
            self._figures = None
