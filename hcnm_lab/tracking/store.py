"""Where runs are stored and how they are named: URI, reachability, experiment, tags.

Shared by the MLflow writer (one run per job) and the sweep callback (the parent run).
Nothing here is imported by the engine or the learners; ``mlflow`` itself is imported
only inside functions, so ``tracking=none`` never pays for it.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import re
import shutil
import subprocess
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from hcnm_lab import __version__
from hcnm_lab.core.errors import StoreError, UserError, os_line
from hcnm_lab.core.files import write_whole
from hcnm_lab.tracking import environment, mlflow_internals

#: Seconds to wait for a tracking server's ``/health`` before giving up.
PROBE_TIMEOUT_S = 3.0
#: Seconds to wait for another process that is creating or migrating an SQLite store
#: (a fresh store's migrations take several seconds on a busy machine).
LOCK_TIMEOUT_S = 120.0
#: Seconds the probe of an SQLite store waits for another process's write transaction.
SQLITE_TIMEOUT_S = 10.0
#: MLflow's limits (params per log_batch, metrics per log_batch, tag value length).
MAX_PARAMS_PER_BATCH = 100
MAX_METRICS_PER_BATCH = 1000
MAX_TAG_CHARS = 5000
MAX_PARAM_CHARS = 6000
_BAD_KEY = re.compile(r"[^\w\-./ :]")


def default_uri(cwd: str | Path | None = None) -> str:
    """``sqlite:///<directory the user ran from>/mlflow.db`` (Hydra's chdir is off)."""
    return f"sqlite:///{Path(cwd or os.getcwd()).resolve() / 'mlflow.db'}"


def resolve_uri(configured: str | None, inherited: str | None = None) -> str:
    """The store a job logs to: ``tracking.uri`` if set, else the sweep's, else the default.

    A relative ``sqlite:///`` path is made absolute, so every worker of a sweep writes to
    the same file whatever its working directory.
    """
    uri = configured or inherited or default_uri()
    if uri.startswith("sqlite:///") and not uri.startswith("sqlite:////"):
        uri = f"sqlite:///{Path(uri[len('sqlite:///'):]).resolve()}"
    return uri


def check_reachable(uri: str) -> None:
    """Fail fast, in one line, when the store at ``uri`` cannot take a run's records.

    A tracking server must answer ``/health`` within :data:`PROBE_TIMEOUT_S`. An SQLite
    file must be one that SQLite can open, read and write (:func:`check_sqlite`). Nothing
    here imports MLflow, so a run's own process can call it before any simulation.

    Raises:
        StoreError: Naming the URI, the cause and what to do.
    """
    scheme = urlparse(uri).scheme
    if scheme in ("http", "https"):
        try:
            with urllib.request.urlopen(uri.rstrip("/") + "/health", timeout=PROBE_TIMEOUT_S):
                pass
        except urllib.error.HTTPError:
            return  # it answered (auth, proxies, ...): reachable
        except (urllib.error.URLError, OSError, ValueError) as e:
            reason = getattr(e, "reason", e)
            u = urlparse(uri)
            raise StoreError(uri, f"the tracking server is unreachable ({reason}); start one "
                             f"there (mlflow server --host {u.hostname} --port "
                             f"{u.port or 5000}) or log locally with "
                             "tracking.uri=sqlite:///mlflow.db") from None
    elif scheme == "sqlite":
        check_sqlite(uri)


def sqlite_path(uri: str) -> Path | None:
    """The file of an ``sqlite:///`` URI (None for other stores and in-memory SQLite)."""
    if not uri.startswith("sqlite:///") or uri == "sqlite:///:memory:":
        return None
    return Path(uri[len("sqlite:///"):].split("?", 1)[0])


@contextlib.contextmanager
def creation_lock(uri: str) -> Iterator[None]:
    """Hold ``<file>.lock`` beside an SQLite store while it is probed, created or migrated.

    MLflow creates and migrates a store when a process first opens it, and two processes
    doing so at once break the migration (Alembic: "Online migration expected to match
    one row"); every process of this package opens a store under this lock. Other
    stores need none.

    Raises:
        StoreError: The lock file cannot be created (the directory is missing or not
            writable), or another process held the lock for :data:`LOCK_TIMEOUT_S`.
    """
    path = sqlite_path(uri)
    if path is None:
        yield
        return
    from filelock import FileLock, Timeout

    if not path.parent.is_dir():
        raise StoreError(uri, f"directory {str(path.parent)!r} does not exist")
    if path.is_dir():
        raise StoreError(uri, f"{str(path)!r} is a directory, not an SQLite file")
    lock = Path(f"{path}.lock")
    try:
        # an unwritable place fails here at once (FileLock would retry until its timeout)
        os.close(os.open(lock, os.O_RDWR | os.O_CREAT, 0o666))
    except OSError as e:
        raise StoreError(uri, f"cannot create files in {str(path.parent)!r} "
                         f"({e.strerror}); choose a writable tracking.uri") from None
    try:
        with FileLock(lock, timeout=LOCK_TIMEOUT_S):
            yield
    except Timeout:
        raise StoreError(uri, f"another process has held {str(lock)!r} for "
                         f"{LOCK_TIMEOUT_S:.0f} s while creating the store") from None


def check_sqlite(uri: str) -> None:
    """Open, read and write (then roll back) the SQLite store at ``uri`` with the standard
    library, under :func:`creation_lock`, waiting at most :data:`SQLITE_TIMEOUT_S` for
    other writers: a corrupt, read-only, locked or unwritable store fails here in one
    line instead of in MLflow's retries. A missing file is created (empty)."""
    import sqlite3

    path = sqlite_path(uri)
    if path is None:
        return
    with creation_lock(uri):
        try:
            con = sqlite3.connect(path, timeout=SQLITE_TIMEOUT_S, isolation_level=None)
            try:
                con.execute("SELECT count(*) FROM sqlite_master").fetchone()
                con.execute("BEGIN IMMEDIATE")
                con.execute("CREATE TABLE hcnm_lab_write_probe (x)")
                con.execute("ROLLBACK")
            finally:
                con.close()
        except sqlite3.Error as e:
            raise StoreError(uri, _sqlite_cause(e)) from None


def _sqlite_cause(e: Exception) -> str:
    """What an SQLite error means for the user, in one line."""
    primary = "_".join(getattr(e, "sqlite_errorname", "").split("_")[:2])
    advice = {
        "SQLITE_NOTADB": "the file is not an SQLite database (corrupt, or another kind of "
                         "file); move it away or choose another tracking.uri",
        "SQLITE_CORRUPT": "the database is corrupt; move it away or choose another "
                          "tracking.uri",
        "SQLITE_READONLY": "the database is read-only; make it writable or choose another "
                           "tracking.uri",
        "SQLITE_BUSY": f"another process has kept the database locked for "
                       f"{SQLITE_TIMEOUT_S:.0f} s",
        "SQLITE_FULL": "the disk is full",
        "SQLITE_CANTOPEN": "the database cannot be opened (check the permissions of the "
                           "file and its directory)",
    }.get(primary)
    msg = (str(e).strip().splitlines() or [type(e).__name__])[0]
    return f"{advice} ({msg})" if advice else msg


#: MLflow's loggers whose records a store failure repeats: the SQL store logs each failed
#: statement with its traceback (about a hundred lines) before raising. The error reaches
#: the user as one line (:class:`~hcnm_lab.core.errors.StoreError`) and the traceback goes to
#: the run's ``error.txt``, so these print only what is CRITICAL.
QUIET_LOGGERS = ("mlflow.store.db.utils",)


def client(uri: str) -> Any:
    """An :class:`mlflow.tracking.MlflowClient` for ``uri`` (with :data:`QUIET_LOGGERS`
    quiet in this process). The first in a process loads MLflow and its store's modules
    with the cyclic garbage collector paused (:func:`hcnm_lab.core.startup.loading`)."""
    import logging

    from hcnm_lab.core.startup import loading

    environment.apply()
    with loading():
        from mlflow.tracking import MlflowClient

        for name in QUIET_LOGGERS:
            logging.getLogger(name).setLevel(logging.CRITICAL)
        return MlflowClient(tracking_uri=uri)


def open_store(uri: str) -> Any:
    """A client for ``uri`` whose store is open: for SQLite, created and migrated by
    MLflow under :func:`creation_lock`, so processes that start together never race.

    MLflow makes a fresh SQLite store by running its schema migrations, about 1.7 s
    before a sweep's first job can start. The first store this machine makes is kept
    in the user's cache (:func:`schema_cache`) as MLflow left it, without its Default
    experiment; a later fresh store starts as a copy of it, and MLflow, finding its
    tables at the current revision, only adds the Default experiment (with this store's
    artifact location).

    A fresh store is whole or absent: if it cannot be made (a full disk stops the copy
    or MLflow's migrations half-way), the file is removed, so that the next run, with
    room again, makes it anew instead of finding a corrupt one.

    A store this process has opened before is not probed again (a helper serves a sweep
    job's runs one after another; the probe took about 16 ms a run): its client is
    reused while the SQLite file is still the one opened then (the same device and
    inode, not emptied), or, for a server, always (a server that has gone fails the
    run's first call, as one line).

    Raises:
        StoreError: MLflow cannot open the store (one line naming it and the cause).
    """
    path = sqlite_path(uri)
    known = _OPENED.get(uri)
    if known is not None:
        if _file_id(path) == known[1]:
            return known[0]
        _close_connections(path)  # deleted or replaced since: not the file opened then
    try:
        with creation_lock(uri):
            path = sqlite_path(uri)
            fresh, keep = _start_fresh(uri, path)
            c = _opened_client(uri, fresh)
            if keep is not None:
                _keep_schema(path, keep)
    except StoreError:
        raise
    except Exception as e:
        raise StoreError(uri, first_line(e)) from None
    _OPENED[uri] = (c, _file_id(path))
    return c


def _start_fresh(uri: str, path: Path | None) -> tuple[Path | None, Path | None]:
    """Start the SQLite file ``path`` as a copy of the kept schema if it is to be made
    (missing or empty). Returns the fresh file (None if the store exists, or is a
    server's), and where to keep the store MLflow is about to make (None: no need).

    Raises:
        StoreError: The copy was not made (a full disk; one line naming the file).
    """
    if path is None or (path.exists() and path.stat().st_size != 0):
        return None, None
    kept = schema_cache()
    if not kept.is_file():
        return path, kept
    try:  # whole or not at all: a full disk can stop a copy half-way
        write_whole(path, lambda tmp: shutil.copyfile(kept, tmp))
    except OSError as e:  # shutil names its source: say which file it was
        e.filename = str(path)
        raise StoreError(uri, os_line(e, "the fresh store not made")) from None
    return path, None


def _opened_client(uri: str, fresh: Path | None) -> Any:
    """A client whose store MLflow has opened (created and migrated, if new); the
    ``fresh`` file, if it does not open, is removed."""
    try:
        c = client(uri)  # MLflow creates and migrates the store here
        c.search_experiments(max_results=1)  # (or on first use, in other versions)
    except BaseException:
        if fresh is not None:
            with contextlib.suppress(OSError):
                fresh.unlink()
        raise
    return c


def _close_connections(path: Path | None) -> None:
    """Close the connections MLflow's SQLAlchemy engines in this process hold to the
    SQLite file ``path``. MLflow keeps one engine per database URI for the process
    (:func:`.mlflow_internals.sql_engines`; its stores are cached too), and a pooled
    connection stays on the file it opened: after that file is deleted and made anew,
    the process went on reading the deleted one, and its first write failed ("attempt to
    write a readonly database"). Disposing an engine closes its pool; it opens the file
    at the path again when next used."""
    if path is None:
        return
    try:
        environment.apply()
        engines = mlflow_internals.sql_engines()
    except (ImportError, AttributeError):  # another MLflow keeps them elsewhere
        return
    for key, engine in engines.items():
        if sqlite_path(key) == path:
            engine.dispose()


#: The stores this process has opened (:func:`open_store`): URI -> (client, the SQLite
#: file's :func:`_file_id` then).
_OPENED: dict[str, tuple[Any, tuple[int, int] | None]] = {}


def _file_id(path: Path | None) -> tuple[int, int] | None:
    """An SQLite file's device and inode; None for a server's store, and for a file that
    is missing or empty (which an opened store's file never is: it is made anew)."""
    try:
        st = path.stat() if path is not None else None
    except OSError:
        return None
    return (st.st_dev, st.st_ino) if st is not None and st.st_size > 0 else None


def schema_cache() -> Path:
    """Where a fresh SQLite store of this MLflow and SQLAlchemy is kept:
    ``$XDG_CACHE_HOME/hcnm_lab/`` (``~/.cache/hcnm_lab/``), named by both versions, so
    another version makes its own."""
    environment.apply()
    import mlflow
    import sqlalchemy

    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hcnm_lab"
    return base / f"mlflow-{mlflow.__version__}-sqlalchemy-{sqlalchemy.__version__}-store.db"


def _keep_schema(made: Path, kept: Path) -> None:
    """Keep the store MLflow just made at ``made`` as ``kept``, without the Default
    experiment. Nothing is kept if that fails (an unwritable cache): the next fresh
    store is made by MLflow again."""
    import sqlite3

    def without_default(tmp: Path) -> None:
        shutil.copyfile(made, tmp)
        con = sqlite3.connect(tmp)
        try:
            con.execute("DELETE FROM experiment_tags WHERE experiment_id = 0")
            con.execute("DELETE FROM experiments WHERE experiment_id = 0")
            con.commit()
        finally:
            con.close()

    try:
        kept.parent.mkdir(parents=True, exist_ok=True)
        # whole or not at all, for a process that copies it now
        write_whole(kept, without_default)
    except (OSError, sqlite3.Error):
        pass


def open_experiment(uri: str, name: str, probe: bool = True,
                    tags: dict[str, str] | None = None) -> tuple[Any, str]:
    """A client for ``uri`` (:func:`open_store`) and the id of experiment ``name``
    (created with ``tags`` if missing); ``probe=False`` when :func:`check_reachable` has
    just been called.

    Raises:
        StoreError: The store is unreachable or cannot be opened.
        UserError: The experiment is deleted.
    """
    if probe:
        check_reachable(uri)
    c = open_store(uri)
    try:
        return c, experiment_id(c, name, tags)
    except UserError:
        raise
    except Exception as e:
        raise StoreError(uri, first_line(e)) from None


def first_line(e: BaseException) -> str:
    """``Type: first line of the message`` of an exception from MLflow or a database
    driver (their messages run to many lines: SQL, hints, links). A request to a tracking
    server that ran out of retries is said in a few words: MLflow's own message names the
    URL twice and nests three exceptions."""
    text = str(getattr(e, "message", None) or e).strip()
    if "Max retries exceeded" in text:
        why = re.search(r"\[Errno -?\d+\] ([^'\")]+)", text) or re.search(r"(\w[\w ]*timed out)", text)
        retries = os.environ.get("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "7")
        return (f"{type(e).__name__}: the tracking server did not answer "
                f"({why.group(1).strip() if why else 'no answer'}, after {retries} retries)")
    lines = text.splitlines()
    if len(lines) > 1 and lines[0].startswith("(raised as a result of Query-invoked autoflush"):
        lines = lines[1:]  # SQLAlchemy's note on when it wrote; the next line says why
    return f"{type(e).__name__}: {lines[0] if lines else ''}".rstrip(": ")


def experiment_id(c: Any, name: str, tags: dict[str, str] | None = None) -> str:
    """The id of experiment ``name``, created (with ``tags``) if missing (safe when jobs
    race)."""
    from mlflow.exceptions import MlflowException

    exp = c.get_experiment_by_name(name)
    if exp is not None:
        if exp.lifecycle_stage == "deleted":
            raise UserError(f"tracking.experiment {name!r} is deleted in the store; restore "
                            "it (mlflow experiments restore) or choose another name")
        return exp.experiment_id
    try:
        return c.create_experiment(name, tags=tags)
    except MlflowException:  # another job created it first
        exp = c.get_experiment_by_name(name)
        if exp is None:
            raise
        return exp.experiment_id


def experiment_name(configured: str | None, preset: str | None, scene: str) -> str:
    """``tracking.experiment``, else the experiment preset's name, else ``hcnm-<scene>``."""
    return configured or preset or f"hcnm-{scene}"


def flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    """The config as params: nested dicts as dotted keys (``learner.kb_t0``); a list as
    one value (``env.obstacles``: the JSON of the list, as :func:`param_value` writes
    it), unless that is longer than MLflow takes, when it is one key per index
    (``env.obstacles.0.shape``). A scene's obstacles or a Table I sub-task are then one
    param each, not one per vertex and behaviour (a paper run's 213 params became 80-86:
    one ``log_batch`` instead of three, and every later store call that loads the run
    loads fewer rows)."""
    out: dict[str, Any] = {}
    if isinstance(d, dict) and d:
        for k, v in d.items():
            out.update(flatten(v, f"{prefix}{k}."))
    elif isinstance(d, list | tuple) and d and len(param_value(list(d))) > MAX_PARAM_CHARS:
        for i, v in enumerate(d):
            out.update(flatten(v, f"{prefix}{i}."))
    elif prefix:
        out[prefix[:-1]] = list(d) if isinstance(d, tuple) else d
    return out


def param_value(v: Any) -> str:
    """A config value as the string MLflow stores (YAML spelling for null and booleans)."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict | list):
        return json.dumps(v)  # whole: flatten() splits a list that would not fit
    return str(v)[:MAX_PARAM_CHARS]


def metric_key(key: str) -> str:
    """``key`` with the characters MLflow rejects replaced by ``_``."""
    return _BAD_KEY.sub("_", key)


def download(c: Any, run_id: str, path: str, dst: str) -> str:
    """One artifact of run ``run_id`` into ``dst`` through MLflow client ``c``, without
    MLflow's progress bar on stderr (a report prints one line per problem, a sweep job
    its own lines, and the bars would drown them)."""
    key = "MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR"
    old = os.environ.get(key)
    os.environ[key] = "false"
    try:
        return c.download_artifacts(run_id, path, dst)
    finally:
        if old is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = old


def config_hash(container: dict[str, Any]) -> str:
    """A digest of what decides a run's results: the resolved config without
    ``resume`` and ``tracking`` (where a run is logged does not change it), with
    ``learner.init_from`` read as its file's content, not its path (a transfer phase
    starts from a state file in its own job folder, a new one each sweep: the same state
    is the same config)."""
    body = {k: v for k, v in container.items() if k not in ("resume", "tracking")}
    learner = body.get("learner")
    if isinstance(learner, dict) and isinstance(learner.get("init_from"), str):
        body["learner"] = {**learner, "init_from": _content(learner["init_from"])}
    text = json.dumps(body, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _content(path: str) -> str:
    """``sha256:<digest>`` of the file at ``path`` (a learner state, within the JSON
    bound), else ``path`` itself: a file that cannot be read fails the run when it loads."""
    from hcnm_lab.core.files import JSON_BOUND, check_file

    try:
        data = check_file(path, "learner.init_from", "learner state", JSON_BOUND).read_bytes()
    except (UserError, OSError):
        return path
    return "sha256:" + hashlib.sha256(data).hexdigest()


@functools.cache
def git_info() -> dict[str, str]:
    """``git_commit`` (and ``git_dirty``) of the package's checkout, when there is one.

    Read once per process: that is the code this process imported, even if the checkout
    moves on while a long-lived sweep worker runs."""
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"],
                                capture_output=True, text=True, timeout=5)
        if commit.returncode != 0:
            return {}
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return {}
    out = {"git_commit": commit.stdout.strip()}
    if dirty.returncode == 0:
        out["git_dirty"] = "true" if dirty.stdout.strip() else "false"
    return out


def base_tags() -> dict[str, str]:
    """Tags every run and sweep carries: package version, git commit, host."""
    import socket

    tags = {"version": __version__, "host": socket.gethostname()}
    tags.update(git_info())  # a copy: the cached dict is never handed out
    if "git_commit" in tags:
        tags["mlflow.source.git.commit"] = tags["git_commit"]
    return tags


def clip_tags(tags: dict[str, Any]) -> dict[str, str]:
    """Tag values as strings within MLflow's length limit."""
    return {k: str(v)[:MAX_TAG_CHARS] for k, v in tags.items() if v is not None}
