"""A sweep's parent MLflow run, made and ended by a helper process (this module's own, or
the run helper the sweep's jobs use when they run in the launching process).

Before a sweep's jobs are launched, its launching process checks the covering sweeper's
compositions (about 2.8 s for the paper sweep) and, for ``tracking=mlflow``, creates the
parent run; importing MLflow and opening its store take 2.0-2.3 s more. Both ran one
after the other on one core. :class:`ParentRun` starts ``python -m
hcnm_lab.tracking.parent_run``, which imports MLflow, opens the store (creating it and
the experiment) and creates the run while the launching process goes on, and ends the
run with the sweep's counts when the sweep is over, so the launching process imports
MLflow only for what is rare: a job without its status file, an interrupted sweep.

The two talk in JSON lines: ``start`` (store, experiment, tags, name) is answered with
the ids or an error; ``end`` (metrics, an artifact, status) with ``ok`` or an error. The
helper lives in its own session (Ctrl-C reaches only the sweep) and ends when its input
closes, touching nothing.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from hcnm_lab.core.errors import StoreError, UserError

#: Seconds the launching process waits at the end for the helper to exit.
EXIT_WAIT_S = 10.0


class ParentRun:
    """The launching process's side: the helper is started at once, asked to create the
    run, and answers when :meth:`ready` waits for it.

    Args:
        uri: The store.
        experiment: The experiment's name (created, with the project's tags, if missing).
        tags: The parent run's tags.
        run_name: Its name.
        jobs_here: The sweep's jobs run in this process (the basic launcher): the run
            helper they will use (:mod:`hcnm_lab.tracking.background`, started now if
            none is idle) serves the parent run too, between the jobs, so MLflow is
            imported once, not twice. Otherwise a helper of this module's own.
    """

    def __init__(self, uri: str, experiment: str, tags: dict[str, str], run_name: str,
                 jobs_here: bool = False):
        self.uri = uri
        self.run_id: str | None = None
        self.experiment_id: str | None = None
        self.proc: subprocess.Popen | None = None
        self._lent: Any = None  # the run helper answering the request in flight
        if not jobs_here:
            from hcnm_lab.tracking.background import helper_env

            self.proc = subprocess.Popen(
                [sys.executable, "-m", "hcnm_lab.tracking.parent_run"],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                text=True, env=helper_env(), start_new_session=True)
        self._ask({"op": "start", "uri": uri, "experiment": experiment, "tags": tags,
                   "run_name": run_name})

    def _ask(self, msg: dict[str, Any]) -> None:
        if self.run_id is not None:
            msg.update(uri=self.uri, experiment_id=self.experiment_id, run_id=self.run_id)
        if self.proc is None:  # a run helper, borrowed until the answer is read
            from hcnm_lab.tracking.background import borrow_helper

            msg["cwd"] = os.getcwd()  # the helper works where the last run it served did

            self._lent = borrow_helper()
            with contextlib.suppress(OSError):
                self._lent.down.send(("parent", msg))
            return
        try:
            self.proc.stdin.write(json.dumps(msg) + "\n")
            self.proc.stdin.flush()
        except OSError:
            pass  # the helper is gone: the answer's absence says so

    def _answer(self) -> dict[str, Any]:
        if self.proc is None:
            answer = self._lent_answer()
        else:
            line = self.proc.stdout.readline()
            if not line:
                code = self.proc.wait()
                raise StoreError(self.uri, "the sweep's tracking helper ended unexpectedly "
                                 f"(exit status {code})")
            answer = json.loads(line)
        if "user_error" in answer:
            raise UserError(answer["user_error"])
        if "store_error" in answer:
            raise StoreError(self.uri, answer["store_error"])
        return answer

    def _lent_answer(self) -> dict[str, Any]:
        """The borrowed run helper's answer; the helper goes back to the pool."""
        helper, self._lent = self._lent, None
        try:
            kind, answer = helper.up.recv()
        except (EOFError, OSError):
            raise StoreError(self.uri, "the sweep's tracking helper ended unexpectedly "
                             f"(exit status {helper.proc.wait()})") from None
        if kind != "parent":  # a run's message: the helper is not idle, so not lent again
            helper.discard()
            raise StoreError(self.uri, f"the sweep's tracking helper answered {kind!r} to "
                             "a request of the parent run")
        helper.give_back()
        return answer

    def ready(self) -> None:
        """Wait until the store holds the run.

        Raises:
            StoreError: The store cannot be opened or refused the run (one line).
            UserError: The experiment is deleted.
        """
        answer = self._answer()
        self.run_id, self.experiment_id = answer["run_id"], answer["experiment_id"]

    def children(self) -> list[dict[str, str]]:
        """The sweep's job runs in the store: job number, status, run id, overrides and
        error of each (a job whose status file is not where this process can read it).

        Raises:
            StoreError: The store could not be searched (one line).
        """
        self._ask({"op": "children"})
        return self._answer()["children"]

    def abandon(self) -> tuple[int, int]:
        """End the run, and every job run left RUNNING, as KILLED (the sweep was
        interrupted); the number of job runs FINISHED and of those ended here.

        Raises:
            StoreError: The store did not take it (one line).
        """
        self._ask({"op": "abandon"})
        answer = self._answer()
        return answer["finished"], answer["killed"]

    def end(self, metrics: dict[str, float], status: str, artifact: Path | None = None) -> None:
        """Log ``metrics`` (step 0) and ``artifact``, end the run with ``status``, and
        let the helper exit.

        Raises:
            StoreError: The store did not take them (one line).
        """
        self._ask({"op": "end", "metrics": metrics, "status": status,
                   "artifact": None if artifact is None else str(artifact)})
        try:
            self._answer()
        finally:
            self.close()

    def close(self) -> None:
        """Let the helper exit (it touches nothing more) and wait for it; a borrowed run
        helper stays with its pool (it ends with this process)."""
        if self.proc is None:
            return
        if self.proc.stdin is not None and not self.proc.stdin.closed:
            with contextlib.suppress(OSError):
                self.proc.stdin.close()
        try:
            self.proc.wait(timeout=EXIT_WAIT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


class ParentSession:
    """The store's side of a parent run: one request at a time (:meth:`handle`), served
    by this module's helper process or by a run helper (:mod:`hcnm_lab.tracking.helper`)."""

    def __init__(self) -> None:
        self.c: Any = None
        self.uri = self.run_id = self.exp = ""

    def _attach(self, msg: dict[str, Any]) -> None:
        """The run a request after ``start`` is about (each carries its store and ids, so
        any helper can serve it: a new one, if the first has gone)."""
        from hcnm_lab.tracking import store

        if self.c is None or self.uri != msg["uri"]:
            self.c, self.uri = store.open_store(msg["uri"]), msg["uri"]
        self.exp, self.run_id = msg["experiment_id"], msg["run_id"]

    def _children(self) -> list[Any]:
        return self.c.search_runs([self.exp], max_results=50000,
                                  filter_string=f"tags.mlflow.parentRunId = '{self.run_id}'")

    def handle(self, msg: dict[str, Any]) -> dict[str, Any]:
        """The answer to one request (an error as ``store_error`` or ``user_error``)."""
        from hcnm_lab.tracking import store

        try:
            if msg["op"] != "start":
                self._attach(msg)
            return getattr(self, "_op_" + msg["op"])(msg)
        except StoreError as e:
            return {"store_error": e.cause}
        except UserError as e:
            return {"user_error": str(e)}
        except Exception as e:
            return {"store_error": store.first_line(e)}

    def _op_start(self, msg: dict[str, Any]) -> dict[str, Any]:
        from hcnm_lab.tracking import store
        from hcnm_lab.tracking.ui import experiment_tags

        self.c, self.exp = store.open_experiment(msg["uri"], msg["experiment"], probe=False,
                                                 tags=experiment_tags())
        self.uri = msg["uri"]
        self.run_id = self.c.create_run(self.exp, tags=msg["tags"],
                                        run_name=msg["run_name"]).info.run_id
        return {"run_id": self.run_id, "experiment_id": self.exp}

    def _op_children(self, msg: dict[str, Any]) -> dict[str, Any]:
        return {"children": [
            {"job_num": r.data.tags.get("job_num"), "status": r.info.status,
             "run_id": r.info.run_id, "overrides": r.data.tags.get("overrides", ""),
             "error": r.data.tags.get("error", "")} for r in self._children()]}

    def _op_abandon(self, msg: dict[str, Any]) -> dict[str, Any]:
        runs = self._children()
        # jobs whose worker was killed with the sweep never ended their runs; their
        # finished rounds are stored, so they end as KILLED too
        running = [r for r in runs if r.info.status == "RUNNING"]
        for r in running:
            self.c.set_terminated(r.info.run_id, "KILLED")
        self.c.set_terminated(self.run_id, "KILLED")
        return {"finished": sum(r.info.status == "FINISHED" for r in runs),
                "killed": len(running)}

    def _op_end(self, msg: dict[str, Any]) -> dict[str, Any]:
        import time

        from mlflow.entities import Metric

        ts = int(time.time() * 1000)
        self.c.log_batch(self.run_id, metrics=[Metric(k, float(v), ts, 0)
                                               for k, v in msg["metrics"].items()])
        if msg["artifact"]:
            self.c.log_artifact(self.run_id, msg["artifact"])
        self.c.set_terminated(self.run_id, msg["status"])
        return {"ok": True}


def _serve(requests: Any, answer: Any) -> None:
    """The helper: each request, in order, until its input closes."""
    session = ParentSession()
    for line in requests:
        msg = json.loads(line)
        answer.write(json.dumps(session.handle(msg)) + "\n")
        answer.flush()


def _main() -> None:
    import signal

    # Ctrl-C and a scheduler's SIGTERM are the sweep's to handle
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    from hcnm_lab.tracking import environment

    environment.apply()
    answer = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # anything else printed goes where stderr goes (nowhere), not in the answers
    _serve(sys.stdin, answer)
    answer.close()
    # every request is answered: skip the interpreter's teardown of MLflow and SQLAlchemy
    os._exit(0)


if __name__ == "__main__":
    _main()
