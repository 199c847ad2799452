"""MLflow logging from a helper process, so a run never waits for its store: the run's
side (the client; the helper's side is :mod:`hcnm_lab.tracking.helper`).

:class:`BackgroundWriter` is what ``tracking=mlflow`` hands a run by default. It has the
writer's interface but only passes each call on, through a pipe, to an
:class:`~hcnm_lab.tracking.mlflow_writer.MlflowWriter` in a helper process
(``python -m hcnm_lab.tracking.helper``), which makes the store calls, writes the
Parquet files and draws the figures while the simulation goes on. The helper imports
MLflow once and serves one run after another for its Python process (a reused sweep
worker's runs share it; each run gets a new writer, so nothing of a run is kept). The
command line starts it before Hydra composes the config (:func:`prewarm`), and so does a
sweep whose jobs run in its launching process.

What the run can rely on:

- Order: the helper handles calls in the order they were made.
- Before the first tick: the run's own process probes the store (an unreachable server,
  an SQLite file that is corrupt, read-only or unwritable fails there at once), builds
  its world while the helper imports MLflow and opens the store, then waits in
  :meth:`BackgroundWriter.ready` until the store holds the run. A store that MLflow
  refuses (an out-of-date schema, a deleted experiment) so fails before any simulation.
- Errors: a store error (or the helper's death) is raised in the run, as one-line
  :class:`~hcnm_lab.core.errors.StoreError`, at the end of the round during which the helper
  reported it, so the run ends FAILED, as it would with ``tracking.background=false``;
  the helper stores nothing more for that run but its final status. A failure the run
  learns of only when it ends is raised by :meth:`BackgroundWriter.close`: a run whose
  records were not all stored never ends as if they were.
- The end: :meth:`BackgroundWriter.close` returns once the run's final status is in
  the store, with every round and artifact uploaded. At exit the run's process closes
  its idle helpers' pipes and waits for them to end, so no helper outlives its run.
- Interruptions: the helper lives in its own session, so Ctrl-C reaches only the run,
  which ends its MLflow run as KILLED through the helper. If the run's process dies
  without a word (SIGKILL), the helper reads the end of its pipe and ends the run as
  KILLED itself, with every round it received.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from multiprocessing.connection import Connection
from pathlib import Path
from types import SimpleNamespace
from typing import Any, ClassVar

from hcnm_lab.core.errors import StoreError, UserError

#: Bytes a pipe holds before a send waits for the helper to read (Linux F_SETPIPE_SZ;
#: several rounds' trajectories).
PIPE_BYTES = 1 << 20
_F_SETPIPE_SZ = 1031
#: Seconds the run's process waits at exit for a helper that is still busy.
EXIT_WAIT_S = 10.0


def helper_env() -> dict[str, str]:
    """The environment of a helper process (``python -m hcnm_lab.tracking...``): this
    one's, with the folder this package is imported from first on ``PYTHONPATH``."""
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return env


class _Helper:
    """One helper process and its two pipes; idle helpers are kept for the next run of
    the same Python process."""

    _idle: ClassVar[list[_Helper]] = []
    _all: ClassVar[list[_Helper]] = []
    _lock: ClassVar[threading.Lock] = threading.Lock()

    def __init__(self) -> None:
        down_r, down_w = os.pipe()  # run -> helper
        up_r, up_w = os.pipe()      # helper -> run
        for fd in (down_w, up_w):
            with contextlib.suppress(OSError, ImportError):
                import fcntl

                fcntl.fcntl(fd, _F_SETPIPE_SZ, PIPE_BYTES)
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "hcnm_lab.tracking.helper", str(down_r),
                 str(up_w)],
                pass_fds=(down_r, up_w), stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, env=helper_env(),
                start_new_session=True)
        finally:
            os.close(down_r)
            os.close(up_w)
        self.down = Connection(down_w, readable=False)
        self.up = Connection(up_r, writable=False)
        self.owner = os.getpid()
        self.served = False  # a run took it (else, at exit, it is killed, not awaited)
        if not _Helper._all:
            atexit.register(_Helper.end_all)
        _Helper._all.append(self)

    @classmethod
    def take(cls) -> _Helper:
        """An idle helper of this process, or a new one."""
        with cls._lock:
            while cls._idle:
                h = cls._idle.pop()
                if h.owner == os.getpid() and h.proc.poll() is None:
                    h.served = True
                    return h
                h.discard()
        h = cls()
        h.served = True
        return h

    @classmethod
    def prewarm(cls) -> None:
        """Start an idle helper now, for a run this process is about to make: it imports
        MLflow (about 3 s here) while this process composes the config and builds the
        world, instead of after. A helper no run took is killed at exit, not awaited.
        Nothing changes for the run but when its helper was started."""
        with cls._lock:
            if any(h.owner == os.getpid() for h in cls._idle):
                return
        cls().give_back()

    def give_back(self) -> None:
        with self._lock:
            self._idle.append(self)

    def discard(self) -> None:
        """Close the pipes (an idle helper then exits on its own)."""
        for c in (self.down, self.up):
            with contextlib.suppress(OSError):
                c.close()

    @classmethod
    def end_all(cls) -> None:
        """At exit: close every helper's pipes and wait for it to end (it ends its
        run as KILLED if one was still open), killing it after :data:`EXIT_WAIT_S`."""
        for h in cls._all:
            if h.owner != os.getpid():
                continue  # a forked child's copy: the parent owns that helper
            h.discard()
            if not h.served:  # prewarmed for a run that never came: it holds nothing
                h.proc.kill()
            try:
                h.proc.wait(timeout=EXIT_WAIT_S)
            except subprocess.TimeoutExpired:
                h.proc.kill()
                h.proc.wait()


def borrow_helper() -> _Helper:
    """This process's idle run helper (a new one if none is), taken until it is given
    back (``give_back()``): for a request of the sweep's parent run
    (:class:`hcnm_lab.tracking.parent_run.ParentRun`) between the sweep's runs."""
    return _Helper.take()


def prewarm() -> None:
    """Start this process's helper now, for a run it is about to make
    (:meth:`_Helper.prewarm`): called where a run is likely to follow (the app's command
    line, a sweep whose jobs run in the launching process)."""
    _Helper.prewarm()


def ask(uri: str, op: str, *args: Any) -> Any:
    """One question for the store (:func:`hcnm_lab.tracking.resume.answer`), answered by
    this process's idle helper, which has MLflow loaded: a skipped sweep job so never
    imports it. Waits for the answer (Ctrl-C stays possible meanwhile).

    Raises:
        StoreError: The helper could not answer (one line), or ended.
        UserError: The store refused (a deleted experiment).
    """
    helper = borrow_helper()
    try:
        with _uninterrupted():
            helper.down.send(("query", op, *args))
        while not helper.up.poll(0.05):
            pass
        with _uninterrupted():
            kind, *rest = helper.up.recv()
    except (EOFError, OSError):
        helper.discard()
        raise StoreError(uri, "the tracking helper process ended unexpectedly (exit status "
                         f"{helper.proc.wait()})") from None
    helper.give_back()
    if kind == "answer":
        return rest[0]
    if kind == "user_error":
        raise UserError(rest[0])
    if kind == "store_error":
        raise StoreError(*rest)
    raise StoreError(uri, f"the tracking helper answered {kind!r} to a question for the store")


class BackgroundWriter:
    """The run's side of a writer in a helper process (see the module docstring).

    Args:
        spec: The run (a :class:`~hcnm_lab.tracking.spec.RunSpec`).
    """

    def __init__(self, spec: Any):
        self.uri = spec.uri
        #: The helper draws the figures (else it has no use for the run's layout).
        self._draws = bool(spec.artifacts and spec.figures)
        self.run_id: str | None = None
        self._helper: _Helper | None = _Helper.take()
        self._closed = False
        self._errors: list[UserError] = []
        self._reported = 0  # how many of them were raised or printed already
        self._helper_lost = ""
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
        h.discard()
        try:
            code = h.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:  # its pipes are closed: it cannot serve the run
            h.proc.kill()
            code = h.proc.wait()
        self._helper_lost = f"the tracking helper process ended unexpectedly (exit status {code})"
        self._errors.append(StoreError(self.uri, self._helper_lost))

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
                with _uninterrupted():  # a signal waits until the message is taken in
                    self._take(*self._helper.up.recv())
            except (OSError, EOFError):
                self._lost()
                return

    def _take(self, kind: str, *rest: Any) -> None:
        """One message from the helper."""
        if kind == "run_id":
            self.run_id = rest[0]
        elif kind == "closed":
            self._closed = True
        elif kind == "user_error":
            self._errors.append(UserError(rest[0]))
        elif kind == "store_error":
            self._errors.append(StoreError(*rest))

    def _end_here(self, status: str) -> None:
        """The helper died: end the run from this process (importing MLflow only now),
        so that it is not left RUNNING."""
        from hcnm_lab.tracking import store

        final = "FAILED" if status == "FINISHED" else status
        try:
            store.open_store(self.uri).set_terminated(self.run_id, final)
            ended, ok = f"run {self.run_id} ended {final}", True
        except Exception as e:
            ended, ok = f"run {self.run_id} may be left RUNNING ({store.first_line(e)})", False
        full = StoreError(self.uri, f"{self._helper_lost}; {ended}")
        if self._reported < len(self._errors):  # the run has not said it yet: say it whole
            self._errors[-1] = full  # (the helper's death is the last thing it could tell)
        elif not ok:
            self._errors.append(full)

    def _unreported(self) -> list[UserError]:
        new, self._reported = self._errors[self._reported:], len(self._errors)
        return new

    def _check(self) -> None:
        """Raise what went wrong in the helper so far (without waiting for it)."""
        self._pump()
        new = self._unreported()
        if new:
            raise new[0]

    # -- the writer's interface --------------------------------------------------------
    def start(self) -> None:
        """Have the helper create the run (:meth:`ready` waits for it)."""
        self._send("start")

    def ready(self) -> None:
        """Wait until the store holds the run (the helper created it and logged its
        params), so that a store MLflow refuses fails before the first tick."""
        self._pump(lambda: self.run_id is not None or len(self._errors) > self._reported)
        self._check()

    def describe(self, layout: Any) -> None:
        """Send the run's layout (plain data) to the helper, if it draws the figures."""
        if self._draws:
            self._send("describe", layout)

    def log_round(self, step: int, records: dict[str, float], result: Any) -> None:
        """Raise what the helper reported so far; send the round's plain data."""
        self._check()
        self._send("log_round", step, records, SimpleNamespace(
            trajectory=getattr(result, "trajectory", None),
            decisions=list(getattr(result, "decisions", [])),
            path_probs=dict(getattr(result, "path_probs", None) or {}),
            states=dict(getattr(result, "states", None) or {}),
            evaluation=bool(getattr(result, "evaluation", False))))

    def log_summary(self, summary: dict[str, Any]) -> None:
        """Raise what the helper reported so far; send the summary."""
        self._check()
        self._send("log_summary", {k: v for k, v in summary.items() if k != "rounds"})

    def log_learner_state(self, state: dict[str, Any]) -> None:
        """Send the learner's ``state_dict()``."""
        self._send("log_learner_state", state)

    def log_error(self, text: str) -> None:
        """Send a failure's traceback."""
        self._send("log_error", text)

    def close(self, status: str = "FINISHED") -> None:
        """End the run with ``status`` and wait until the helper has stored all of it.

        Raises:
            StoreError: The helper reported a failure the run has not raised yet and
                ``status`` is FINISHED (otherwise the failure is printed as a warning
                line, and the run's own outcome propagates).
        """
        self._send("close", status)
        self._pump(lambda: self._closed)
        if self._helper is not None:
            self._helper.give_back()
            self._helper = None
        elif self._helper_lost and self.run_id is not None:
            self._end_here(status)
        new = self._unreported()
        if new and status == "FINISHED":
            raise new[-1]  # the helper's last word: the cause and how the run ended
        for e in new:
            print(f"warning: {e}", file=sys.stderr)


@contextlib.contextmanager
def _uninterrupted() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the length of one message: an exception raised
    half-way through a write or a read would leave the pipe out of step (the helper then
    reads a torn message and dies, with the rounds it held). A signal that arrives
    meanwhile is raised again right after, to the handler that was there.

    The handlers themselves are swapped for ones that note the signal. Blocking it in
    this thread's signal mask is not enough: once the process has another thread
    (a run's process has three, started by the libraries it loads), the kernel may hand
    the signal to that thread, and Python still runs the handler in the main thread,
    mid-message. Outside the main thread no handler runs, so nothing can interrupt the
    message."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []

    def note(signum: int, _frame: Any) -> None:
        noted.append(signum)

    old = {s: h for s in (signal.SIGINT, signal.SIGTERM)
           if (h := signal.getsignal(s)) is not None}  # None: set outside Python
    for s in old:
        signal.signal(s, note)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        for s in noted:
            signal.raise_signal(s)
