"""The console writer (a table row per round, the summary at the end) and the
``none`` and ``console`` trackers, which store nothing."""

from __future__ import annotations

import math
import sys
from typing import Any, TextIO

from hcnm_lab.core.registry import TRACKERS
from hcnm_lab.tracking.writer import NullWriter

#: The exploration schedule's record, by learner kind: HCNM's and the single CNM's
#: temperature, HRLM's and DQN's epsilon, an on-policy deep learner's learning rate.
SCHEDULES = ("learner/temperature", "learner/epsilon", "learner/learning_rate")


class ConsoleWriter(NullWriter):
    """Prints a row per round and the run's summary to ``stream`` (stdout by default:
    they are the run's output, ``> rounds.txt`` keeps them; warnings and errors go to
    stderr); keeps nothing. Beside a store it is one more writer of a
    :class:`~hcnm_lab.tracking.writer.FanOut`."""

    def __init__(self, stream: TextIO | None = None):
        self.stream = stream or sys.stdout
        self._header = False

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """The round's row (a header before the first)."""
        if not self._header:
            print(f"{'round':>5} {'kind':>5} {'success':>7} {'collisions':>10} "
                  f"{'sim_time_s':>10} {'decisions':>9} {'schedule':>10}", file=self.stream)
            self._header = True
        evaluation = bool(getattr(result, "evaluation", False))
        pre = "eval" if evaluation else "round"
        rec = records
        sched = next((rec[k] for k in SCHEDULES if k in rec), math.nan)
        print(f"{step:>5} {('eval' if evaluation else 'learn'):>5} "
              f"{int(rec[pre + '/success']):>7} {int(rec[pre + '/collisions']):>10} "
              f"{rec[pre + '/sim_time_s']:>10.1f} {int(rec[pre + '/decisions']):>9} "
              f"{sched:>10.3g}", file=self.stream, flush=True)

    def log_summary(self, summary: dict[str, Any]) -> None:
        """The summary line (:func:`format_summary`)."""
        print(format_summary(summary), file=self.stream, flush=True)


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


def progress_writers(progress: bool) -> list[Any]:
    """``[ConsoleWriter()]`` when progress is on, else no writer."""
    return [ConsoleWriter()] if progress else []


@TRACKERS.register("none")
def null_writer(settings: Any, cfg: Any = None, job: dict | None = None) -> Any:
    """Stores nothing; shows per-round progress only when tracking.progress is true."""
    return ConsoleWriter() if settings.tracking.progress else NullWriter()


@TRACKERS.register("console")
def console_writer(settings: Any, cfg: Any = None, job: dict | None = None) -> Any:
    """Prints a table row per round; stores nothing."""
    progress = settings.tracking.progress
    return ConsoleWriter() if progress is None or progress else NullWriter()
