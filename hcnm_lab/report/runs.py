"""Reading runs back from MLflow: one row per run, and a run's config, scene and rounds.

The layout read here is the one :mod:`hcnm_lab.tracking.mlflow_writer` writes: tags
``learner``, ``scene``, ``seed``, ``sweep_id`` (``sweep_parent`` on a sweep's parent run);
summary metrics ``run/*`` and ``eval_mean/*``; per-round ``round/*`` and ``eval/*`` with
``step`` = round (the names: :mod:`hcnm_lab.core.metrics`); artifacts ``config.yaml``,
``trajectories/{round,eval}_NNN.parquet`` and ``path_probabilities.parquet`` (a run
stored before that table has its probabilities as ``paths/<sub-task>/<behaviour path>``
metrics, which :func:`path_history` still reads).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hcnm_lab.core import metrics
from hcnm_lab.core.errors import UserError
from hcnm_lab.core.files import FileRefused, read_parquet
from hcnm_lab.tracking import mlflow_internals, store
from hcnm_lab.tracking.store import download

#: Environment variable naming the store when ``--tracking-uri`` is not given.
ENV_URI = "MLFLOW_TRACKING_URI"

#: Column -> metric keys tried in order (the writer's summary first, older names after;
#: :func:`hcnm_lab.core.metrics.report_keys`).
METRICS = {col: metrics.report_keys(col) for col in metrics.REPORT_COLUMNS}
#: Column -> param key (the flattened resolved config).
PARAMS = {
    "max_rounds": "max_rounds",
    "round_time_limit_s": "sim.round_time_limit_s",
    "cooling": "learner.cooling",
    "init_from": "learner.init_from",
    "experiment_preset": "experiment.name",
    "robot": "robot.name",
}
TEXT_PARAMS = ("init_from", "experiment_preset", "robot")


class ReportError(UserError):
    """A report cannot be made from what is in the store (one line, no traceback)."""


def resolve_uri(uri: str | None = None) -> str:
    """``uri``, else ``$MLFLOW_TRACKING_URI``, else the writer's default
    (``sqlite:///<cwd>/mlflow.db``); a relative SQLite path is made absolute."""

    return store.resolve_uri(uri or os.environ.get(ENV_URI) or None)


def _check_store(uri: str) -> None:
    if uri.startswith("sqlite:///"):
        path = Path(uri[len("sqlite:///"):])
        if not path.is_file():
            raise ReportError(f"no MLflow store at {uri} (file {str(path)!r} does not exist); "
                              "pass --tracking-uri")


def load_runs(experiment: str, uri: str | None = None, sweep: str | None = None,
              latest_only: bool = True) -> pd.DataFrame:
    """The finished runs of ``experiment`` (optionally one sweep) as one row per run.

    Columns: ``run_id``, ``status``, ``start_time``, ``scene``, ``learner``, ``seed``,
    ``sweep_id``, ``phase``, the :data:`METRICS` and :data:`PARAMS` columns (NaN when a
    run did not log them; ``converged_round`` is NaN for a run that never converged).
    ``git_commit``, ``git_dirty``, ``config`` (the run's params that decide its results)
    and ``condition`` (a digest of them). ``attrs`` holds ``uri``, ``experiment``,
    ``experiment_id``, ``sweeps``, ``n_found`` (child runs of any status),
    ``n_not_finished``, and from :func:`consistent` (applied when ``latest_only``)
    ``n_duplicates``, ``n_other_config`` and ``problems``.

    Raises:
        ReportError: No such store or experiment, or no finished runs in it / in the sweep.
    """
    from hcnm_lab.tracking import environment

    environment.apply()
    import mlflow
    from mlflow.tracking import MlflowClient

    uri = resolve_uri(uri)
    _check_store(uri)
    client = MlflowClient(tracking_uri=uri)
    exp_id = _experiment_id(client, experiment, uri)
    with _tracking_uri(uri):
        df = mlflow.search_runs(experiment_ids=[exp_id], output_format="pandas")
    df = _child_runs(df)
    sweeps = sorted(df["tags.sweep_id"].dropna().unique()) if "tags.sweep_id" in df else []
    if sweep is not None:
        df = _of_sweep(df, sweep, sweeps, experiment)
    n_found = len(df)
    done = _finished(df, experiment, sweep)
    out = pd.DataFrame({
        "run_id": done["run_id"].to_numpy(),
        "status": done["status"].to_numpy(),
        "start_time": pd.to_datetime(done["start_time"]).to_numpy(),
        "scene": done["tags.scene"].to_numpy(),
        "learner": done["tags.learner"].to_numpy(),
        "seed": pd.to_numeric(done["tags.seed"], errors="coerce").to_numpy(),
        "sweep_id": _column(done, "tags.sweep_id", ""),
        "phase": _column(done, "tags.phase", ""),
    })
    for col, keys in METRICS.items():
        out[col] = _metric_values(done, keys)
    for col, key in PARAMS.items():
        out[col] = _param_values(done, col, key)
    out["git_commit"] = _column(done, "tags.git_commit", "")
    out["git_dirty"] = _column(done, "tags.git_dirty", "")
    out["config"] = _configs(done)
    out["condition"] = [_digest(c) for c in out["config"]]
    out.attrs.update(uri=uri, experiment=experiment, experiment_id=exp_id,
                     sweeps=sweeps if sweep is None else [sweep], n_found=n_found,
                     n_not_finished=n_found - len(done), n_duplicates=0, n_other_config=0,
                     problems=[])
    return consistent(out) if latest_only else out


def _experiment_id(client: Any, experiment: str, uri: str) -> str:
    """The id of ``experiment`` in the store at ``uri``.

    Raises:
        ReportError: No such experiment (the message names those there).
    """
    exp = client.get_experiment_by_name(experiment)
    if exp is None:
        names = sorted(e.name for e in client.search_experiments())
        known = ", ".join(names) if names else "none"
        raise ReportError(f"no experiment {experiment!r} at {uri}; experiments there: {known}")
    return exp.experiment_id


def _child_runs(df: pd.DataFrame) -> pd.DataFrame:
    """The searched runs that are a job's own: no sweep's parent run, and only runs with
    a learner tag (a job that failed before its run existed has none)."""
    if "tags.sweep_parent" in df:
        df = df[df["tags.sweep_parent"].fillna("") != "true"]
    return df[df["tags.learner"].notna()] if "tags.learner" in df else df.iloc[0:0]


def _of_sweep(df: pd.DataFrame, sweep: str, sweeps: list[str], experiment: str
              ) -> pd.DataFrame:
    """The runs of sweep ``sweep``.

    Raises:
        ReportError: The sweep has no runs (the message names the ``sweeps`` there).
    """
    df = df[df.get("tags.sweep_id", pd.Series(index=df.index, dtype=object)) == sweep]
    if df.empty:
        known = ", ".join(sweeps) if sweeps else "none"
        raise ReportError(f"sweep {sweep!r} has no runs in experiment {experiment!r}; "
                          f"sweeps there: {known}")
    return df


def _finished(df: pd.DataFrame, experiment: str, sweep: str | None) -> pd.DataFrame:
    """The runs of ``df`` that finished.

    Raises:
        ReportError: None did (the message counts the runs in other states).
    """
    done = df[df["status"] == "FINISHED"] if len(df) else df
    if done.empty:
        what = f"sweep {sweep!r} of experiment {experiment!r}" if sweep else \
            f"experiment {experiment!r}"
        raise ReportError(f"{what} has no finished runs ({len(df)} runs in other states)")
    return done


def _metric_values(done: pd.DataFrame, keys: list[str]) -> np.ndarray:
    """One :data:`METRICS` column: per run, the first of ``keys`` it logged, else NaN."""
    vals = np.full(len(done), math.nan)
    for k in reversed(keys):  # the first key wins where present
        if f"metrics.{k}" in done:
            v = pd.to_numeric(done[f"metrics.{k}"], errors="coerce").to_numpy(dtype=float)
            vals = np.where(np.isnan(v), vals, v)
    return vals


def _param_values(done: pd.DataFrame, col: str, key: str) -> list[Any] | np.ndarray:
    """One :data:`PARAMS` column: the text as logged (None where unset) for the
    :data:`TEXT_PARAMS`, else numbers (NaN where unset or not a number)."""
    raw = [None if v in (None, "null", "None", "") else v
           for v in _column(done, f"params.{key}", None)]
    return raw if col in TEXT_PARAMS else \
        pd.to_numeric(pd.Series(raw, dtype=object), errors="coerce").to_numpy(dtype=float)


def _configs(done: pd.DataFrame) -> list[dict[str, str]]:
    """Per run, :func:`_config` of its logged params."""
    pcols = [c for c in done.columns if c.startswith("params.")]
    names = [c[len("params."):] for c in pcols]
    return [_config(dict(zip(names, row, strict=True)))
            for row in done[pcols].itertuples(index=False)]


def _config(params: dict[str, Any]) -> dict[str, str]:
    """A run's params that decide its results: the logged ones in :func:`canonical` form,
    without the :func:`_ignored` ones, a per-run file as ``<file>``."""
    logged = {k: v for k, v in params.items() if isinstance(v, str)}
    return {k: _setting(k, v) for k, v in canonical(logged).items() if not _ignored(k)}


#: Params that do not change what a run measures (where it is logged, what it is called).
IGNORED_PARAMS = ("seed", "resume")
IGNORED_PREFIXES = ("tracking.", "experiment.", "hydra.")
#: Settings every learner of a comparison should share (scene-independent).
SHARED_PREFIXES = ("sim.", "subtasks.", "orientation.", "robot.", "behaviours.")
SHARED_PARAMS = ("max_rounds", "eval_rounds")
#: Shared settings that are each learner's own, so need only be shared by the groups of
#: one learner: the sensing thresholds and the orientation's error weights, chosen by each
#: learner's tuner studies with one budget (conf/subtasks/tuned/<learner>.yaml,
#: conf/orientation/tuned/<learner>.yaml; docs/tuning.md).
PER_LEARNER_PARAMS = ("subtasks.d_near_static", "subtasks.d_near_dynamic",
                      "orientation.w_head", "orientation.w_obs", "orientation.w_danger")
#: One configuration per group. The robot is part of the group so that an experiment
#: that runs one scene with two robots (``+experiment=fish``) keeps both.
GROUP = ["scene", "learner", "phase", "robot"]


#: Params that name a per-run file: whether they are set matters, not which file it is
#: (every warm-started phase of a transfer sweep loads its own seed's state).
FILE_PARAMS = ("learner.init_from",)


def _setting(key: str, value: str) -> str:
    if key in FILE_PARAMS and value not in ("null", "None", ""):
        return "<file>"
    return value


def _ignored(key: str) -> bool:
    return key in IGNORED_PARAMS or key.startswith(IGNORED_PREFIXES)


def _digest(config: dict[str, str]) -> str:
    import hashlib
    import json

    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:12]


def _differing(a: dict[str, str], b: dict[str, str], limit: int = 6) -> str:
    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    shown = ", ".join(f"{k} ({b.get(k, '-')} -> {a.get(k, '-')})" for k in keys[:limit])
    return shown + (f" and {len(keys) - limit} more" if len(keys) > limit else "")


def consistent(runs: pd.DataFrame) -> pd.DataFrame:
    """One configuration and one run per seed in each scene/learner/phase/robot group.

    Runs of one group can come from sweeps made with different code or settings (a
    learner tuned in between): pooling them would count one seed twice and mix two
    conditions. Each group keeps the configuration of its newest run, and of that the
    newest run per seed; what is left out is counted in ``attrs`` (``n_other_config``,
    ``n_duplicates``) and described in ``attrs["problems"]``, as are settings that
    differ *between* groups (``sim``, ``subtasks``, ``robot``, ... should be shared by
    every learner of a comparison).
    """
    attrs = dict(runs.attrs)
    problems = list(attrs.get("problems", []))
    runs = runs.sort_values("start_time", ascending=False)
    if "robot" not in runs:  # frames made before the column existed
        runs = runs.assign(robot="")
    runs["robot"] = runs["robot"].fillna("")
    out, n_other, left_out = _newest_config(runs)
    problems += left_out
    before = len(out)
    out = out.drop_duplicates(["scene", "learner", "seed", "phase", "robot"], keep="first")
    n_dup = before - len(out)
    problems += _split_settings(_shared_values(out))
    _name_per_robot(out)
    out = out.sort_values(["scene", "learner", "phase", "seed"]).reset_index(drop=True)
    attrs.update(n_duplicates=attrs.get("n_duplicates", 0) + n_dup,
                 n_other_config=attrs.get("n_other_config", 0) + n_other, problems=problems)
    out.attrs = attrs
    return out


def _newest_config(runs: pd.DataFrame) -> tuple[pd.DataFrame, int, list[str]]:
    """Per group, the runs of its newest run's configuration (``runs`` newest first);
    how many runs of other configurations were left out, and a line per group that had
    some."""
    keep, n_other, problems = [], 0, []
    for key, g in runs.groupby(GROUP, sort=False):
        newest = g.iloc[0]
        same = g[g["condition"] == newest["condition"]]
        other = g[g["condition"] != newest["condition"]]
        if len(other):
            n_other += len(other)
            problems.append(
                f"{'/'.join(k for k in key if k)}: {len(other)} runs of another "
                f"configuration left out (sweeps {', '.join(sorted(set(other['sweep_id'])))}; "
                f"newest differs in {_differing(newest['config'], other.iloc[0]['config'])})")
        keep.append(same)
    return (pd.concat(keep) if keep else runs.iloc[0:0]), n_other, problems


def _shared_values(runs: pd.DataFrame) -> dict[tuple[str, str], dict[str, list[str]]]:
    """The shared settings of each group's configuration: (setting, :func:`_sharers`)
    -> value -> the groups that have it."""
    shared: dict[tuple[str, str], dict[str, list[str]]] = {}
    for key, g in runs.groupby(GROUP, sort=False):
        for k, v in g.iloc[0]["config"].items():
            if k in SHARED_PARAMS or k.startswith(SHARED_PREFIXES):
                shared.setdefault(_sharers(k, key), {}).setdefault(v, []).append(
                    "/".join(x for x in key if x))
    return shared


def _sharers(setting: str, key: tuple[str, ...]) -> tuple[str, str]:
    """(``setting``, the groups that must share it: "" for all of them), for the group
    ``key`` (scene, learner, phase, robot)."""
    # robot.* need only be shared by the groups of one robot, a learner's own settings
    # by the groups of one learner
    if setting.startswith("robot."):
        return setting, f"robot {key[-1]}"
    if setting in PER_LEARNER_PARAMS:
        return setting, f"learner {key[1]}"
    return setting, ""


def _split_settings(shared: dict[tuple[str, str], dict[str, list[str]]]) -> list[str]:
    """A line per shared setting whose groups differ (the first eight, then how many
    more)."""
    split = {k + (f" ({within})" if within else ""): v for (k, within), v in shared.items()
             if len(v) > 1}
    problems = [f"groups differ in the shared setting {k}: {_values_and_groups(by_value)}"
                for k, by_value in sorted(split.items())[:8]]
    if len(split) > 8:
        problems.append(f"... and {len(split) - 8} more shared settings differ between groups")
    return problems


def _values_and_groups(by_value: dict[str, list[str]]) -> str:
    """Each value of a setting and the groups that have it (the first four named)."""
    return "; ".join(f"{v} in {', '.join(sorted(gs)[:4])}"
                     + (f" (+{len(gs) - 4})" if len(gs) > 4 else "")
                     for v, gs in by_value.items())


def _name_per_robot(runs: pd.DataFrame) -> None:
    """A scene run with several robots (+experiment=fish) is reported per robot:
    "fishpond (disk)" and "fishpond (fish)" are two rows, never one pooled row."""
    robots = runs.groupby("scene")["robot"].nunique()
    multi = runs["scene"].isin(robots[robots > 1].index) & (runs["robot"] != "")
    runs.loc[multi, "scene"] = runs.loc[multi, "scene"] + " (" + runs.loc[multi, "robot"] + ")"


@contextmanager
def _tracking_uri(uri: str) -> Iterator[None]:
    """``mlflow``'s global tracking URI set to ``uri`` for the block, then put back
    (with ``$MLFLOW_TRACKING_URI``, which mlflow also rewrites), so that reading a report
    leaves no global state behind in a notebook or a test session."""
    import mlflow

    env = os.environ.get(ENV_URI)
    block = mlflow_internals.tracking_uri_set(uri)
    if block is None:  # a future mlflow without it: set it, and leave it set
        mlflow.set_tracking_uri(uri)
        yield
        return
    try:
        with block:
            yield
    finally:
        if env is None:
            os.environ.pop(ENV_URI, None)
        else:
            os.environ[ENV_URI] = env


def _column(df: pd.DataFrame, key: str, default: Any) -> np.ndarray:
    if key in df:
        col = df[key]
        return col.where(col.notna(), default).to_numpy(dtype=object)
    return np.full(len(df), default, dtype=object)


# -- one run -------------------------------------------------------------------------
def store_client(uri: str | None = None):
    """An ``MlflowClient`` on the store :func:`resolve_uri` gives for ``uri``.

    Raises:
        ReportError: An SQLite store that does not exist (a typo must not create one).
    """
    from hcnm_lab.tracking import environment

    environment.apply()
    from mlflow.tracking import MlflowClient

    uri = resolve_uri(uri)
    _check_store(uri)  # never let a typo create an empty store
    return MlflowClient(tracking_uri=uri)


def _parse(v: str) -> Any:
    """A param's value as YAML reads it (``null``, ``true``, numbers), a list as the
    JSON it was logged as (YAML 1.1 would read ``1e-05`` in it as a string). A param
    is one leaf of the flattened config or a list, so it is never a non-empty mapping:
    a string YAML would read as one (``"Fig. 4: five static obstacles"``) stays a
    string."""
    from hcnm_lab.core.files import parse_yaml

    if v.startswith("["):
        with contextlib.suppress(ValueError, RecursionError):
            return json.loads(v)
    try:  # within the bounds of any file read (a store may be handed on)
        out = parse_yaml(v, "a param", "param", plain=True)
    except UserError:
        return v
    return v if isinstance(out, dict) and out else out


def canonical(params: dict[str, str]) -> dict[str, str]:
    """A run's params as this version logs them (a list is one param): a run logged when
    each list item was a param of its own (before 2026-12-17) has the same params as a
    run of the same config logged now, so the two are one condition."""
    return {k: store.param_value(v) for k, v in store.flatten(unflatten(params)).items()}


def unflatten(params: dict[str, str]) -> dict[str, Any]:
    """Dotted param keys back into nested dicts and lists (numeric parts are indices);
    values parsed as YAML (``null``, ``true``, numbers, JSON lists)."""
    root: dict[str, Any] = {}
    for key, value in params.items():
        node = root
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                break
        else:
            node[parts[-1]] = _parse(value)

    def lists(n: Any) -> Any:
        if isinstance(n, dict):
            n = {k: lists(v) for k, v in n.items()}
            if n and all(k.isdigit() for k in n):
                return [n[k] for k in sorted(n, key=int)]
        return n

    return lists(root)


def run_config(run_id: str, uri: str | None = None) -> dict[str, Any]:
    """The run's resolved config: its ``config.yaml`` artifact, else rebuilt from params."""
    from hcnm_lab.core.files import load_yaml

    c = store_client(uri)
    with tempfile.TemporaryDirectory() as tmp:
        try:
            path = download(c, run_id, "config.yaml", tmp)
        except Exception:  # no artifact (tracking.artifacts=false): fall back to params
            path = None
        if path is not None:
            data = load_yaml(path, f"run {run_id}", "stored config", name="config.yaml",
                             plain=True)  # read as yaml.dump wrote it
            if isinstance(data, dict):
                return data
    return unflatten(c.get_run(run_id).data.params)


def run_scene(run_id: str, uri: str | None = None, cfg: dict[str, Any] | None = None):
    """The run's :class:`hcnm_lab.engine.world.Scene`, rebuilt from its logged config."""
    from hcnm_lab.config.plugins import load_plugins
    from hcnm_lab.config.settings import typed
    from hcnm_lab.core.schema import EnvCfg
    from hcnm_lab.engine.scenarios import build_scene

    load_plugins()
    cfg = cfg if cfg is not None else run_config(run_id, uri)
    env = typed(EnvCfg, cfg.get("env"), "env")
    walls = bool((cfg.get("subtasks") or {}).get("walls_are_obstacles", True))
    return build_scene(env, walls)


@dataclass
class RoundTrace:
    """One logged round's trajectory.

    Attributes:
        step: The round number (learning rounds first, then evaluation rounds).
        evaluation: True for a greedy evaluation round.
        table: Columns time_s, x, y, heading, subtask, behaviour, collision.
    """

    step: int
    evaluation: bool
    table: pd.DataFrame


def trajectories(run_id: str, uri: str | None = None,
                 steps: list[int] | None = None) -> list[RoundTrace]:
    """The run's trajectory artifacts, in round order (only ``steps`` if given).

    Raises:
        ReportError: The run logged no trajectories (``tracking.artifacts=false``) or
            none of ``steps``.
    """
    c = store_client(uri)
    found = _trajectory_files(c, run_id)
    if steps is not None:
        found = [t for t in found if t[0] in set(steps)]
    if not found:
        which = "" if steps is None else f" for round {', '.join(map(str, steps))}"
        raise ReportError(f"run {run_id} has no trajectory artifact{which} "
                          "(was it logged with tracking.artifacts=false?)")
    return _read_traces(c, run_id, sorted(found), whole=steps is None)


def _trajectory_files(client: Any, run_id: str) -> list[tuple[int, bool, str]]:
    """(step, evaluation, artifact path) of each trajectory artifact the run lists (none
    if it lists none)."""
    try:
        files = [f.path for f in client.list_artifacts(run_id, "trajectories")]
    except Exception:
        files = []
    found = []
    for f in files:
        name = Path(f).stem
        kind, _, num = name.partition("_")
        if kind in ("round", "eval") and num.isdigit():
            found.append((int(num), kind == "eval", f))
    return found


def _read_traces(client: Any, run_id: str, found: list[tuple[int, bool, str]],
                 whole: bool) -> list[RoundTrace]:
    """The ``found`` trajectory artifacts read, in their order: with ``whole``, the
    folder downloaded in one call (MLflow's cost is per call, not per byte), else each
    file on its own."""
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        if whole:
            folder = Path(download(client, run_id, "trajectories", tmp))
        for step, ev, f in found:
            local = folder / Path(f).name if whole else download(client, run_id, f, tmp)
            table = read_parquet(local, f"run {run_id}", name=f)  # a store may be handed on
            out.append(RoundTrace(step, ev, table))
    return out


def path_history(run_id: str, uri: str | None = None,
                 paths: dict[str, list[str]] | None = None
                 ) -> tuple[list[int], list[dict[str, dict[str, float]]]]:
    """Eq. 4 behaviour-path probabilities by learning round, from the run's
    ``path_probabilities.parquet`` (or, for a run stored before it, the ``paths/*``
    metric history): (rounds, [sub-task -> {path -> probability}]).

    Args:
        paths: Sub-task -> its behaviour paths (a :class:`~hcnm_lab.core.layout.RunLayout`'s):
            only these, named as given. None: every path the run stored.
    """
    c = store_client(uri)
    table = _paths_table(c, run_id)
    if table is None:
        return _path_metric_history(c, run_id, paths)
    by_step: dict[int, dict[str, dict[str, float]]] = {}
    for step, sub, path, p in table.itertuples(index=False):
        if paths is None or path in paths.get(sub, ()):
            by_step.setdefault(int(step), {}).setdefault(sub, {})[path] = float(p)
    steps = sorted(by_step)
    return steps, [by_step[s] for s in steps]


def _paths_table(client: Any, run_id: str) -> pd.DataFrame | None:
    """The run's ``path_probabilities.parquet`` (step, subtask, path, p), or None if it
    stored none (a store that cannot list the run's artifacts raises: a run's figures are
    never drawn without their probabilities in silence)."""
    if metrics.PATHS_TABLE not in {f.path for f in client.list_artifacts(run_id)}:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        local = download(client, run_id, metrics.PATHS_TABLE, tmp)
        table = read_parquet(local, f"run {run_id}", "path-probability table",
                             name=metrics.PATHS_TABLE)
    missing = [c for c in metrics.PATHS_COLUMNS if c not in table]
    if missing:
        raise FileRefused(f"run {run_id}", metrics.PATHS_TABLE,
                          f"has no column {', '.join(missing)} (a path-probability table has "
                          f"{', '.join(metrics.PATHS_COLUMNS)})")
    return table[list(metrics.PATHS_COLUMNS)]


def _path_metric_history(c: Any, run_id: str, paths: dict[str, list[str]] | None
                         ) -> tuple[list[int], list[dict[str, dict[str, float]]]]:
    """:func:`path_history` of a run stored before ``path_probabilities.parquet``: its
    ``paths/*`` metrics, read under the keys the writer stored them as (named as given,
    whatever characters the store's keys replaced)."""
    run = c.get_run(run_id)
    max_rounds = _parse(run.data.params.get("max_rounds", "nan"))
    keys = _path_keys(run.data.metrics, paths)
    by_step: dict[int, dict[str, dict[str, float]]] = {}
    for key, (sub, path) in keys.items():
        if key not in run.data.metrics:
            continue
        for m in c.get_metric_history(run_id, key):
            if isinstance(max_rounds, int) and m.step > max_rounds:
                continue  # evaluation rounds do not learn
            by_step.setdefault(int(m.step), {}).setdefault(sub, {})[path] = float(m.value)
    steps = sorted(by_step)
    return steps, [by_step[s] for s in steps]


def _path_keys(logged: dict[str, float], paths: dict[str, list[str]] | None
               ) -> dict[str, tuple[str, str]]:
    """Metric key -> (sub-task, behaviour path) of the paths :func:`path_history` reads:
    those of ``paths`` under the keys the writer stored them as, or (None) every
    ``paths/*`` metric of the ``logged`` ones, named as stored."""
    if paths is None:
        return {k: k[len(metrics.PATHS):].partition("/")[::2] for k in logged
                if k.startswith(metrics.PATHS)}
    return {store.metric_key(metrics.path_key(sub, p)): (sub, p)
            for sub, names in paths.items() for p in names}


def round_metrics(run_id: str, uri: str | None = None,
                  prefixes: tuple[str, ...] = ("round/", "learner/")) -> pd.DataFrame:
    """Per-round metric history of one run: one row per step, one column per key."""
    c = store_client(uri)
    run = c.get_run(run_id)
    rows: dict[int, dict[str, float]] = {}
    for key in run.data.metrics:
        if key.startswith(prefixes):
            for m in c.get_metric_history(run_id, key):
                rows.setdefault(int(m.step), {})[key] = float(m.value)
    return pd.DataFrame.from_dict(rows, orient="index").sort_index().rename_axis("step")
