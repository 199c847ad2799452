"""The tracking helper process: the server side of :mod:`hcnm_lab.tracking.background`.

``python -m hcnm_lab.tracking.helper <read fd> <write fd>`` serves the runs of one
Python process, one after another (and, between them, the requests of a sweep's parent
run whose jobs run in that process: :class:`~hcnm_lab.tracking.parent_run.ParentSession`):
each ``open`` makes a new
:class:`~hcnm_lab.tracking.mlflow_writer.MlflowWriter`, whose calls arrive in order
through the pipe (the writer protocol's methods by name). It tells the run its run id,
replies, and failures, each as one message; it prints nothing.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import traceback
from multiprocessing.connection import Connection
from typing import Any

from hcnm_lab.core.errors import StoreError, UserError


def serve(down: Connection, up: Connection) -> None:
    """Serve runs: one :class:`MlflowWriter` per ``open``, its calls in order, until the
    pipe closes. Finished rounds are stored together once the run's
    ``flush_interval_s`` has passed since the last store (at once when it is 0), or
    sooner when the run ends. A failure is told to the run as one line (its traceback
    goes to the run's ``error.txt``), never printed here."""
    from hcnm_lab.tracking.mlflow_writer import MlflowWriter  # before the first message

    def tell(msg: tuple) -> None:
        # the run's process may be gone (killed): what it sent is still served
        with contextlib.suppress(OSError):
            up.send(msg)

    writer: MlflowWriter | None = None
    parents = _Parents()  # the sweep's parent run, when its jobs run in the run's process
    while True:
        if _flushed_when_due(writer, down, tell):
            continue
        try:
            op, *args = down.recv()
        except (EOFError, OSError):  # the run's process is gone
            _end_killed(writer)
            return
        writer = _serve_one(op, args, writer, parents, tell)


def _serve_one(op: str, args: list, writer: Any, parents: _Parents, tell: Any) -> Any:
    """Serve the message ``op(*args)``; the writer of the run being served after it
    (None while none is open)."""
    from hcnm_lab.core.startup import loading
    from hcnm_lab.tracking.mlflow_writer import MlflowWriter

    try:
        if op == "parent":  # a request of the sweep's parent run, between runs
            tell(("parent", parents.answer(args[0])))
        elif op == "query":  # a question for the store (resume=true), between runs
            from hcnm_lab.tracking.resume import answer

            tell(("answer", answer(*args)))
        elif op == "open":
            writer = None
            os.chdir(args[0].cwd)  # the run's, which may have moved since the last
            writer = MlflowWriter(args[0], defer=True)
            with loading():  # the first opens its store's modules (SQLAlchemy's)
                writer.open()
        elif op == "close":
            w, writer = writer, None
            _close(w, args, tell)
        elif writer is None:
            pass  # the run could not be opened: only its close matters
        else:
            getattr(writer, op)(*args)
            if op == "start":
                tell(("run_id", writer.run_id))
    except Exception as e:
        tell(_failure(e, op, writer))
        if op == "open":
            writer = None  # the run could not be opened
    return writer


def _end_killed(writer: Any) -> None:
    """End the run ``writer`` logs as KILLED, if it was started: the run's process is
    gone, and what it sent is stored."""
    if writer is not None and writer.run_id is not None:
        with contextlib.suppress(Exception):
            writer.close("KILLED")


class _Parents:
    """The requests of a sweep's parent run (:class:`ParentSession`, made on the first)."""

    def __init__(self) -> None:
        self.session: Any = None

    def answer(self, msg: dict[str, Any]) -> dict[str, Any]:
        if "cwd" in msg:  # the sweep's folder (a run's, since gone, may be the current)
            os.chdir(msg["cwd"])
        if self.session is None:
            from hcnm_lab.tracking.parent_run import ParentSession

            self.session = ParentSession()
        return self.session.handle(msg)


def _close(writer: Any, args: list, tell: Any) -> None:
    """End the run ``writer`` logs (if it was opened), then say ``closed``."""
    try:
        if writer is not None:
            writer.close(*args)
    except Exception as e:
        tell(_failure(e, "close", None))  # before "closed": the run stops reading
    tell(("closed",))


def _flushed_when_due(writer: Any, down: Connection, tell: Any) -> bool:
    """Store what ``writer`` holds once its flush is due, unless a message comes first;
    True if it did (a failure is told to the run)."""
    if writer is None or writer.run_id is None or not writer.pending:
        return False
    due = writer.flush_due_in()
    if due > 0.0 and down.poll(due):
        return False  # a message came before the flush was due: serve it first
    try:
        writer.flush()
    except Exception as e:
        tell(_failure(e, "flush", writer))
    return True


def _failure(e: Exception, op: str, writer: Any) -> tuple:
    """The message that tells the run about ``e`` (raised by ``op``); the traceback is
    kept for the run's ``error.txt``."""
    from hcnm_lab.tracking.store import first_line

    if writer is not None:
        writer.trace = traceback.format_exc()
    if isinstance(e, StoreError):
        return ("store_error", e.uri, e.cause)
    if isinstance(e, UserError):
        return ("user_error", str(e))
    if writer is not None:  # a bug, not the store: store nothing more for this run
        writer.failed = writer.failed or f"{op} failed in the tracking helper ({e!r})"

    return ("store_error", getattr(writer, "uri", "?"), f"{op} failed in the tracking "
            f"helper ({first_line(e)})")


def _main(argv: list[str]) -> None:
    # Ctrl-C and a scheduler's SIGTERM are the run's to handle: it tells the helper
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    down = Connection(int(argv[0]), writable=False)
    up = Connection(int(argv[1]), readable=False)
    from hcnm_lab.tracking import environment

    environment.apply()  # (the run's process has, but it may have been started without)
    from hcnm_lab.core.startup import loading

    with loading(freeze=True):  # the collector off while MLflow loads (startup.py)
        import mlflow.tracking  # noqa: F401  (paid once, while the run builds its world)

    serve(down, up)
    # every run it served is ended and stored: skip the interpreter's teardown of
    # MLflow and SQLAlchemy (a few tenths of a second a caller may be waiting on)
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    _main(sys.argv[1:])
