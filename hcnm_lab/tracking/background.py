"""MLflow logging from a helper process, so a run never waits for its store.

:class:`BackgroundWriter` is what ``tracking=mlflow`` hands a run by default. It has the
writer's interface but only passes each call on, through a pipe, to an
:class:`~hcnm_lab.tracking.mlflow_writer.MlflowWriter` in a helper process
(``python -m hcnm_lab.tracking.background``), which makes the store calls, writes the
Parquet files and draws the figures while the simulation goes on. The helper imports
MLflow once and serves one run after another for its Python process (a reused sweep
worker's runs share it; each run gets a new writer, so nothing of a run is kept).

What the run can rely on:

- Order: the helper handles calls in the order they were made.
- Errors: a store error (or the helper's death) is raised in the run at the end of the
  round during which the helper reported it, so the run ends FAILED, as it would with
  ``tracking.background=false``. That includes a store that cannot be opened (a deleted
  experiment, a file that is not a database): the run simulates while the helper
  imports MLflow and opens the store (about 2 s in a fresh process). An unreachable
  server is found before any simulation, in the run's own process.
- The end: :meth:`BackgroundWriter.close` returns once the run's final status is in
  the store, with every round and artifact uploaded.
- Interruptions: the helper lives in its own session, so Ctrl-C reaches only the run,
  which ends its MLflow run as KILLED through the helper. If the run's process dies
  without a word (SIGKILL), the helper reads the end of its pipe and ends the run as
  KILLED itself, with every round it received.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import traceback
from collections.abc import Iterator
from multiprocessing.connection import Connection
from pathlib import Path
from types import SimpleNamespace
from typing import Any, ClassVar

from hcnm_lab.errors import UserError
from hcnm_lab.tracking.console import NullWriter

#: Bytes a pipe holds before a send waits for the helper to read (Linux F_SETPIPE_SZ;
#: several rounds' trajectories).
PIPE_BYTES = 1 << 20
_F_SETPIPE_SZ = 1031


class TrackingError(RuntimeError):
    """A store call made for the run failed in the helper process."""


class _Helper:
    """One helper process and its two pipes; idle helpers are kept for the next run of
    the same Python process."""

    _idle: ClassVar[list[_Helper]] = []
    _lock: ClassVar[threading.Lock] = threading.Lock()

    def __init__(self) -> None:
        down_r, down_w = os.pipe()  # run -> helper
        up_r, up_w = os.pipe()      # helper -> run
        for fd in (down_w, up_w):
            with contextlib.suppress(OSError, ImportError):
                import fcntl

                fcntl.fcntl(fd, _F_SETPIPE_SZ, PIPE_BYTES)
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])  # where hcnm_lab is importable
        env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "hcnm_lab.tracking.background", str(down_r),
                 str(up_w)],
                pass_fds=(down_r, up_w), stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, env=env,
                start_new_session=True)
        finally:
            os.close(down_r)
            os.close(up_w)
        self.down = Connection(down_w, readable=False)
        self.up = Connection(up_r, writable=False)
        self.owner = os.getpid()

    @classmethod
    def take(cls) -> _Helper:
        """An idle helper of this process, or a new one."""
        with cls._lock:
            while cls._idle:
                h = cls._idle.pop()
                if h.owner == os.getpid() and h.proc.poll() is None:
                    return h
                h.discard()
        return cls()

    def give_back(self) -> None:
        with self._lock:
            self._idle.append(self)

    def discard(self) -> None:
        """Close the pipes (an idle helper then exits on its own)."""
        for c in (self.down, self.up):
            with contextlib.suppress(OSError):
                c.close()


class BackgroundWriter(NullWriter):
    """The run's side of a writer in a helper process (see the module docstring).

    Args:
        spec: The run (a :class:`~hcnm_lab.tracking.mlflow_writer.RunSpec`).
        progress: Print a line per round and the summary (here, not in the helper).
    """

    def __init__(self, spec: Any, *, progress: bool = False):
        super().__init__(progress=progress)
        self.uri = spec.uri
        self.run_id: str | None = None
        self._helper: _Helper | None = _Helper.take()
        self._closed = False
        self._error: BaseException | None = None
        self._reply: list[Any] = []
        self._send("open", spec)

    # -- the pipe -------------------------------------------------------------------
    def _send(self, *msg: Any) -> None:
        if self._helper is None:
            return
        try:
            with _uninterrupted():
                self._helper.down.send(msg)
        except OSError:
            self._lost()

    def _lost(self) -> None:
        h, self._helper = self._helper, None
        if h is None:
            return
        code = h.proc.poll()
        h.discard()
        self._error = self._error or TrackingError(
            f"the tracking helper process ended unexpectedly (exit status {code}); "
            f"run {self.run_id or '(not created)'} in {self.uri} may be left RUNNING")

    def _pump(self, until: Any = None) -> None:
        """Handle what the helper sent: all that is there, or (``until``) as much as
        needed for ``until()`` to hold, waiting for it."""
        while self._helper is not None:
            if until is not None and until():
                return
            try:
                if until is None and not self._helper.up.poll():
                    return
                while not self._helper.up.poll(0.05):  # Ctrl-C stays possible meanwhile
                    pass
                with _uninterrupted():
                    kind, *rest = self._helper.up.recv()
            except (OSError, EOFError):
                self._lost()
                return
            if kind == "run_id":
                self.run_id = rest[0]
            elif kind == "reply":
                self._reply.append(rest[0])
            elif kind == "closed":
                self._closed = True
            elif kind == "user_error":
                self._error = self._error or UserError(rest[0])
            elif kind == "error":
                self._error = self._error or TrackingError(rest[0])

    def _check(self) -> None:
        """Raise what went wrong in the helper so far (without waiting for it)."""
        self._pump()
        if self._error is not None:
            raise self._error

    # -- the writer's interface --------------------------------------------------------
    def finished_run(self) -> dict[str, Any] | None:
        """For ``resume=true`` (asks the helper and waits)."""
        self._send("finished_run")
        self._pump(lambda: bool(self._reply) or self._error is not None)
        if self._error is not None:
            raise self._error
        return self._reply.pop()

    def start(self, **_: Any) -> None:
        self._send("start")

    def bind(self, world: Any) -> None:
        from hcnm_lab.tracking.mlflow_writer import behaviour_paths, figure_scene

        self._send("bind_scene", figure_scene(world.engine.scene),
                   behaviour_paths(world.learner))

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        self._check()
        self._send("log_round", step, records, SimpleNamespace(
            trajectory=getattr(result, "trajectory", None),
            decisions=list(getattr(result, "decisions", [])),
            path_probs=dict(getattr(result, "path_probs", None) or {}),
            states=dict(getattr(result, "states", None) or {}),
            evaluation=bool(getattr(result, "evaluation", False))))
        super().log_round(step, records, result)

    def log_summary(self, summary: dict[str, Any]) -> None:
        self._check()
        self._send("log_summary", {k: v for k, v in summary.items() if k != "rounds"})
        super().log_summary(summary)

    def log_learner_state(self, learner: Any) -> None:
        self._send("log_learner_data", learner.state_dict())

    def log_error(self, text: str) -> None:
        self._send("log_error", text)

    def close(self, status: str = "FINISHED") -> None:
        """End the run with ``status`` and wait until the helper has stored all of it."""
        self._send("close", status)
        self._pump(lambda: self._closed)
        if self._helper is not None:
            self._helper.give_back()
            self._helper = None
        elif isinstance(self._error, TrackingError):
            print(f"warning: {self._error}", file=sys.stderr)


@contextlib.contextmanager
def _uninterrupted() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the length of one message: an exception raised
    half-way through a write or a read would leave the pipe out of step. A signal that
    arrives meanwhile is delivered right after."""
    held = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


# -- the helper process ---------------------------------------------------------------
def serve(down: Connection, up: Connection) -> None:
    """Serve runs: one :class:`MlflowWriter` per ``open``, its calls in order, until the
    pipe closes. Metrics are logged whenever nothing else is queued."""
    from hcnm_lab.tracking.mlflow_writer import MlflowWriter

    def tell(msg: tuple) -> None:
        # the run's process may be gone (killed): what it sent is still served
        with contextlib.suppress(OSError):
            up.send(msg)

    writer: MlflowWriter | None = None
    while True:
        try:
            op, *args = down.recv()
        except (EOFError, OSError):  # the run's process is gone
            if writer is not None and writer.run_id is not None:
                writer.close("KILLED")
            return
        try:
            if op == "open":
                writer = None
                os.chdir(args[0].cwd)  # the run's, which may have moved since the last
                writer = MlflowWriter(args[0], defer=True)
                writer.open()
            elif op == "close":
                w, writer = writer, None
                if w is not None:
                    w.close(*args)
                tell(("closed",))
            elif writer is None:
                continue  # the run could not be opened: only its close matters
            elif op == "finished_run":
                tell(("reply", writer.finished_run()))
            else:
                getattr(writer, op)(*args)
                if op == "start":
                    tell(("run_id", writer.run_id))
            if writer is not None and writer.run_id is not None and not down.poll():
                writer.flush()
        except Exception as e:
            if isinstance(e, UserError):
                tell(("user_error", str(e)))
            else:
                first = (str(e).strip().splitlines() or [""])[0]
                print(f"tracking helper: {op} failed:\n{traceback.format_exc()}",
                      file=sys.stderr)
                tell(("error", f"{op}: {type(e).__name__}: {first} ({writer and writer.uri})"))
            if op == "open":
                writer = None  # the run could not be opened


def _main(argv: list[str]) -> None:
    # Ctrl-C and a scheduler's SIGTERM are the run's to handle: it tells the helper
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    down = Connection(int(argv[0]), writable=False)
    up = Connection(int(argv[1]), readable=False)
    import mlflow.tracking  # noqa: F401  (paid once, while the run builds its world)

    serve(down, up)
    # every run it served is ended and stored: skip the interpreter's teardown of
    # MLflow and SQLAlchemy (a few tenths of a second a caller may be waiting on)
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    _main(sys.argv[1:])
