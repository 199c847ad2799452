"""Where runs are stored and how they are named: URI, reachability, experiment, tags.

Shared by the MLflow writer (one run per job) and the sweep callback (the parent run).
Nothing here is imported by the engine or the learners; ``mlflow`` itself is imported
only inside functions, so ``tracking=none`` never pays for it.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import subprocess
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from hcnm_lab import __version__
from hcnm_lab.errors import UserError

#: Seconds to wait for a tracking server's ``/health`` before giving up.
PROBE_TIMEOUT_S = 3.0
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
    """Fail fast, in one line, when the store at ``uri`` cannot be used.

    A tracking server must answer ``/health`` within :data:`PROBE_TIMEOUT_S`; an SQLite
    file must lie in an existing directory.

    Raises:
        UserError: Naming the URI and what to do.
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
            raise UserError(
                f"tracking server {uri} is unreachable ({reason}); start one there "
                f"(mlflow server --host {u.hostname} --port {u.port or 5000}) or log "
                "locally with tracking.uri=sqlite:///mlflow.db"
            ) from None
    elif scheme == "sqlite":
        path = Path(uri[len("sqlite:///"):])
        if not path.parent.is_dir():
            raise UserError(f"tracking.uri {uri}: directory {str(path.parent)!r} does not exist")


def client(uri: str) -> Any:
    """An :class:`mlflow.tracking.MlflowClient` for ``uri``."""
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=uri)


def open_experiment(uri: str, name: str, probe: bool = True) -> tuple[Any, str]:
    """A client for ``uri`` and the id of experiment ``name`` (created if missing);
    ``probe=False`` when :func:`check_reachable` has just been called.

    Raises:
        UserError: The store is unreachable or refuses the URI (one line naming it).
    """
    from mlflow.exceptions import MlflowException

    if probe:
        check_reachable(uri)
    try:
        c = client(uri)
        return c, experiment_id(c, name)
    except MlflowException as e:
        first = str(e.message if hasattr(e, "message") else e).strip().splitlines()[0]
        raise UserError(f"tracking.uri {uri}: {first}") from None


def experiment_id(c: Any, name: str) -> str:
    """The id of experiment ``name``, created if missing (safe when jobs race)."""
    from mlflow.exceptions import MlflowException

    exp = c.get_experiment_by_name(name)
    if exp is not None:
        if exp.lifecycle_stage == "deleted":
            raise UserError(f"tracking.experiment {name!r} is deleted in the store; restore "
                            "it (mlflow experiments restore) or choose another name")
        return exp.experiment_id
    try:
        return c.create_experiment(name)
    except MlflowException:  # another job created it first
        exp = c.get_experiment_by_name(name)
        if exp is None:
            raise
        return exp.experiment_id


def experiment_name(configured: str | None, preset: str | None, scene: str) -> str:
    """``tracking.experiment``, else the experiment preset's name, else ``hcnm-<scene>``."""
    return configured or preset or f"hcnm-{scene}"


def flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts and lists as dotted keys (``env.obstacles.0.shape``)."""
    out: dict[str, Any] = {}
    if isinstance(d, dict) and d:
        for k, v in d.items():
            out.update(flatten(v, f"{prefix}{k}."))
    elif isinstance(d, list | tuple) and d:
        for i, v in enumerate(d):
            out.update(flatten(v, f"{prefix}{i}."))
    elif prefix:
        out[prefix[:-1]] = d
    return out


def param_value(v: Any) -> str:
    """A config value as the string MLflow stores (YAML spelling for null and booleans)."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict | list):
        return json.dumps(v)
    return str(v)[:MAX_PARAM_CHARS]


def metric_key(key: str) -> str:
    """``key`` with the characters MLflow rejects replaced by ``_``."""
    return _BAD_KEY.sub("_", key)


def config_hash(container: dict[str, Any]) -> str:
    """A digest of what decides a run's results: the resolved config without
    ``resume`` and ``tracking`` (where a run is logged does not change it)."""
    body = {k: v for k, v in container.items() if k not in ("resume", "tracking")}
    text = json.dumps(body, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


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
