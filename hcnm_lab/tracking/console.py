"""Writers that store nothing: ``none`` and ``console`` (one line per round)."""

from __future__ import annotations

import math
import sys
from typing import Any, TextIO

from hcnm_lab.registry import TRACKERS


class NullWriter:
    """Logs nothing (``tracking=none``), but can still show progress."""

    def __init__(self, progress: bool = False, stream: TextIO | None = None):
        self.progress = progress
        self.stream = stream or sys.stderr
        self._header = False

    def __enter__(self) -> NullWriter:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close("FINISHED" if exc[0] is None else "FAILED")

    #: The store's id of this run (None: nothing is stored).
    run_id: str | None = None

    def finished_run(self) -> dict[str, Any] | None:
        """For ``resume=true``: a finished run with this config (none are stored here)."""
        return None

    def start(self, **_: Any) -> None:
        """Nothing to set up."""

    def bind(self, world: Any) -> None:
        """See the run's world (scene, engine) once it is built; nothing to keep."""

    def ready(self) -> None:
        """Return once the store holds the run, so that a store failure stops the run
        before its first tick (nothing to wait for here)."""

    def log_learner_state(self, learner: Any) -> None:
        """Keep the learner's final state; nothing to keep."""

    def log_error(self, text: str) -> None:
        """Keep a failure's traceback; nothing to keep."""

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """Print the round's line when progress is on."""
        if self.progress:
            self._line(step, records, result)

    def log_summary(self, summary: dict[str, Any]) -> None:
        """Print the run's summary when progress is on."""
        if self.progress:
            print(format_summary(summary), file=self.stream)

    def close(self, status: str = "FINISHED") -> None:
        """Nothing to close."""

    def _line(self, step: int, rec: dict[str, float], result: Any) -> None:
        if not self._header:
            print(f"{'round':>5} {'kind':>5} {'success':>7} {'collisions':>10} "
                  f"{'sim_time_s':>10} {'decisions':>9} {'schedule':>10}", file=self.stream)
            self._header = True
        pre = "eval" if getattr(result, "evaluation", False) else "round"
        sched = rec.get("learner/temperature", rec.get("learner/epsilon", math.nan))
        print(f"{step:>5} {('eval' if pre == 'eval' else 'learn'):>5} "
              f"{int(rec[pre + '/success']):>7} {int(rec[pre + '/collisions']):>10} "
              f"{rec[pre + '/sim_time_s']:>10.1f} {int(rec[pre + '/decisions']):>9} "
              f"{sched:>10.3g}", file=self.stream, flush=True)


def format_summary(summary: dict[str, Any]) -> str:
    """One line: converged round, convergence time, evaluation result."""
    cr = summary.get("run/converged_round", math.nan)
    ct = summary.get("run/convergence_time_s", math.nan)
    conv = "not converged" if math.isnan(cr) else f"converged in round {int(cr)} ({ct:.1f} s)"
    ev = summary.get("eval/success")
    tail = "" if ev is None else (
        f"; evaluation: {'reached goal' if ev else 'did not reach goal'}, "
        f"{summary.get('eval/collisions', 0):.0f} collisions, "
        f"path ratio {summary.get('eval/path_ratio', math.nan):.2f}")
    return f"summary: {conv}{tail}"


@TRACKERS.register("none")
def null_writer(settings: Any, cfg: Any = None, job: dict | None = None) -> NullWriter:
    """Stores nothing; shows per-round progress only when tracking.progress is true."""
    return NullWriter(progress=bool(settings.tracking.progress))


@TRACKERS.register("console")
def console_writer(settings: Any, cfg: Any = None, job: dict | None = None) -> NullWriter:
    """Prints a table row per round; stores nothing."""
    progress = settings.tracking.progress
    return NullWriter(progress=True if progress is None else bool(progress))
